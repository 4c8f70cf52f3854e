"""The optimal (model) filter and its fixed-lag smoother against textbook references on the same
matrices: scipy's solve_discrete_are for the steady covariance and gain, filterpy's
KalmanFilter (started at the steady covariance, so its gain stays the steady one) for the
filter's outputs, and filterpy's RTS smoother over the record up to j + L for the smoother's
estimate of sample j (the fixed-lag estimate from a steady start is that conditional mean).

Tolerances: the gain within 1e-9 relative to scipy's (two Riccati solvers, doubling and Schur);
the filtered and smoothed rates within 1e-9 rad/s of filterpy's (signals of 0.3 rad/s; the
difference is the rounding of the gains and of filterpy's covariance recursion).
"""

import math
import re

import numpy as np
import pytest
import scipy.linalg
from filterpy.kalman import KalmanFilter, rts_smoother

import gyroaid

RATE_HZ = 800.0
T = 1.0 / RATE_HZ


@pytest.fixture(scope="module")
def signals():
    rng = np.random.default_rng(11)
    n = 3000
    t = np.arange(n) * T
    w = 0.3 * np.sin(2 * math.pi * 2 * t) + 0.05 * np.sin(2 * math.pi * 15 * t)
    a = 0.3 * 2 * math.pi * 2 * np.cos(2 * math.pi * 2 * t)
    a += 0.05 * 2 * math.pi * 15 * np.cos(2 * math.pi * 15 * t)
    gyro = w + 3e-3 * rng.standard_normal(n)
    alpha = a + 0.5 * rng.standard_normal(n)
    return gyro, alpha


def steady(o):
    """P⁻, K and the closed loop from scipy, on the design's matrices."""
    phi, q, h, r = o.phi, o.q, o.h, o.r
    p = scipy.linalg.solve_discrete_are(phi.T, h.T, q, r)
    k = p @ h.T @ np.linalg.inv(h @ p @ h.T + r)
    a = (np.eye(len(phi)) - k @ h) @ phi
    return p, k, a


def reference_filter(o, zs, x_start):
    """filterpy's KalmanFilter on the same model, at the steady covariance from the start."""
    p, k, _ = steady(o)
    n, m = o.phi.shape[0], o.h.shape[0]
    kf = KalmanFilter(dim_x=n, dim_z=m)
    kf.F, kf.Q, kf.H, kf.R = o.phi, o.q, o.h, o.r
    # Before the first predict: x with Φ x = the prior of the start, P the steady posterior.
    kf.x = np.linalg.solve(o.phi, x_start)[:, None]
    kf.P = np.linalg.solve(o.phi, p - o.q) @ np.linalg.inv(o.phi.T)
    xs, ps = [], []
    for z in zs:
        kf.predict()
        kf.update(np.asarray(z, dtype=float).reshape(m, 1))
        xs.append(kf.x.copy())
        ps.append(kf.P.copy())
    return np.array(xs), np.array(ps), kf


@pytest.mark.parametrize("gyro_only", [False, True])
def test_gain_matches_scipy_dare(gyro_only):
    o = gyroaid.Optimal(gyro_only=gyro_only)
    p, k, a = steady(o)
    assert o.phi.shape == (o.gain.shape[0],) * 2
    np.testing.assert_allclose(o.p_prior, p, rtol=1e-9, atol=1e-9 * np.abs(p).max())
    np.testing.assert_allclose(o.gain, k, rtol=1e-9, atol=1e-9 * np.abs(k).max())
    np.testing.assert_allclose(o.closed_loop, a, rtol=1e-9, atol=1e-12)
    assert o.steady_gain == pytest.approx(k[0, 0], rel=1e-9)
    assert o.labels[0] == "rate"
    assert o.h.shape[0] == (1 if gyro_only else 2)


def dc_state(o, z0):
    """The state the steady filter settles to for constant measurements: (I − A)⁻¹ K z0."""
    _, k, a = steady(o)
    return np.linalg.solve(np.eye(len(a)) - a, k @ z0)


def test_filter_matches_filterpy(signals):
    gyro, alpha = signals
    o = gyroaid.Optimal()
    ours = gyroaid.optimal(gyro, alpha, RATE_HZ)
    # gyroaid starts at the DC state of a constant gyro at the first sample, zero acceleration;
    # the prior of that state is Φ x.
    x_dc = dc_state(o, np.array([gyro[0], 0.0]))
    xs, _, _ = reference_filter(o, np.stack([gyro, alpha], axis=1), o.phi @ x_dc)
    np.testing.assert_allclose(ours, xs[:, 0, 0], rtol=0, atol=1e-9)
    # The object runs the same filter, per sample and in blocks.
    f = gyroaid.Optimal(x0=gyro[0])
    np.testing.assert_array_equal(f.run(gyro[:1000], alpha[:1000]), ours[:1000])
    assert f.step(gyro[1000], alpha[1000]) == ours[1000]


