"""Bearing-only EKF/UKF runs built on FilterPy and Stone Soup.

Every runner has the signature
    run(x0, P0, bearings, sensor_pos, q=Q_PSD) -> (X, P)
with x0 (4,) and P0 (4, 4) the prior in our state order [x, y, vx, vy], bearings (N,)
nautical radians, sensor_pos (N, 2).  Sample 0 only initialises; from sample 1 on each
runner predicts over T and updates with that bearing.  X (N, 4) and P (N, 4, 4) are in our
state order; row 0 is the prior.
"""

import datetime
import math

import numpy as np

import engagement as eng

# --------------------------------------------------------------------------- FilterPy
from filterpy.kalman import ExtendedKalmanFilter, MerweScaledSigmaPoints, \
    UnscentedKalmanFilter

UKF_ALPHA, UKF_BETA, UKF_KAPPA = 1.0, 2.0, -1.0


def _hx(x, sensor):
    """Nautical bearing of state x from sensor, shape (1,)."""
    return np.array([math.atan2(x[0] - sensor[0], x[1] - sensor[1])])


def _hjac(x, sensor):
    return eng.bearing_jacobian(x, sensor)


def _residual_z(a, b):
    """Bearing residual wrapped to (-pi, pi]."""
    return eng.wrap_pi(np.asarray(a) - np.asarray(b))


def _z_mean_ref(sigmas_h, Wm):
    """Weighted mean of bearings about the central (reference) sigma point:
    z0 + sum_i Wm_i wrap(z_i - z0), wrapped to (-pi, pi]."""
    z0 = sigmas_h[0, 0]
    d = eng.wrap_pi(sigmas_h[:, 0] - z0)
    return np.array([float(eng.wrap_pi(z0 + np.dot(Wm, d)))])


def run_filterpy_ekf(x0, P0, bearings, sensor_pos, q=eng.Q_PSD):
    n = len(bearings)
    kf = ExtendedKalmanFilter(dim_x=4, dim_z=1)
    kf.x = np.array(x0, dtype=float)  # 1-D state: K @ y stays (4,)
    kf.P = np.array(P0, dtype=float)
    kf.F = eng.transition_matrix()
    kf.Q = eng.process_noise(q)
    kf.R = np.array([[eng.SIGMA_B ** 2]])
    X = np.empty((n, 4))
    P = np.empty((n, 4, 4))
    X[0], P[0] = kf.x, kf.P
    for k in range(1, n):
        kf.predict()
        s = sensor_pos[k]
        kf.update(np.array([bearings[k]]), _hjac, _hx, args=(s,), hx_args=(s,),
                  residual=_residual_z)
        X[k], P[k] = kf.x, kf.P
    return X, P


def _make_filterpy_ukf(x0, P0, q, record):
    points = MerweScaledSigmaPoints(4, alpha=UKF_ALPHA, beta=UKF_BETA, kappa=UKF_KAPPA)
    F = eng.transition_matrix()

    def fx(x, dt):
        y = F @ x
        record.append(y)
        return y

    ukf = UnscentedKalmanFilter(dim_x=4, dim_z=1, dt=eng.T, hx=_hx, fx=fx, points=points,
                                z_mean_fn=_z_mean_ref, residual_z=_residual_z)
    ukf.x = np.array(x0, dtype=float)
    ukf.P = np.array(P0, dtype=float)
    ukf.Q = eng.process_noise(q)
    ukf.R = np.array([[eng.SIGMA_B ** 2]])
    return ukf


def _run_filterpy_ukf(x0, P0, bearings, sensor_pos, q, redraw):
    n = len(bearings)
    record = []
    ukf = _make_filterpy_ukf(x0, P0, q, record)
    X = np.empty((n, 4))
    P = np.empty((n, 4, 4))
    X[0], P[0] = ukf.x, ukf.P
    for k in range(1, n):
        record.clear()
        ukf.predict()
        if redraw:
            # sigma points redrawn from the predicted mean and covariance
            ukf.sigmas_f = ukf.points_fn.sigma_points(ukf.x, ukf.P)
        else:
            # the propagated sigma points F chi_i (FilterPy 1.x behaviour; FilterPy 2.0
            # redraws inside predict(), so restore the propagated ones explicitly)
            ukf.sigmas_f = np.array(record)
        ukf.update(np.array([bearings[k]]), sensor=sensor_pos[k])
        X[k], P[k] = ukf.x, ukf.P
    return X, P


def run_filterpy_ukf_propagate(x0, P0, bearings, sensor_pos, q=eng.Q_PSD):
    return _run_filterpy_ukf(x0, P0, bearings, sensor_pos, q, redraw=False)


