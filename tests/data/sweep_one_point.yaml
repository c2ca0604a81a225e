# Chapter 6's live sweep at its smallest for the tests that re-run chapter 6 with other
# numbers (tests/test_rerun_matrix.py, tests/test_notebook_parameters.py): one good point of
# chapter 5 and the deliberately bad one (R = -1, reported as failed without a kernel), so a
# re-run starts one chapter-5 kernel instead of three, for 2 s of the step instead of 30 (the
# in-process check uses the same horizon). The book itself runs sweeps/book_small.yaml.
name: sweep_one_point
notebook: 05_*.ipynb
fixed:
  extra_studies: false
  gamma_s: 5.5e-5
  t_final: 2.0
points:
  - {friction_scale: 1.0, plant: nonlinear}
  - {friction_scale: 1.0, plant: nonlinear, R: -1.0}
