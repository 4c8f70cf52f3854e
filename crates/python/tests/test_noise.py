"""gyroaid's noise analysis against allantools and scipy on the same arrays.

Tolerances: deviations within 1e-9 relative of allantools 2024.06 (both are exact sums in
double precision, summed in different orders; the gyroaid sums are compensated), term counts
equal; Welch PSD within 1e-10 relative of scipy.signal.welch (same FFT lengths, different FFT
code) plus 1e-14 of the peak for bins near zero.
"""

import math

import allantools
import numpy as np
import pytest
import scipy.signal

import gyroaid

RATE_HZ = 100.0


@pytest.fixture(scope="module")
def gyro():
    # White rate noise (angle random walk) plus a random walk of the rate and a bias.
    rng = np.random.default_rng(16)
    n = 50_000
    white = 0.01 * rng.standard_normal(n)
    walk = np.cumsum(1e-5 * rng.standard_normal(n))
    return 0.02 + white + walk


@pytest.mark.parametrize("kind", ["adev", "oadev", "mdev", "hdev", "ohdev"])
@pytest.mark.parametrize("taus", ["octave", "decade"])
def test_allan_matches_allantools(gyro, kind, taus):
    ours = gyroaid.allan(gyro, RATE_HZ, kind=kind, taus=taus)
    theirs = getattr(allantools, kind)(gyro, rate=RATE_HZ, data_type="freq", taus=taus)
    t_tau, t_dev, _, t_n = theirs
    common = np.intersect1d(np.round(ours.tau_s, 9), np.round(t_tau, 9))
    assert len(common) >= 5, (ours.tau_s, t_tau)
    for tau in common:
        i = int(np.argmin(abs(ours.tau_s - tau)))
        j = int(np.argmin(abs(t_tau - tau)))
        assert ours.n[i] == t_n[j], (kind, tau)
        assert ours.deviation[i] == pytest.approx(t_dev[j], rel=1e-9), (kind, tau)
    assert len(ours) == len(ours.tau_s) == len(ours.ci_low) == len(ours.alpha)
    ok = np.isfinite(ours.ci_low)
    assert ok.any()
    assert np.all(ours.ci_low[ok] <= ours.deviation[ok])
    assert np.all(ours.deviation[ok] <= ours.ci_high[ok])


def test_allan_explicit_taus_and_phase(gyro):
    taus = [0.01, 0.1, 1.0, 10.0]
    ours = gyroaid.allan(gyro, RATE_HZ, taus=taus)
    _, t_dev, _, _ = allantools.oadev(gyro, rate=RATE_HZ, data_type="freq", taus=taus)
    np.testing.assert_allclose(ours.tau_s, taus, rtol=1e-12)
    np.testing.assert_allclose(ours.deviation, t_dev, rtol=1e-9)
    # The angle (the integral of the rate) gives the same deviations as the rate.
    phase = np.concatenate([[0.0], np.cumsum(gyro) / RATE_HZ])
    from_phase = gyroaid.allan(phase, RATE_HZ, taus=taus, data="phase")
    np.testing.assert_allclose(from_phase.deviation, ours.deviation, rtol=1e-7)


def test_allan_white_noise_has_the_closed_form_level():
    # For white rate noise of density N, sigma(tau) = N / sqrt(tau) (IEEE-952), and the
    # noise identified at short tau is white FM (alpha = 0).
    rng = np.random.default_rng(1)
    sigma = 0.01
    y = sigma * rng.standard_normal(200_000)
    a = gyroaid.allan(y, RATE_HZ, taus="octave")
    n_density = sigma / math.sqrt(RATE_HZ)
    expected = n_density / np.sqrt(a.tau_s[:8])
    np.testing.assert_allclose(a.deviation[:8], expected, rtol=0.05)
    assert set(a.alpha[:6]) == {0.0}


@pytest.mark.parametrize(
    "kind", ["tdev", "totdev", "mtotdev", "ttotdev", "htotdev", "tierms", "mtie"]
)
@pytest.mark.parametrize("data", ["freq", "phase"])
def test_extended_estimators_match_allantools(gyro, kind, data):
    # 1500 points keep allantools' Python loops (MTOTDEV, HTOTDEV) to seconds. Theo1 (its
    # τ = 0.75·m convention) is compared with allantools through the library's goldens.
    y = gyro[:1500]
    taus = [0.01, 0.02, 0.05, 0.1, 0.2, 0.4]
    ours = gyroaid.allan(
        y, RATE_HZ, kind=kind, taus=taus, data="phase" if data == "phase" else "rate"
    )
    theirs = getattr(allantools, kind)(y, rate=RATE_HZ, data_type=data, taus=taus)
    t_tau, t_dev, _, t_n = theirs
    common = np.intersect1d(np.round(ours.tau_s, 9), np.round(t_tau, 9))
    assert len(common) >= 4, (ours.tau_s, t_tau)
    for tau in common:
        i = int(np.argmin(abs(ours.tau_s - tau)))
        j = int(np.argmin(abs(t_tau - tau)))
        assert ours.n[i] == t_n[j], (kind, tau)
        assert ours.deviation[i] == pytest.approx(t_dev[j], rel=1e-9), (kind, tau)


