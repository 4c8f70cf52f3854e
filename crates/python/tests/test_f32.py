"""The float32 filters (dtype="float32", or a float32 input array) against the C library's
`_f32` functions called through ctypes on the same samples: bit for bit, since both run the
core's f32 filters sample by sample. And against the float64 filters: within 2e-5 rad/s on a
0.3 rad/s signal (float32 rounding, about 6e-8 relative per operation, accumulated by the
recursions).

The C library is the shared one cargo builds (`cargo build --release -p gyroaid-ffi`, or the
workspace's tests, as .ci/run does before this); the comparison with C is skipped with a notice
when it has not been built.
"""

import ctypes
import math
import pathlib

import numpy as np
import pytest

import gyroaid

RATE_HZ = 800.0
T = 1.0 / RATE_HZ
R = 3.05e-6
Q = 1.73e-3
ROOT = pathlib.Path(__file__).resolve().parents[3]


def c_library():
    # cargo test leaves the fresh build in deps/; cargo build also copies it one level up.
    for d in ["target/release/deps", "target/release"]:
        lib = ROOT / d / "libgyroaid_ffi.so"
        if lib.is_file():
            return ctypes.CDLL(str(lib))
    pytest.skip(f"skip: {ROOT}/target/release/libgyroaid_ffi.so not built "
                "(cargo build --release -p gyroaid-ffi)")


@pytest.fixture(scope="module")
def signals():
    rng = np.random.default_rng(3)
    n = 3000
    t = np.arange(n) * T
    w = 0.3 * np.sin(2 * math.pi * 2 * t)
    a = 0.3 * 2 * math.pi * 2 * np.cos(2 * math.pi * 2 * t)
    gyro = (w + 3e-3 * rng.standard_normal(n)).astype(np.float32)
    alpha = (a + 0.05 * rng.standard_normal(n)).astype(np.float32)
    gyro[700] = np.nan  # a missing sample of each
    alpha[1200] = np.nan
    return gyro, alpha


D, F, I, P = ctypes.c_double, ctypes.c_float, ctypes.c_int, ctypes.c_void_p


def run_c(lib, name, init_args, gyro, alpha=None):
    """NAME_init(f, *init_args) then NAME_step over the samples, in a caller-owned buffer."""
    storage = (ctypes.c_uint64 * 512)()
    init = getattr(lib, name + "_init")
    init.restype = I
    init.argtypes = [P] + [t for t, _ in init_args]
    assert init(ctypes.addressof(storage), *[v for _, v in init_args]) == 0, name
    step = getattr(lib, name + "_step")
    step.restype = F
    step.argtypes = [P, F] if alpha is None else [P, F, F]
    f = ctypes.addressof(storage)
    if alpha is None:
        return np.array([step(f, float(z)) for z in gyro], dtype=np.float32)
    return np.array([step(f, float(z), float(a)) for z, a in zip(gyro, alpha)], dtype=np.float32)


def doubles(m):
    m = np.ascontiguousarray(m, dtype=np.float64).ravel()
    return (D * m.size)(*m)


def cases(gyro, alpha):
    x0 = float(gyro[0])
    o = gyroaid.Optimal()
    og = gyroaid.Optimal(gyro_only=True)

    def model(d):
        return [(D, d.sample_period_s), (P, ctypes.cast(doubles(d.phi), P)),
                (P, ctypes.cast(doubles(d.q), P)), (P, ctypes.cast(doubles(d.h), P)),
                (P, ctypes.cast(doubles(d.r), P))]

    return [
        ("gyroaid_kalman_f32", [(D, T), (D, R), (D, Q), (F, x0)], True,
         lambda g, a, **k: gyroaid.kalman(g, a, RATE_HZ, R, Q, **k)),
        ("gyroaid_steady_kalman_f32", [(D, T), (D, R), (D, Q), (F, x0)], True,
         lambda g, a, **k: gyroaid.steady_kalman(g, a, RATE_HZ, R, Q, **k)),
        ("gyroaid_bias_kalman_f32", [(D, T), (D, R), (D, Q), (D, 1e-9), (F, x0)], True,
         lambda g, a, **k: gyroaid.bias_kalman(g, a, RATE_HZ, R, Q, 1e-9, **k)),
        ("gyroaid_butterworth_f32", [(ctypes.c_uint32, 4), (D, 90.0), (D, RATE_HZ), (F, x0)],
         False, lambda g, a, **k: gyroaid.butterworth(g, 4, 90.0, RATE_HZ, **k)),
        ("gyroaid_pt1_f32", [(D, 40.0), (D, RATE_HZ), (F, x0)], False,
         lambda g, a, **k: gyroaid.pt1(g, 40.0, RATE_HZ, **k)),
        ("gyroaid_notch_f32", [(D, 120.0), (D, 30.0), (D, RATE_HZ), (F, x0)], False,
         lambda g, a, **k: gyroaid.notch(g, 120.0, 30.0, RATE_HZ, **k)),
        ("gyroaid_optimal_f32", model(o) + [(F, x0)], True,
         lambda g, a, **k: gyroaid.optimal(g, a, RATE_HZ, **k)),
        ("gyroaid_optimal_gyro_f32", model(og) + [(F, x0)], False,
         lambda g, a, **k: gyroaid.optimal(g, rate_hz=RATE_HZ, **k)),
    ]


def test_float32_filters_equal_the_c_library_bit_for_bit(signals):
    lib = c_library()
    gyro, alpha = signals
    for name, init_args, uses_alpha, py in cases(gyro, alpha):
        ours = py(gyro, alpha)  # float32 input: the float32 filter
        assert ours.dtype == np.float32, name
        theirs = run_c(lib, name, init_args, gyro, alpha if uses_alpha else None)
        np.testing.assert_array_equal(ours, theirs, err_msg=name)
        assert np.isfinite(ours).sum() >= len(ours) - 1, name


def test_float32_filters_follow_the_float64_ones(signals):
    gyro, alpha = signals
    for name, _, _, py in cases(gyro, alpha):
        f32 = py(gyro, alpha)
        # dtype= overrides the input's float type, both ways.
        f64 = py(gyro, alpha, dtype="float64")
        assert f64.dtype == np.float64
        np.testing.assert_array_equal(py(gyro.astype(np.float64), alpha, dtype=np.float32), f32)
        ok = np.isfinite(f64)
        assert np.abs(f32[ok] - f64[ok]).max() < 2e-5, name


def test_float32_objects(signals):
    gyro, alpha = signals
    k = gyroaid.Kalman(RATE_HZ, R, Q, x0=float(gyro[0]), dtype="float32")
    assert k.dtype == "float32"
    out = k.run(gyro, alpha)
    assert out.dtype == np.float32
    np.testing.assert_array_equal(out, gyroaid.kalman(gyro, alpha, RATE_HZ, R, Q))
    o = gyroaid.Optimal(x0=float(gyro[0]), dtype="float32")
    first = o.step(float(gyro[0]), float(alpha[0]))
    assert first == float(gyroaid.optimal(gyro[:1], alpha[:1], RATE_HZ)[0])
    assert gyroaid.Pt1(40.0, RATE_HZ).dtype == "float64"
    with pytest.raises(ValueError, match="dtype"):
        gyroaid.Pt1(40.0, RATE_HZ, dtype="float16")
