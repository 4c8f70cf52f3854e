"""gyroaid: rate-gyro noise analysis and accelerometer-aided rate filters over numpy arrays.

Units are SI: rates in rad/s, angular accelerations in rad/s^2, times in s, frequencies in Hz.
Every function takes any array-like of floats (contiguous float64 arrays are read in place) and
returns numpy arrays. Bad input raises ValueError with a message naming the parameter.

The filters compute in float64 or float32 (`dtype`): by default in the float type of the gyro
input (a float32 numpy array selects the float32 filter, anything else float64), or as
`dtype="float32"` / `np.float32` / `"float64"` say; the result has that dtype. The float32
filters are the C library's `_f32` filters, bit for bit (each input rounded to float32 first).
"""

import os
from typing import Dict, List, Literal, Optional, Sequence, TypedDict, Union

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = npt.ArrayLike
Array = npt.NDArray[np.float64]
FloatArray = Union[npt.NDArray[np.float64], npt.NDArray[np.float32]]
"""float64, or float32 for a float32 filter."""
Dtype = Union[str, type, np.dtype]
"""None (follow the gyro input), "float64", "float32", np.float32, np.dtype("float32")."""
Objective = Literal["rate", "noise", "los"]
AllanKind = Literal[
    "adev", "oadev", "mdev", "tdev", "hdev", "ohdev", "totdev", "mtotdev", "ttotdev",
    "htotdev", "theo1", "theobr", "theoh", "tierms", "tie", "mtie",
]
Taus = Union[str, Sequence[float]]

class Allan:
    """An Allan-family curve, one entry per averaging time (allantools / Stable32 conventions)."""

    kind: str
    """The estimator: "adev", "oadev", "mdev", "hdev" or "ohdev"."""
    tau_s: Array
    """Averaging times tau, s."""
    m: Array
    """Averaging factors m = tau * rate_hz."""
    deviation: Array
    """The deviation sigma(tau), in the unit of the rate data (rad/s for a gyro)."""
    n: Array
    """Number of terms in each sum (Stable32's #; allantools' ns)."""
    ci_low: Array
    """Lower bound of the confidence interval, unit of the rate data (NaN where none)."""
    ci_high: Array
    """Upper bound of the confidence interval (NaN where none)."""
    alpha: Array
    """Dominant power-law noise alpha (S_y ~ f^alpha): 0 angle random walk, -1 bias
    instability, -2 rate random walk, 2/1 white/flicker phase noise; NaN where not identified."""
    edf: Array
    """Equivalent degrees of freedom (Greenhall), NaN where none."""
    def __len__(self) -> int: ...

def allan(
    y: ArrayLike,
    rate_hz: float,
    kind: AllanKind = "oadev",
    taus: Optional[Taus] = "octave",
    data: Literal["rate", "frequency", "freq", "phase"] = "rate",
    confidence: Optional[float] = 0.683,
) -> Allan:
    """Allan-family deviation of y sampled at rate_hz (Hz).

    kind: "adev" (non-overlapping), "oadev" (overlapping, IEEE-952's), "mdev" (modified),
    "tdev" (time, tau·MDEV/sqrt(3)), "hdev" (Hadamard), "ohdev" (overlapping Hadamard),
    "totdev", "mtotdev", "ttotdev", "htotdev" (total deviations), "theo1", "theobr", "theoh"
    (tau = 0.75·m/rate_hz, even m, for Theo1/TheoBR), "tierms" (or "tie") and "mtie"; the
    same estimators and term counts as allantools' functions of those names (Theo1: allantools
    counts its inner terms). TDEV, TTOTDEV, TIE rms and MTIE are in the phase unit (rate unit
    × s).
    taus: "octave" (m = 1, 2, 4, ...), "decade" (1, 2, 4, 10, 20, 40, ...), "all",
    "N-per-decade" (e.g. "10-per-decade"), a comma-separated list of seconds ("0.1,1,10", the
    command line's spelling), or a sequence of averaging times in seconds (rounded to
    multiples of 1/rate_hz; a tau the record cannot support is left out).
    data: "rate" or "frequency" (y is a rate, e.g. rad/s, or a fractional frequency;
    allantools' data_type="freq") or "phase" (y is an angle in rad or a time error in s, one
    value per 1/rate_hz; N + 1 phase points are N rate points; deviations in the phase unit
    per second).
    confidence: level of the chi-square interval (0.683 = 1 sigma, as Stable32); None skips
    the noise identification and the intervals (faster; ci_*, alpha and edf are NaN).
    """

