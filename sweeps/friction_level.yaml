# LQ vs LQ + MRAC versus the friction level: every coefficient of eq. (36) (f_v, f_s and the
# Coulomb levels f_c) multiplied by friction_scale, from no friction to three times the
# paper's, on the linearised and the nonlinear crane, with the paper's adaptive law
# (error_model "paper", notebook 05's default) at the printed gamma_s = 5.5e-5 and at 5.5,
# the rate at which chapter 5 finds the paper's claim best supported for the default design.
# 8 x 2 x 2 = 32 points of notebook 05, its extra studies switched off.
# Run:  make sweep SPEC=sweeps/friction_level.yaml
name: friction_level
notebook: 05_*.ipynb
fixed:
  extra_studies: false
grid:
  friction_scale: [0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0]
  plant: [linear, nonlinear]
  gamma_s: [5.5e-5, 5.5]
