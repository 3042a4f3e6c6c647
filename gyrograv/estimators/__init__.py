"""The estimators: R (and what else a method fits) from a record, each with its standard error.

- :mod:`gyrograv.estimators.lsq`: least squares for model (4), functional (5), normal equations
  (6), solvability (7), and the batched linear operator;
- :mod:`gyrograv.estimators.cofactor`: the closed-form sums (8) and the Cramer/cofactor solution;
- :mod:`gyrograv.estimators.errors`: the five first-order error terms (the lost (11)-(13));
- :mod:`gyrograv.estimators.compensation`: the paper's compensation, least squares less those terms;
- :mod:`gyrograv.estimators.kalman`: the Kalman filters (static, oscillator, unscented);
- :mod:`gyrograv.estimators.joint`: the joint fit of R, the period and the damping (recommended), a
  package: its results, the fit of one record (``nonlinear``), the batch paths, the full-model fits (``ml``);
- :mod:`gyrograv.estimators.classical`: the turning-point and transit methods of the instrument's practice;
- :mod:`gyrograv.estimators.reversal`: the reversal-point method on turning-point readings as an
  observer writes them (and, for now, the reader of such readings);
- :mod:`gyrograv.estimators.crlb`: the Cramer-Rao bound, the yardstick.
"""
