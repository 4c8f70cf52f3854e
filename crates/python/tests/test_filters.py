"""gyroaid's filters against filterpy and scipy on the same arrays.

Tolerances: the Kalman filter within 1e-12 rad/s of filterpy's KalmanFilter run with the same
matrices (gyroaid switches to the converged gain once P stops changing, which changes the last
bits); the Butterworth within 1e-12 of scipy's sosfilt (same sections, same recursion order);
PT1 within 1e-12 of scipy's lfilter of the same first-order recursion; the notch within 1e-12
of scipy's lfilter and sosfilt of iirnotch's coefficients (gyroaid designs the section in
double precision from the same formula, so the coefficients agree to rounding).
"""

import math

import numpy as np
import pytest
import scipy.signal
from filterpy.kalman import KalmanFilter

import gyroaid

RATE_HZ = 800.0
T = 1.0 / RATE_HZ
R = 3.05e-6
Q = 1.73e-3


@pytest.fixture(scope="module")
def signals():
    rng = np.random.default_rng(7)
    n = 4000
    t = np.arange(n) * T
    w = 0.3 * np.sin(2 * math.pi * 2 * t)
    a = 0.3 * 2 * math.pi * 2 * np.cos(2 * math.pi * 2 * t)
    gyro = w + math.sqrt(R) * rng.standard_normal(n)
    alpha = a + math.sqrt(Q) * rng.standard_normal(n)
    return gyro, alpha


def steady_posterior(q_step, r):
    p_prior = (q_step + math.sqrt(q_step * q_step + 4 * q_step * r)) / 2
    k = p_prior / (p_prior + r)
    return (1 - k) * p_prior, k


def test_kalman_matches_filterpy(signals):
    gyro, alpha = signals
    ours = gyroaid.kalman(gyro, alpha, RATE_HZ, R, Q)
    kf = KalmanFilter(dim_x=1, dim_z=1, dim_u=1)
    kf.F = np.array([[1.0]])
    kf.B = np.array([[T]])
    kf.H = np.array([[1.0]])
    kf.R = np.array([[R]])
    kf.Q = np.array([[T * T * Q]])
    p0, k = steady_posterior(T * T * Q, R)
    kf.x = np.array([[gyro[0]]])
    kf.P = np.array([[p0]])
    theirs = []
    for z, a in zip(gyro, alpha):
        kf.predict(u=np.array([[a]]))
        kf.update(np.array([[z]]))
        theirs.append(kf.x[0, 0])
    np.testing.assert_allclose(ours, theirs, rtol=0, atol=1e-12)
    f = gyroaid.Kalman(RATE_HZ, R, Q, x0=gyro[0])
    assert f.steady_gain == pytest.approx(k, rel=1e-12)
    assert f.crossover_hz == pytest.approx(-math.log1p(-k) * RATE_HZ / (2 * math.pi), rel=1e-12)
    # Per-sample steps give what the array function gives.
    steps = [f.step(z, a) for z, a in zip(gyro, alpha)]
    np.testing.assert_allclose(steps, ours, rtol=0, atol=1e-15)
    # Noise falls (about twofold in rms for these R and Q, K ≈ 0.03).
    truth = 0.3 * np.sin(2 * math.pi * 2 * np.arange(len(gyro)) * T)
    assert np.std(ours - truth) < 0.6 * np.std(gyro - truth)


def test_steady_kalman_is_the_complementary_recursion(signals):
    gyro, alpha = signals
    _, k = steady_posterior(T * T * Q, R)
    ours = gyroaid.steady_kalman(gyro, alpha, RATE_HZ, r=R, q=Q)
    # x_k = (1 - K)(x_{k-1} + T a_k) + K z_k, as one lfilter over the drive term.
    drive = (1 - k) * T * alpha + k * gyro
    ref, _ = scipy.signal.lfilter([1.0], [1.0, -(1 - k)], drive, zi=[(1 - k) * gyro[0]])
    np.testing.assert_allclose(ours, ref, rtol=0, atol=1e-12)
    with_gain = gyroaid.steady_kalman(gyro, alpha, RATE_HZ, gain=k)
    np.testing.assert_allclose(with_gain, ref, rtol=0, atol=1e-12)
    with pytest.raises(ValueError, match="either `r` and `q`, or `gain`"):
        gyroaid.steady_kalman(gyro, alpha, RATE_HZ, r=R)


