# Closed-loop performance (LQ and LQ + MRAC, notebook 05 defaults: nonlinear crane, stick-slip
# friction) versus the weights of eq. (31) used to synthesise K.
# Reader question: how sensitive is the robust LQ gain (eq. 32) to the choice
# Q = diag[2000 500 100 100 100 0 0], R = 1?  R spans four decades (scaling R by c is the
# same as scaling all of Q by 1/c); each Q variant multiplies one weight of eq. (31) by 0.1
# or 10 (position xi, swing gamma, integral z).  7 Q variants x 5 R = 35 points, at the
# paper's gamma_s with the paper's error model, notebook 05's extra studies switched off.
# Run:  make sweep SPEC=sweeps/qr_performance.yaml
name: qr_performance
notebook: 05_*.ipynb
fixed:
  extra_studies: false
grid:
  R: [0.01, 0.1, 1.0, 10.0, 100.0]
  Q_diag:
    - [2000.0, 500.0, 100.0, 100.0, 100.0, 0.0, 0.0]     # eq. (31)
    - [200.0, 500.0, 100.0, 100.0, 100.0, 0.0, 0.0]      # xi weight x 0.1
    - [20000.0, 500.0, 100.0, 100.0, 100.0, 0.0, 0.0]    # xi weight x 10
    - [2000.0, 50.0, 100.0, 100.0, 100.0, 0.0, 0.0]      # gamma weight x 0.1
    - [2000.0, 5000.0, 100.0, 100.0, 100.0, 0.0, 0.0]    # gamma weight x 10
    - [2000.0, 500.0, 100.0, 100.0, 10.0, 0.0, 0.0]      # z weight x 0.1
    - [2000.0, 500.0, 100.0, 100.0, 1000.0, 0.0, 0.0]    # z weight x 10