def test_gyro_only_filter_matches_filterpy(signals):
    gyro, _ = signals
    o = gyroaid.Optimal(gyro_only=True)
    ours = gyroaid.optimal(gyro, rate_hz=RATE_HZ)
    x_dc = dc_state(o, np.array([gyro[0]]))
    xs, _, _ = reference_filter(o, gyro[:, None], o.phi @ x_dc)
    np.testing.assert_allclose(ours, xs[:, 0, 0], rtol=0, atol=1e-9)
    assert o.crossover_hz is None


@pytest.mark.parametrize("lag_ms", [0.0, 10.0])
def test_smoother_matches_filterpy_rts(signals, lag_ms):
    gyro, alpha = signals
    o = gyroaid.Optimal()
    lag = round(lag_ms * 1e-3 * RATE_HZ)
    ours = gyroaid.smoother(gyro, alpha, RATE_HZ, lag_ms=lag_ms)
    # The smoother starts at the predictor's DC state of the first sample (gyro and
    # acceleration): the prior x with x = Φ (x + K (z0 − H x)).
    p, k, _ = steady(o)
    n = len(o.phi)
    z0 = np.array([gyro[0], alpha[0]])
    kp = o.phi @ k
    x_prior = np.linalg.solve(np.eye(n) - (o.phi - kp @ o.h), kp @ z0)
    zs = np.stack([gyro, alpha], axis=1)
    xs, ps, kf = reference_filter(o, zs, x_prior)
    for j in [0, 17, 400, 1999, len(gyro) - 1 - lag]:
        end = j + lag + 1
        smoothed, _, _, _ = rts_smoother(xs[:end], ps[:end], np.array([o.phi] * end),
                                         np.array([o.q] * end))
        assert ours[j] == pytest.approx(smoothed[j, 0, 0], abs=1e-9), j
    # Lag 0 is the filter (from its own start).
    if lag == 0:
        np.testing.assert_allclose(ours, xs[:, 0, 0], rtol=0, atol=1e-9)


def test_smoother_object_streams_with_its_lag(signals):
    gyro, alpha = signals
    s = gyroaid.Smoother(10.0, x0=0.0)
    assert s.lag_samples == 8
    out = s.run(gyro, alpha)
    assert out.shape == gyro.shape and np.isfinite(out).all()
    # The stream's output at k estimates sample k − L: it follows the record, delayed.
    block = gyroaid.smoother(gyro, alpha, RATE_HZ, lag_ms=10.0)
    assert np.abs(out[1000:-8] - block[1000 - 8 : -16]).max() < 1e-9


def test_objectives_and_the_matrices_for_c():
    rate = gyroaid.Optimal(objective="rate")
    noise = gyroaid.Optimal(objective="noise")
    assert rate.objective == "rate" and noise.objective == "noise"
    src = rate.c_source("pod_x")
    # Every number printed round-trips to the matrix entry (row-major).
    for name, m in [("phi", rate.phi), ("q", rate.q), ("h", rate.h), ("r", rate.r)]:
        body = re.search(r"pod_x_%s\[(\d+)\] = \{(.*?)\};" % name, src, re.S)
        assert int(body.group(1)) == m.size
        values = [float(v) for v in body.group(2).replace("\n", " ").split(",") if v.strip()]
        assert values == m.ravel().tolist(), name
    assert "gyroaid_optimal_init" in src
    assert "gyroaid_optimal_gyro_init" in gyroaid.Optimal(gyro_only=True).c_source()
    # Another rate: the same sensors discretized at 1 kHz.
    k = gyroaid.Optimal(rate_hz=1000.0)
    assert k.sample_period_s == pytest.approx(1e-3)


def test_bad_arguments_name_the_parameter(signals):
    gyro, alpha = signals
    with pytest.raises(ValueError, match="objective"):
        gyroaid.optimal(gyro, alpha, objective="fast")
    with pytest.raises(ValueError, match="axis"):
        gyroaid.Optimal(axis="w")
    with pytest.raises(ValueError, match="rate_hz"):
        gyroaid.optimal(gyro, alpha, rate_hz=-1.0)
    with pytest.raises(ValueError, match="lag_ms"):
        gyroaid.smoother(gyro, alpha, lag_ms=-1.0)
    with pytest.raises(ValueError, match="alpha_rad_s2"):
        gyroaid.optimal(gyro, alpha[:10])
    with pytest.raises(ValueError, match="name"):
        gyroaid.Optimal().c_source("1bad")