def test_tau_sets_parse_as_the_command_line(gyro):
    # One parser (the analysis crate's TauSpec::parse) for both: a comma list in a string.
    a = gyroaid.allan(gyro, RATE_HZ, taus="0.01, 0.1,1")
    b = gyroaid.allan(gyro, RATE_HZ, taus=[0.01, 0.1, 1.0])
    np.testing.assert_array_equal(a.deviation, b.deviation)
    f = gyroaid.allan(gyro, RATE_HZ, data="frequency", taus="octave")
    np.testing.assert_array_equal(f.deviation, gyroaid.allan(gyro, RATE_HZ).deviation)


def test_allan_errors_name_the_parameter(gyro):
    with pytest.raises(ValueError, match="`kind` must be one of adev, oadev"):
        gyroaid.allan(gyro, RATE_HZ, kind="weekly")
    with pytest.raises(ValueError, match="`taus` must be"):
        gyroaid.allan(gyro, RATE_HZ, taus="weekly")
    with pytest.raises(ValueError, match="`taus` must be"):
        gyroaid.allan(gyro, RATE_HZ, taus=[1.0, -2.0])
    with pytest.raises(ValueError, match="`rate_hz` must be finite and > 0"):
        gyroaid.allan(gyro, 0.0)
    with pytest.raises(ValueError, match="`y` is empty"):
        gyroaid.allan([], RATE_HZ)
    with pytest.raises(ValueError, match="not finite"):
        gyroaid.allan(np.array([1.0, np.nan] * 100), RATE_HZ)


@pytest.mark.parametrize(
    "kwargs",
    [
        {},
        {"nperseg": 1024},
        {"nperseg": 1000, "noverlap": 100, "window": "hamming", "detrend": "linear"},
        {"nperseg": 512, "window": "blackman", "average": "median"},
        {"nperseg": 256, "window": "flattop", "detrend": False, "scaling": "spectrum"},
        {"nperseg": 300, "nfft": 512, "window": "boxcar"},
    ],
)
def test_welch_matches_scipy(gyro, kwargs):
    f, p = gyroaid.welch(gyro, RATE_HZ, **kwargs)
    sf, sp = scipy.signal.welch(gyro, fs=RATE_HZ, **kwargs)
    np.testing.assert_allclose(f, sf, rtol=1e-12)
    np.testing.assert_allclose(p, sp, rtol=1e-10, atol=1e-14 * sp.max())


def test_welch_custom_window_and_errors(gyro):
    w = scipy.signal.get_window("hann", 128)
    f, p = gyroaid.welch(gyro, RATE_HZ, window=w)
    sf, sp = scipy.signal.welch(gyro, fs=RATE_HZ, window=w)
    np.testing.assert_allclose(p, sp, rtol=1e-10, atol=1e-14 * sp.max())
    with pytest.raises(ValueError, match="noverlap"):
        gyroaid.welch(gyro, RATE_HZ, nperseg=128, noverlap=128)
    with pytest.raises(ValueError, match="`window` must be one of"):
        gyroaid.welch(gyro, RATE_HZ, window="kaiser")


def test_ieee952_reads_the_white_noise_level():
    rng = np.random.default_rng(3)
    sigma = 0.01
    y = sigma * rng.standard_normal(400_000)
    n_density = sigma / math.sqrt(RATE_HZ)  # rad/s/sqrt(Hz) = rad/sqrt(s)
    for method in ["fit", "slopes"]:
        t = gyroaid.ieee952(y, RATE_HZ, method=method)
        arw = t["angle_random_walk_rad_rt_s"]
        assert arw is not None, method
        assert arw["value"] == pytest.approx(n_density, rel=0.03), method
        assert isinstance(t["allan"], gyroaid.Allan)


def test_noise_levels_closed_form(gyro):
    lv = gyroaid.noise_levels(gyro, RATE_HZ)
    assert lv["samples"] == len(gyro)
    assert lv["mean"] == pytest.approx(np.mean(gyro), rel=1e-12)
    assert lv["rms"] == pytest.approx(np.std(gyro), rel=1e-12)
    assert lv["paper_level_per_rt_hz"] == pytest.approx(np.std(gyro) / math.sqrt(RATE_HZ / 2), rel=1e-12)
    with pytest.raises(ValueError, match="sample 1 is not finite"):
        gyroaid.noise_levels([0.0, math.inf, 1.0], RATE_HZ)