def test_bias_kalman_removes_an_acceleration_bias(signals):
    gyro, alpha = signals
    truth = 0.3 * np.sin(2 * math.pi * 2 * np.arange(len(gyro)) * T)
    biased = alpha + 0.5
    plain = gyroaid.kalman(gyro, biased, RATE_HZ, R, Q)
    aware = gyroaid.bias_kalman(gyro, biased, RATE_HZ, R, Q, bias_q_per_step=1e-6)
    # The paper's filter sits off by T*b/K; the bias-aware one learns b.
    _, k = steady_posterior(T * T * Q, R)
    assert np.mean((plain - truth)[2000:]) == pytest.approx(T * 0.5 * (1 - k) / k, rel=0.2)
    assert abs(np.mean((aware - truth)[2000:])) < 0.1 * T * 0.5 / k


@pytest.mark.parametrize("order,cutoff_hz", [(1, 20.0), (2, 50.0), (4, 90.0), (7, 150.0)])
def test_butterworth_matches_scipy(signals, order, cutoff_hz):
    gyro, _ = signals
    ours = gyroaid.butterworth(gyro, order, cutoff_hz, RATE_HZ)
    sos = scipy.signal.butter(order, cutoff_hz, fs=RATE_HZ, output="sos")
    ref, _ = scipy.signal.sosfilt(sos, gyro, zi=scipy.signal.sosfilt_zi(sos) * gyro[0])
    np.testing.assert_allclose(ours, ref, rtol=0, atol=1e-12)
    obj = gyroaid.Butterworth(order, cutoff_hz, RATE_HZ, x0=gyro[0])
    np.testing.assert_allclose(obj.run(gyro[:1000]), ref[:1000], rtol=0, atol=1e-12)
    np.testing.assert_allclose(obj.run(gyro[1000:]), ref[1000:], rtol=0, atol=1e-12)
    assert obj.steady_gain is None and not obj.uses_acceleration


def test_pt1_matches_lfilter(signals):
    gyro, _ = signals
    cutoff_hz = 40.0
    w = 2 * math.pi * cutoff_hz / RATE_HZ
    k = w / (w + 1)
    ref, _ = scipy.signal.lfilter([k], [1.0, -(1 - k)], gyro, zi=[(1 - k) * gyro[0]])
    np.testing.assert_allclose(gyroaid.pt1(gyro, cutoff_hz, RATE_HZ), ref, rtol=0, atol=1e-12)
    p = gyroaid.Pt1(cutoff_hz, RATE_HZ, x0=gyro[0])
    np.testing.assert_allclose([p.step(z) for z in gyro], ref, rtol=0, atol=1e-12)


@pytest.mark.parametrize("centre_hz,bandwidth_hz", [(2.0, 1.5), (50.0, 10.0), (220.0, 40.0)])
def test_notch_matches_iirnotch(signals, centre_hz, bandwidth_hz):
    gyro, _ = signals
    b, a = scipy.signal.iirnotch(centre_hz, centre_hz / bandwidth_hz, fs=RATE_HZ)
    ref, _ = scipy.signal.lfilter(b, a, gyro, zi=scipy.signal.lfilter_zi(b, a) * gyro[0])
    sos = scipy.signal.tf2sos(b, a)
    ref_sos, _ = scipy.signal.sosfilt(sos, gyro, zi=scipy.signal.sosfilt_zi(sos) * gyro[0])
    ours = gyroaid.notch(gyro, centre_hz, bandwidth_hz, RATE_HZ)
    np.testing.assert_allclose(ours, ref, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ours, ref_sos, rtol=0, atol=1e-12)
    n = gyroaid.Notch(centre_hz, bandwidth_hz, RATE_HZ, x0=gyro[0])
    np.testing.assert_allclose([n.step(z) for z in gyro[:500]], ref[:500], rtol=0, atol=1e-12)
    np.testing.assert_allclose(n.run(gyro[500:]), ref[500:], rtol=0, atol=1e-12)
    assert n.steady_gain is None and not n.uses_acceleration
    n.reset(gyro[0])
    np.testing.assert_allclose(n.run(gyro), ref, rtol=0, atol=1e-12)


def test_notch_removes_its_tone_and_passes_dc():
    t = np.arange(8000) / RATE_HZ
    tone = np.sin(2 * math.pi * 120.0 * t)
    out = gyroaid.notch(0.5 + tone, 120.0, 20.0, RATE_HZ, x0=0.5)
    # After the transient (time constant ~ 1 / (pi * bandwidth)) only the DC is left.
    np.testing.assert_allclose(out[4000:], 0.5, rtol=0, atol=1e-9)


def test_notch_errors_name_the_parameter():
    with pytest.raises(ValueError, match="centre_hz"):
        gyroaid.notch(np.zeros(10), 400.0, 10.0, RATE_HZ)
    with pytest.raises(ValueError, match="bandwidth_hz"):
        gyroaid.Notch(100.0, 0.0, RATE_HZ)
    with pytest.raises(ValueError, match="bandwidth_hz"):
        gyroaid.Notch(100.0, 500.0, RATE_HZ)
    with pytest.raises(ValueError, match="`x0` must be finite"):
        gyroaid.Notch(100.0, 10.0, RATE_HZ, x0=math.inf)


