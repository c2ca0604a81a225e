# LQ vs LQ + MRAC metrics versus the adaptive gain gamma_s and the sigma-modification gain
# sigma of eq. (14), three decades either side of the paper's 5.5e-5 / 5e-5.
# Reader question: does the paper's (gamma_s, sigma) sit where MRAC helps, and how wide is
# the region where it does?  7 gamma_s x 5 sigma = 35 points of notebook 05 (stick-slip
# friction, nonlinear crane, synthesised K: the notebook's defaults).
# Run:  make sweep SPEC=sweeps/mrac_gains.yaml
name: mrac_gains
notebook: 05_*.ipynb
grid:
  gamma_s: [5.5e-8, 5.5e-7, 5.5e-6, 5.5e-5, 5.5e-4, 5.5e-3, 5.5e-2]
  sigma: [5.0e-7, 5.0e-6, 5.0e-5, 5.0e-4, 5.0e-3]