def run_filterpy_ukf_redraw(x0, P0, bearings, sensor_pos, q=eng.Q_PSD):
    return _run_filterpy_ukf(x0, P0, bearings, sensor_pos, q, redraw=True)


# ------------------------------------------------------------------------- Stone Soup
from stonesoup.models.measurement.nonlinear import Cartesian2DToBearing
from stonesoup.models.transition.linear import CombinedLinearGaussianTransitionModel, \
    ConstantVelocity
from stonesoup.predictor.kalman import ExtendedKalmanPredictor, UnscentedKalmanPredictor
from stonesoup.types.angle import Bearing
from stonesoup.types.array import CovarianceMatrix, StateVector
from stonesoup.types.detection import Detection
from stonesoup.types.hypothesis import SingleHypothesis
from stonesoup.types.state import GaussianState
from stonesoup.updater.kalman import ExtendedKalmanUpdater, UnscentedKalmanUpdater

# our order [x, y, vx, vy] -> Stone Soup order [x, vx, y, vy]
_SS_PERM = np.array([0, 2, 1, 3])
_T0 = datetime.datetime(2000, 1, 1)


def _to_ss(x, P):
    return x[_SS_PERM], P[np.ix_(_SS_PERM, _SS_PERM)]


def _from_ss(x, P):
    inv = np.argsort(_SS_PERM)
    return x[inv], P[np.ix_(inv, inv)]


def nautical_to_math(b):
    """Stone Soup's Cartesian2DToBearing measures atan2(dy, dx) (counter-clockwise from
    east); nautical bearing b = atan2(dx, dy) maps to pi/2 - b."""
    return float(eng.wrap_pi(math.pi / 2.0 - b))


def _stonesoup_components(kind, q):
    tm = CombinedLinearGaussianTransitionModel([ConstantVelocity(q), ConstantVelocity(q)])
    if kind == "ekf":
        # default covariance update: P - K S K^T (use_joseph_cov=False)
        return ExtendedKalmanPredictor(tm), ExtendedKalmanUpdater(measurement_model=None)
    return (UnscentedKalmanPredictor(tm, alpha=UKF_ALPHA, beta=UKF_BETA, kappa=UKF_KAPPA),
            UnscentedKalmanUpdater(measurement_model=None, alpha=UKF_ALPHA, beta=UKF_BETA,
                                   kappa=UKF_KAPPA))


def _run_stonesoup(kind, x0, P0, bearings, sensor_pos, q):
    n = len(bearings)
    predictor, updater = _stonesoup_components(kind, q)
    noise = CovarianceMatrix([[eng.SIGMA_B ** 2]])
    xs, Ps = _to_ss(np.asarray(x0, float), np.asarray(P0, float))
    state = GaussianState(StateVector(xs), CovarianceMatrix(Ps), timestamp=_T0)
    X = np.empty((n, 4))
    P = np.empty((n, 4, 4))
    X[0], P[0] = x0, P0
    for k in range(1, n):
        t = _T0 + datetime.timedelta(seconds=float(eng.TIMES[k] if n == eng.N_SAMPLES
                                                   else k * eng.T))
        mm = Cartesian2DToBearing(ndim_state=4, mapping=(0, 2), noise_covar=noise,
                                  translation_offset=StateVector([[sensor_pos[k][0]],
                                                                  [sensor_pos[k][1]]]))
        det = Detection(StateVector([[Bearing(nautical_to_math(bearings[k]))]]),
                        timestamp=t, measurement_model=mm)
        pred = predictor.predict(state, timestamp=t)
        state = updater.update(SingleHypothesis(pred, det))
        X[k], P[k] = _from_ss(np.asarray(state.state_vector, dtype=float).ravel(),
                              np.asarray(state.covar, dtype=float))
    return X, P


def run_stonesoup_ekf(x0, P0, bearings, sensor_pos, q=eng.Q_PSD):
    return _run_stonesoup("ekf", x0, P0, bearings, sensor_pos, q)


def run_stonesoup_ukf(x0, P0, bearings, sensor_pos, q=eng.Q_PSD):
    return _run_stonesoup("ukf", x0, P0, bearings, sensor_pos, q)


FILTERS = [
    ("filterpy", "ekf", run_filterpy_ekf),
    ("filterpy", "ukf_propagate", run_filterpy_ukf_propagate),
    ("filterpy", "ukf_redraw", run_filterpy_ukf_redraw),
    ("stonesoup", "ekf", run_stonesoup_ekf),
    ("stonesoup", "ukf", run_stonesoup_ukf),
]
