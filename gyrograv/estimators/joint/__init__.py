"""A joint estimator that needs no compensation: R, A, beta, omega and xi from one record.

The paper removes model-mismatch errors by computing them and subtracting them, which needs
the damping and the frequency error from somewhere. The joint estimator instead fits the
model that contains them,

    psi(t) = R + e^{-xi t} (Ac sin(omega t) + As cos(omega t))  [+ D e^{-t/tau}],

by nonlinear least squares with the linear parameters projected out (variable projection,
Golub & Pereyra): for given nonlinear parameters theta = (omega, xi[, tau]) the linear ones
(R, Ac, As[, D]) are the LSQ solution, and only theta is searched. A coarse scan of omega
around the rough guess (the projected residual has local minima a record's frequency
resolution apart) gives the start; Levenberg-Marquardt refines it. The covariance is
sigma^2 (J^T J)^-1 from the Jacobian of the full model at the solution, with sigma^2 estimated
from the residuals. It never returns a silently wrong answer: a fit that does not converge
raises ``ValueError`` (or, with ``raise_on_failure=False``, returns ``converged=False``).

The package's parts:

- :mod:`gyrograv.estimators.joint.results`: :class:`JointEstimate`, :class:`JointBatch`, :class:`Start`;
- :mod:`gyrograv.estimators.joint.nonlinear`: the fit of one record, :func:`fit_joint` and its
  kernel, by variable projection (:class:`VariableProjection`);
- :mod:`gyrograv.estimators.joint.batch`: a batch of records of one motion, :func:`fit_joint_batch`
  and :func:`fit_joint_linearised`;
- :mod:`gyrograv.estimators.joint.ml`: the full model without the projection, :func:`ml_estimate`.

Every name is found here as before the parts (``from gyrograv.estimators.joint import fit_joint``).
"""

# the names of __all__, and (as "x as x": the other public names, found here as before the parts)
from ...model.motion import chirp_phase as chirp_phase
from .batch import MAX_RECORD as MAX_RECORD
from .batch import LINEARISED_TOLERANCE, fit_joint_batch, fit_joint_linearised
from .ml import ml_estimate
from .nonlinear import EPS as EPS
from .nonlinear import MAX_SCAN as MAX_SCAN
from .nonlinear import MIN_PERIODS as MIN_PERIODS
from .nonlinear import SCAN_BYTES as SCAN_BYTES
from .nonlinear import SCAN_SAMPLES as SCAN_SAMPLES
from .nonlinear import SCAN_WORK as SCAN_WORK
from .nonlinear import VariableProjection, fit_joint
from .nonlinear import fit_joint_checked as fit_joint_checked
from .results import Start as Start
from .results import JointBatch, JointEstimate

__all__ = ["JointEstimate", "JointBatch", "fit_joint", "fit_joint_batch", "fit_joint_linearised",
           "ml_estimate", "VariableProjection", "LINEARISED_TOLERANCE"]
