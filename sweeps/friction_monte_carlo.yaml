# Monte Carlo over the friction level: 25 random friction_scale draws (every coefficient of
# eq. (36) multiplied by the same factor, uniform in [0.5, 2]) under both friction laws
# (physical stick-slip and eq. (24) taken literally) = 50 points of notebook 05.
#
# LIMITATION: notebook 05 exposes neither the individual friction coefficients (f_v, f_s,
# f_c levels) nor the rope profile (it always runs simulate.HoistProfile()'s default), so the
# Monte Carlo "over friction coefficients and rope profiles" of issue 6 can only vary the
# common friction scale here.  Once notebook 05 has such parameters, add them below, e.g.
#   f_v: {uniform: [3.0, 9.0]}
#   f_c_levels: {uniform: [1.5, 5.0], size: 3}
#   hoist_l_end: {uniform: [0.2, 0.7]}
# Run:  make sweep SPEC=sweeps/friction_monte_carlo.yaml
name: friction_monte_carlo
notebook: 05_*.ipynb
grid:
  friction: [stick-slip, paper]
monte_carlo:
  samples: 25
  seed: 20261213
  distributions:
    friction_scale: {uniform: [0.5, 2.0]}