def welch(
    x: ArrayLike,
    rate_hz: float,
    nperseg: Optional[int] = None,
    noverlap: Optional[int] = None,
    window: Union[str, ArrayLike, None] = "hann",
    detrend: Union[Literal["constant", "linear"], Literal[False], None] = "constant",
    average: Literal["mean", "median"] = "mean",
    nfft: Optional[int] = None,
    scaling: Literal["density", "spectrum"] = "density",
) -> tuple[Array, Array]:
    """Welch's PSD with scipy.signal.welch's semantics (one-sided, periodic windows).

    Returns (f_hz, psd): bin frequencies, Hz, and the one-sided power spectral density in
    u^2/Hz for an input in u (e.g. (rad/s)^2/Hz), or the power spectrum in u^2 with
    scaling="spectrum". nperseg defaults to 256 (clipped to the record), noverlap to
    nperseg // 2, nfft to nperseg. window: "hann", "hamming", "blackman", "flattop",
    "bartlett", "boxcar" or an array of nperseg values.
    """

class Ieee952Term(TypedDict):
    value: float
    """The coefficient, SI (see the key of the term)."""
    uncertainty: float
    """1-sigma uncertainty, same unit."""
    tau_min_s: float
    tau_max_s: float
    points: int

class Ieee952(TypedDict, total=False):
    method: str
    quantization_rad: Optional[Ieee952Term]
    angle_random_walk_rad_rt_s: Optional[Ieee952Term]
    bias_instability_rad_s: Optional[Ieee952Term]
    rate_random_walk_rad_s_rt_s: Optional[Ieee952Term]
    rate_ramp_rad_s2: Optional[Ieee952Term]
    reduced_chi2: float
    points: int
    allan: Allan

def ieee952(
    y: ArrayLike,
    rate_hz: float,
    method: Literal["fit", "slopes"] = "fit",
    taus: Optional[Taus] = "octave",
    data: Literal["rate", "phase"] = "rate",
) -> Ieee952:
    """IEEE Std 952 noise terms of a gyro rate record y (rad/s) from its overlapping Allan
    deviation: quantization Q (rad), angle random walk N (rad/sqrt(s)), bias instability B
    (rad/s), rate random walk K (rad/s/sqrt(s)), rate ramp R (rad/s^2). method="fit" is the
    weighted non-negative least-squares fit of the five-term model; "slopes" reads each term
    where the curve has its slope. A term absent from the data is None. The curve used is
    under "allan"."""

class NoiseLevels(TypedDict):
    samples: int
    rate_hz: float
    mean: float
    """Mean (bias), unit of x."""
    rms: float
    """RMS about the mean (1/n), unit of x."""
    paper_level_per_rt_hz: float
    """The paper's level rms / sqrt(rate_hz / 2), unit of x per sqrt(Hz)."""

def noise_levels(x: ArrayLike, rate_hz: float) -> NoiseLevels:
    """Mean, RMS and the paper's noise level of x (finite samples, at least 2)."""

