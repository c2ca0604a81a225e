# LQ vs LQ + MRAC metrics versus the adaptive gain gamma_s and the sigma-modification gain
# sigma of eq. (14), from one decade below the paper's 5.5e-5 to six above (the range of
# chapter 5's gamma_s study), for both error models of the adaptive law: the paper's
# e = x_m - x_s (eqs. 12-16 as printed) and our augmented e = [x_m - x_s; z_m - z].
# Reader question: does the paper's (gamma_s, sigma) sit where MRAC helps, and how wide is
# the region where it does?  8 gamma_s x 5 sigma x 2 error models = 80 points of notebook 05
# (stick-slip friction, nonlinear crane, synthesised K: the notebook's defaults), with the
# notebook's own extra studies switched off.
# Run:  make sweep SPEC=sweeps/mrac_gains.yaml
name: mrac_gains
notebook: 05_*.ipynb
fixed:
  extra_studies: false
grid:
  gamma_s: [5.5e-6, 5.5e-5, 5.5e-4, 5.5e-3, 5.5e-2, 0.55, 5.5, 55.0]
  sigma: [5.0e-7, 5.0e-6, 5.0e-5, 5.0e-4, 5.0e-3]
  error_model: [paper, augmented]
