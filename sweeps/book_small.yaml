# The small sweep notebook 06 runs live at every book build (about 3 kernels of notebook 05):
# three friction levels on the nonlinear crane, plus one deliberately bad point (R = -1) that
# must be reported as failed with R named, without starting a kernel.  The good points have
# the same parameters as three points of friction_level.yaml, so their keys coincide and
# notebook 06 checks the live numbers against the cached summary.
name: book_small
notebook: 05_*.ipynb
fixed:
  extra_studies: false
  gamma_s: 5.5e-5
points:
  - {friction_scale: 0.0, plant: nonlinear}
  - {friction_scale: 1.0, plant: nonlinear}
  - {friction_scale: 2.0, plant: nonlinear}
  - {friction_scale: 1.0, plant: nonlinear, R: -1.0}