class Filter:
    """A per-sample rate filter (construct a subclass). The state continues across calls."""

    uses_acceleration: bool
    """Whether step reads the angular acceleration."""
    steady_gain: Optional[float]
    """Steady-state gain K of the Kalman filters (None for the low-passes)."""
    crossover_hz: Optional[float]
    """Complementary-filter crossover -ln(1 - K) * rate_hz / (2 pi), Hz (None for low-passes);
    for Optimal the frequency where the gyro path's gain falls to 1/sqrt(2) (None gyro-only)."""
    dtype: Literal["float64", "float32"]
    """The float type the filter computes in."""
    lag_samples: int
    """Samples between an input and the estimate returned for it (0; L for a Smoother)."""
    def step(self, gyro_rad_s: float, alpha_rad_s2: float = ...) -> float:
        """One sample: gyro rate (rad/s) and angular acceleration (rad/s^2; NaN when missing,
        ignored by the low-passes). Returns the rate estimate, rad/s."""
    def run(self, gyro_rad_s: ArrayLike, alpha_rad_s2: Optional[ArrayLike] = None) -> FloatArray:
        """A block of samples, continuing from the current state; estimates in rad/s, in the
        filter's dtype."""
    def reset(self, x0: float) -> None:
        """Restart at the rate x0 (rad/s), as if it had been constant forever."""

class Kalman(Filter):
    """The paper's time-varying rate Kalman filter (Lin et al. 2011, eqs. 6-10), physical
    reading: r is the variance of one gyro sample's noise, (rad/s)^2; q the variance of the
    measured angular acceleration's noise, (rad/s^2)^2 (P- = P + q / rate_hz^2). Starts at x0
    (rad/s) with the steady-state covariance."""
    def __init__(
        self, rate_hz: float, r: float, q: float, x0: float = 0.0, dtype: Optional[Dtype] = None
    ) -> None: ...

class SteadyKalman(Filter):
    """The Kalman filter at its converged gain K: x = (1 - K)(x + alpha / rate_hz) + K z.
    Give r and q (as Kalman), or the gain K directly."""
    def __init__(
        self,
        rate_hz: float,
        r: Optional[float] = None,
        q: Optional[float] = None,
        x0: float = 0.0,
        gain: Optional[float] = None,
        dtype: Optional[Dtype] = None,
    ) -> None: ...

class BiasKalman(Filter):
    """The bias-aware two-state filter [rate, acceleration bias]; bias_q_per_step is the
    random-walk variance of the bias per step, (rad/s^2)^2."""
    def __init__(
        self,
        rate_hz: float,
        r: float,
        q: float,
        bias_q_per_step: float,
        x0: float = 0.0,
        dtype: Optional[Dtype] = None,
    ) -> None: ...

class Butterworth(Filter):
    """A Butterworth low-pass of order 1-8 (scipy.signal.butter's sections), -3 dB at
    cutoff_hz. Starts at x0 as if the input had been x0 forever (sosfilt_zi * x0)."""
    def __init__(
        self,
        order: int,
        cutoff_hz: float,
        rate_hz: float,
        x0: float = 0.0,
        dtype: Optional[Dtype] = None,
    ) -> None: ...

class Pt1(Filter):
    """The PT1 low-pass of flight controllers: y += k (x - y), k = w / (w + 1),
    w = 2 pi cutoff_hz / rate_hz (Betaflight's gain)."""
    def __init__(
        self, cutoff_hz: float, rate_hz: float, x0: float = 0.0, dtype: Optional[Dtype] = None
    ) -> None: ...

class Notch(Filter):
    """A biquad notch at centre_hz with -3 dB bandwidth bandwidth_hz (the distance between the
    two frequencies of gain 1/sqrt(2)), Hz: scipy.signal.iirnotch(centre_hz,
    Q=centre_hz/bandwidth_hz, fs=rate_hz). Gain exactly 0 at centre_hz and 1 at DC. Both
    frequencies must lie in (0, rate_hz / 2). Starts at x0 as if the input had been x0 forever
    (lfilter_zi * x0)."""
    def __init__(
        self,
        centre_hz: float,
        bandwidth_hz: float,
        rate_hz: float,
        x0: float = 0.0,
        dtype: Optional[Dtype] = None,
    ) -> None: ...

