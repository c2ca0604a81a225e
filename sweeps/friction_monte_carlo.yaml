# Monte Carlo over the friction coefficients of eq. (36) and the rope (hoisting) profile:
# LQ vs LQ + MRAC at notebook 05's defaults (nonlinear crane, stick-slip friction, synthesised
# K, the paper's error model, sigma = 5e-5, r = 0.5 m), at the printed gamma_s = 5.5e-5 and
# at 5.5 (where chapter 5 finds the claim best supported for the default design).
# 45 seeded draws x 2 gamma_s = 90 points of notebook 05, its extra studies switched off.
#
# Friction: f_v and f_s uniform within +-30 % of eq. (36) (6.2 N s/m, 2.3 N).  The three
# Coulomb levels (2.2, 4.2, 3.2 N on xi < 0.2, 0.2-0.6, > 0.6 m) are drawn independently,
# each uniform within +-30 % of its own value (one range per entry of the vector).
# friction_scale stays 1.
#
# Rope profile (minimum-jerk, simulate.HoistProfile): lowered from l = 0.1 m at t = 0.5 s to
# hoist_l_end uniform in [0.3, 0.7] m over hoist_duration uniform in [4.5, 8] s.  Every draw
# stays inside the box of eq. (29): |dl| <= 0.6 m, so |l'| <= 1.875 * 0.6 / 4.5 = 0.250 <=
# 0.2609 and |l''| <= 5.774 * 0.6 / 4.5^2 = 0.171 <= 2.0218; l in [0.1, 0.7].  (A draw
# outside the box would fail as a named point: notebook 05 rejects it before simulating.)
# Run:  make sweep SPEC=sweeps/friction_monte_carlo.yaml
name: friction_monte_carlo
notebook: 05_*.ipynb
fixed:
  extra_studies: false
grid:
  gamma_s: [5.5e-5, 5.5]
monte_carlo:
  samples: 45
  seed: 20261213
  distributions:
    f_v: {uniform: [4.34, 8.06]}
    f_s: {uniform: [1.61, 2.99]}
    f_c_levels: {uniform: [[1.54, 2.86], [2.94, 5.46], [2.24, 4.16]]}
    hoist_l_end: {uniform: [0.3, 0.7]}
    hoist_duration: {uniform: [4.5, 8.0]}
