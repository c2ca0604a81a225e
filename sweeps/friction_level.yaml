# LQ vs LQ + MRAC versus the friction level: every coefficient of eq. (36) (f_v, f_s and the
# Coulomb levels f_c) multiplied by friction_scale, from no friction to three times the
# paper's, on the linearised and the nonlinear crane.  8 x 2 = 16 points of notebook 05.
# Run:  make sweep SPEC=sweeps/friction_level.yaml
name: friction_level
notebook: 05_*.ipynb
grid:
  friction_scale: [0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0]
  plant: [linear, nonlinear]