class Optimal(Filter):
    """The optimal (model) filter of one axis of a platform (docs/optimal-filter.md): the
    steady-state Kalman filter of a model whose state carries the rate (state 0, rad/s), the
    angular acceleration and the sensors' bandwidth states, designed by gyroaid's analysis for
    an objective: "rate" (least rate error for the motion prior of jerk density
    jerk_density_rad_s3_rt_hz, rad/s^3/sqrt(Hz)), "noise" (lowest static noise that still
    tracks the 15 Hz test sine) or "los" (least line-of-sight jitter of the stabilization
    loop). platform: the sensors (default Platform.default()); rate_hz: the sample rate of the
    data (default the platform's; the same sensors discretized at this rate); axis: "x", "y" or
    "z"; gyro_only: the model without accelerometers (step then ignores alpha). Starts at the
    steady state of a constant gyro x0 (rad/s) and zero acceleration.

    The model and steady filter are attributes (numpy, SI, row-major), and c_source() prints
    them for the C library's gyroaid_optimal_init (docs/c-api.md)."""
    def __init__(
        self,
        platform: Optional[Platform] = None,
        rate_hz: Optional[float] = None,
        objective: Objective = "rate",
        axis: str = "x",
        gyro_only: bool = False,
        jerk_density_rad_s3_rt_hz: Optional[float] = None,
        x0: float = 0.0,
        dtype: Optional[Dtype] = None,
    ) -> None: ...
    sample_period_s: float
    """T, s."""
    phi: npt.NDArray[np.float64]
    """Phi, the state transition over one sample (states x states): x_k+1 = Phi x_k + w_k."""
    q: npt.NDArray[np.float64]
    """Q = E[w w^T], the process-noise covariance per sample (states x states), SI."""
    h: npt.NDArray[np.float64]
    """H (measurements x states): z = H x + v, row 0 the gyro (rad/s), row 1 the angular
    acceleration (rad/s^2)."""
    r: npt.NDArray[np.float64]
    """R = E[v v^T] (measurements x measurements): (rad/s)^2, (rad/s^2)^2."""
    gain: npt.NDArray[np.float64]
    """K, the steady gain (states x measurements): x_k = A x_k-1 + K z_k."""
    p_prior: npt.NDArray[np.float64]
    """The steady a-priori covariance P, root of the discrete Riccati equation."""
    closed_loop: npt.NDArray[np.float64]
    """A = (I - K H) Phi."""
    labels: list[str]
    """A name per state: "rate", "accel", "gyro0", "accel0.0", ..."""
    objective: Objective
    model_rate_std_rad_s: float
    """The rate error's standard deviation the model expects, rad/s."""
    accel_noise_scale: float
    """Factor on the accelerometer noise density the design assumed (1 but for "los")."""
    def c_source(self, name: str = "gyroaid_model") -> str:
        """C source of the model for gyroaid_optimal_init / gyroaid_optimal_gyro_init:
        static const double NAME_t_s, NAME_phi[], NAME_q[], NAME_h[], NAME_r[] (row-major,
        every number printed to round-trip exactly)."""

class Smoother(Filter):
    """The fixed-lag smoother of the same model (Anderson & Moore 7.3): at each step it returns
    the rate of the sample lag_ms ago (rounded to whole samples, lag_samples), estimated from
    every sample up to now; lag 0 is the Optimal filter. Computes in float64. The stream's
    first lag_samples outputs are estimates of the rate before the start (x0)."""
    def __init__(
        self,
        lag_ms: float,
        platform: Optional[Platform] = None,
        rate_hz: Optional[float] = None,
        objective: Objective = "rate",
        axis: str = "x",
        gyro_only: bool = False,
        jerk_density_rad_s3_rt_hz: Optional[float] = None,
        x0: float = 0.0,
    ) -> None: ...

def kalman(
    gyro_rad_s: ArrayLike,
    alpha_rad_s2: ArrayLike,
    rate_hz: float,
    r: float,
    q: float,
    x0: Optional[float] = None,
    dtype: Optional[Dtype] = None,
) -> FloatArray:
    """The Kalman filter (see Kalman) over arrays of the gyro rate (rad/s) and the angular
    acceleration (rad/s^2, NaN where missing); returns the rate estimate, rad/s. x0 defaults
    to the first finite gyro sample; dtype as in the module docs."""