def test_filter_errors_name_the_parameter(signals):
    gyro, alpha = signals
    with pytest.raises(ValueError, match="`r` must be > 0"):
        gyroaid.kalman(gyro, alpha, RATE_HZ, 0.0, Q)
    with pytest.raises(ValueError, match="`q` must be >= 0"):
        gyroaid.Kalman(RATE_HZ, R, -1.0)
    with pytest.raises(ValueError, match="`order` must lie in"):
        gyroaid.butterworth(gyro, 9, 50.0, RATE_HZ)
    with pytest.raises(ValueError, match="Nyquist"):
        gyroaid.Pt1(500.0, RATE_HZ)
    with pytest.raises(ValueError, match="`alpha_rad_s2` has 10 samples"):
        gyroaid.kalman(gyro, alpha[:10], RATE_HZ, R, Q)
    with pytest.raises(ValueError, match="`x0` must be finite"):
        gyroaid.Kalman(RATE_HZ, R, Q, x0=math.nan)
    with pytest.raises(ValueError, match="`rate_hz` must be finite"):
        gyroaid.Kalman(-1.0, R, Q)


def test_inputs_other_than_contiguous_float64(signals):
    gyro, _ = signals
    strided = gyroaid.butterworth(gyro[::2], 2, 50.0, RATE_HZ / 2)
    copied = gyroaid.butterworth(np.ascontiguousarray(gyro[::2]), 2, 50.0, RATE_HZ / 2)
    np.testing.assert_array_equal(strided, copied)
    as_list = gyroaid.pt1(list(gyro[:100]), 40.0, RATE_HZ)
    np.testing.assert_array_equal(as_list, gyroaid.pt1(gyro[:100], 40.0, RATE_HZ))
    # A float32 array selects the float32 filter (test_f32.py); dtype= overrides.
    as_f32 = gyroaid.pt1(gyro[:100].astype(np.float32), 40.0, RATE_HZ)
    assert as_f32.dtype == np.float32
    widened = gyroaid.pt1(gyro[:100].astype(np.float32), 40.0, RATE_HZ, dtype="float64")
    assert widened.dtype == np.float64
    np.testing.assert_array_equal(
        widened, gyroaid.pt1(gyro[:100].astype(np.float32).astype(np.float64), 40.0, RATE_HZ)
    )


def test_simulate_default_platform_truth_and_noise():
    p = gyroaid.Platform.default()
    assert p.sample_rate_hz == 800.0
    motion = {"sine_rate": {"axes": "x", "amplitude_rad_s": 0.2, "frequency_hz": 2.0}}
    d = gyroaid.simulate(p, motion, duration_s=2.0, seed=5, dataframe=False)
    assert len(d["t_s"]) == 1600
    np.testing.assert_allclose(d["t_s"][1], 1 / 800.0, rtol=1e-15)
    # The truth is the commanded sine (closed form) and its derivative.
    t = d["t_s"]
    np.testing.assert_allclose(d["rate_true_x_rad_s"], 0.2 * np.sin(2 * math.pi * 2.0 * t), atol=1e-12)
    np.testing.assert_allclose(
        d["alpha_true_x_rad_s2"], 0.2 * 2 * math.pi * 2.0 * np.cos(2 * math.pi * 2.0 * t), atol=1e-9
    )
    gyro = [k for k in d if k.startswith("gyro") and k.endswith("_rad_s")]
    assert gyro, list(d)
    # Same seed, same record; another seed, another noise.
    again = gyroaid.simulate(p, motion, duration_s=2.0, seed=5, dataframe=False)
    other = gyroaid.simulate(p, motion, duration_s=2.0, seed=6, dataframe=False)
    np.testing.assert_array_equal(d[gyro[0]], again[gyro[0]])
    assert not np.array_equal(d[gyro[0]], other[gyro[0]])
    with pytest.raises(ValueError, match="`motion` must be"):
        gyroaid.simulate(p, "spinning")


def test_simulate_dataframe_and_platform_errors(tmp_path):
    pd = pytest.importorskip("pandas")
    df = gyroaid.simulate(gyroaid.Platform.default(), duration_s=0.5)
    assert isinstance(df, pd.DataFrame) and len(df) == 400
    bad = tmp_path / "bad.toml"
    bad.write_text("sample_rate_hz = -5\n")
    with pytest.raises(ValueError, match="bad.toml|sample_rate_hz"):
        gyroaid.Platform.from_file(bad)
    with pytest.raises(ValueError, match="missing.toml"):
        gyroaid.Platform.from_file(tmp_path / "missing.toml")
