# Deliberately bad points (issue 6, "must show"): a non-numeric Q entry, R = -1 and a box for
# which no robust controller exists are reported as failed with the parameter named; the
# good points complete.  Expect 2 done, 3 failed (exit status 1).
# Run:  make sweep SPEC=sweeps/bad_points.yaml
name: bad_points
notebook: 02_*.ipynb
points:
  - {R: 1.0}
  - {R: 10.0}
  - {R: -1.0}
  - {Q_diag: [2000.0, 500.0, "heavy", 100.0, 100.0, 0.0, 0.0]}
  - {l_bounds: [0.01, 50.0], ld_bounds: [-50.0, 50.0], ldd_bounds: [-500.0, 500.0]}