def steady_kalman(
    gyro_rad_s: ArrayLike,
    alpha_rad_s2: ArrayLike,
    rate_hz: float,
    r: Optional[float] = None,
    q: Optional[float] = None,
    x0: Optional[float] = None,
    gain: Optional[float] = None,
    dtype: Optional[Dtype] = None,
) -> FloatArray:
    """The steady-state filter (see SteadyKalman) over arrays; rad/s."""

def bias_kalman(
    gyro_rad_s: ArrayLike,
    alpha_rad_s2: ArrayLike,
    rate_hz: float,
    r: float,
    q: float,
    bias_q_per_step: float,
    x0: Optional[float] = None,
    dtype: Optional[Dtype] = None,
) -> FloatArray:
    """The bias-aware filter (see BiasKalman) over arrays; rad/s."""

def butterworth(
    x: ArrayLike,
    order: int,
    cutoff_hz: float,
    rate_hz: float,
    x0: Optional[float] = None,
    dtype: Optional[Dtype] = None,
) -> FloatArray:
    """A Butterworth low-pass over an array (scipy's sosfilt with zi = sosfilt_zi * x0); a
    sample that is not finite gives NaN and leaves the filter as it was. x0 defaults to the
    first finite sample."""

def pt1(
    x: ArrayLike,
    cutoff_hz: float,
    rate_hz: float,
    x0: Optional[float] = None,
    dtype: Optional[Dtype] = None,
) -> FloatArray:
    """The PT1 low-pass over an array (see Pt1)."""

def notch(
    x: ArrayLike,
    centre_hz: float,
    bandwidth_hz: float,
    rate_hz: float,
    x0: Optional[float] = None,
    dtype: Optional[Dtype] = None,
) -> FloatArray:
    """The notch (see Notch) over an array, in the units of x: scipy's lfilter of
    iirnotch(centre_hz, centre_hz / bandwidth_hz, fs=rate_hz) with zi = lfilter_zi * x0; a
    sample that is not finite gives NaN and leaves the filter as it was. x0 defaults to the
    first finite sample."""

def optimal(
    gyro_rad_s: ArrayLike,
    alpha_rad_s2: Optional[ArrayLike] = None,
    rate_hz: Optional[float] = None,
    platform: Optional[Platform] = None,
    objective: Objective = "rate",
    axis: str = "x",
    jerk_density_rad_s3_rt_hz: Optional[float] = None,
    x0: Optional[float] = None,
    dtype: Optional[Dtype] = None,
) -> FloatArray:
    """The optimal filter (see Optimal) over arrays of the gyro rate (rad/s) and the angular
    acceleration (rad/s^2, NaN where missing; None: the gyro-only model), sampled at rate_hz
    (default the platform's); returns the rate estimate, rad/s. Starts at the steady state of
    a constant gyro x0 (default the first finite gyro sample) and zero acceleration."""

def smoother(
    gyro_rad_s: ArrayLike,
    alpha_rad_s2: Optional[ArrayLike] = None,
    rate_hz: Optional[float] = None,
    platform: Optional[Platform] = None,
    objective: Objective = "rate",
    lag_ms: float = 10.0,
    axis: str = "x",
    jerk_density_rad_s3_rt_hz: Optional[float] = None,
) -> Array:
    """The fixed-lag smoother (see Smoother) over a record: out[j] is the rate at sample j
    (rad/s) from every sample up to j + L, L = lag_ms in samples (fewer at the end of the
    record, down to the filter for the last sample). Starts at the steady state of the first
    finite samples. float64."""

class LogTable(TypedDict):
    source: str
    """Where the data came from: the file and the topic."""
    time_s: Array
    """Time of each sample, s since boot of the flight controller (from the log's own time)."""
    columns: dict[str, Array]
    """The fields, by the log's names (gyroADC[0], gyro_rad[2]), each as long as time_s."""
    units: dict[str, str]
    """The unit of each column: an SI unit ("rad/s", "m/s^2") under scaling="si", or a
    description of the logged number."""
    damage: str
    """What was skipped while decoding, in words ("no damage" for an intact log)."""
    clean: bool

