# The small sweep notebook 06 runs live at every book build (about 3 kernels of notebook 05):
# three friction levels on the nonlinear crane, plus one deliberately bad point (R = -1) that
# must be reported as failed with R named, without starting a kernel.  Notebook 06 checks
# the three good points against the in-process studies.friction_level at chapter 5's defaults.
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