def read_log(
    path: Union[str, "os.PathLike[str]"],
    fields: Optional[Sequence[str]] = None,
    topic: Optional[str] = None,
    log: int = 0,
    scaling: Literal["si", "as_logged"] = "si",
    time: Optional[str] = None,
) -> LogTable:
    """Reads a PX4 ULog (.ulg), a Betaflight/INAV/EmuFlight blackbox log (.bbl, .bfl, .txt) or
    a CSV log (plain or gzip), the format told by content. fields: selections such as "gyro_rad[0..2]", "gyroADC",
    "motor[..]" (None: every field of the topic); topic: a ULog message ("sensor_combined",
    "sensor_gyro:1") or a blackbox frame kind ("main"), None to pick the topic holding the
    fields; log: which log of a multi-log blackbox file, from 0. Under scaling="si" gyro rates
    are rad/s and accelerations m/s^2. Damaged records are skipped and reported under
    "damage"; an unreadable file raises ValueError naming the file and byte offset.
    CSV is read by the command line's reader: columns by header text (units in brackets,
    `gyro_x[deg/s]`, converted to SI unless scaling="as_logged"; no unit: a plain number), the
    time from `time` (a column, with its unit: "timestamp[us]") or a `t`/`time` column, gaps
    kept, irregular steps accepted, exactly repeated rows dropped (counted under "damage");
    a bad cell raises ValueError naming the file, line and column."""

def summarize(
    path: Union[str, "os.PathLike[str]"],
    kind: Literal["noise", "filter", "delay", "tune"] = "noise",
    **settings: Union[str, int, float, bool, Sequence[Union[str, int, float]], None],
) -> List[Dict[str, Union[str, int, float, bool, None]]]:
    """One log's rows of the summary table that `gyroaid KIND logs/ --out DIR` writes to
    DIR/summary.csv, computed by the same Rust code, writing no file: the function a
    distributed engine maps over a bucket of logs (docs/fleet.md). One dict per column (axis,
    or signal and frequency), keyed by the summary's header cells with their units
    ("arw_n_fit[deg/sqrt(h)]"), in the CSV's column order. settings are the command's flags:
    columns=["gyro_x", "gyro_y"] is `--columns gyro_x,gyro_y`, paper_literal=True is
    `--paper-literal`; no `out`. A log that cannot be analysed is one row with status "failed"
    and its error, as in the summary; bad settings raise ValueError."""

class Platform:
    """A validated platform: its gyros and accelerometers, their noise and geometry, the sample
    rate (docs/platform-file.md). SI inside."""

    name: str
    sample_rate_hz: float
    """Sample rate, Hz."""
    axes: list[str]
    """The sensed axes, "x", "y", "z"."""
    @staticmethod
    def from_file(path: Union[str, "os.PathLike[str]"]) -> "Platform":
        """Reads and validates a platform file; ValueError names the file, line and column."""
    @staticmethod
    def default() -> "Platform":
        """The paper's two-axis platform at 800 Hz."""

def simulate(
    platform: Platform,
    motion: Union[Literal["stationary"], dict, None] = None,
    duration_s: float = 10.0,
    seed: int = 1,
    dataframe: Optional[bool] = None,
) -> "dict[str, Array] | pandas.DataFrame":
    """Simulates the platform's sensors through a motion: "stationary" (the default; level, in
    gravity) or {"sine_rate": {"axes": "xy", "amplitude_rad_s": A, "frequency_hz": F}}.
    duration_s: record length, s; seed: of every random stream. Returns columns named with
    their SI unit: t_s; each gyro <column>_rad_s; each accelerometer <column>_m_s2; the truth
    rate_true_<axis>_rad_s and alpha_true_<axis>_rad_s2. A pandas DataFrame when pandas is
    installed (dataframe=None) or asked for (True), else a dict of numpy arrays."""
