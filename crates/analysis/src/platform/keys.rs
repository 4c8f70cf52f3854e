//! Every key of the platform file, stated once: its unit, the values it allows, and the comment
//! the commented template prints beside it.
//!
//! The validation ([`super::validate`]) checks each value against its entry here and words its
//! errors from it; the template ([`super::render`]) prints the tables in this order with these
//! comments; and the tests hold `docs/platform-file.md` and the serde schema to the same keys,
//! units and ranges. Numbers in the file units of the key's name (degrees, g, µg); the SI
//! conversion is the validation's.

/// One key of a table.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Key {
    /// The key as written in the file.
    pub name: &'static str,
    /// Its unit as the errors and the reference print it (empty: none).
    pub unit: &'static str,
    /// The values it allows.
    pub allowed: Allowed,
    /// The comment beside it in the commented template.
    pub comment: &'static str,
}

/// The values a key allows.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Allowed {
    /// Whatever its type admits (serde checks strings, booleans and axis names); cross-key rules
    /// are the validation's.
    Any,
    /// A finite number, `lo < v ≤ hi` (`lo ≤ v ≤ hi` when `lo_inclusive`).
    Number {
        lo: f64,
        lo_inclusive: bool,
        hi: f64,
    },
    /// A cutoff, `0 < f < fs/2`.
    BelowNyquist,
    /// `[x, y, z]`, every component finite with `|c| ≤ bound`.
    Components { bound: f64 },
    /// A band `[low, high]` with `0 < low < high ≤ hi`.
    Band { hi: f64 },
    /// A filter order, an integer `lo ≤ n ≤ hi`.
    Order { lo: u32, hi: u32 },
    /// One of these names. Serde checks the names of enum keys (a test holds this list to
    /// them); the validation checks a column unit, and takes the first when it is absent.
    OneOf(&'static [&'static str]),
}

/// `lo ≤ v ≤ hi`.
const fn closed(lo: f64, hi: f64) -> Allowed {
    Allowed::Number {
        lo,
        lo_inclusive: true,
        hi,
    }
}

/// `lo < v ≤ hi`.
const fn above(lo: f64, hi: f64) -> Allowed {
    Allowed::Number {
        lo,
        lo_inclusive: false,
        hi,
    }
}

/// A table of the file.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Table {
    /// Its name, `gyro` or `filter`; empty for the top level.
    pub name: &'static str,
    /// Whether it is an array of tables (`[[gyro]]`, one per sensor) or a single table.
    pub array: bool,
    /// The comment line above the header in the template (empty for the top level).
    pub comment: &'static str,
    /// Its keys, in template order.
    pub keys: &'static [Key],
    /// Whether the template shows an unset key as a commented-out line (the top level leaves
    /// its unset keys out).
    pub show_unset: bool,
}

impl Table {
    /// Its header line, `[[gyro]]` or `[filter]` (empty for the top level).
    pub fn header(&self) -> String {
        match (self.name.is_empty(), self.array) {
            (true, _) => String::new(),
            (false, true) => format!("[[{}]]", self.name),
            (false, false) => format!("[{}]", self.name),
        }
    }
}

/// Largest sample rate accepted, Hz.
pub const MAX_SAMPLE_RATE_HZ: f64 = 1e6;

/// Every table, in file order.
pub(crate) const TABLES: [&Table; 5] = [
    &top::TABLE,
    &gyro::TABLE,
    &accelerometer::TABLE,
    &filter::TABLE,
    &log::TABLE,
];

/// The −3 dB bandwidth of a sensor (gyros and accelerometers alike).
pub(crate) const BANDWIDTH_HZ: Key = Key {
    name: "bandwidth_hz",
    unit: "Hz",
    allowed: above(0.0, 1e6),
    comment: "Hz, −3 dB point; absent = ideal sampler",
};

/// The order of a sensor's bandwidth model.
pub(crate) const RESPONSE: Key = Key {
    name: "response",
    unit: "",
    allowed: Allowed::OneOf(&["first-order", "second-order"]),
    comment: "\"first-order\" (default) or \"second-order\"",
};

/// The top level.
pub(crate) mod top {
    use super::{Allowed, Key, MAX_SAMPLE_RATE_HZ, Table, above};

    pub(crate) const NAME: Key = Key {
        name: "name",
        unit: "",
        allowed: Allowed::Any,
        comment: "short name for reports",
    };
    pub(crate) const DESCRIPTION: Key = Key {
        name: "description",
        unit: "",
        allowed: Allowed::Any,
        comment: "free text",
    };
    pub(crate) const SAMPLE_RATE_HZ: Key = Key {
        name: "sample_rate_hz",
        unit: "Hz",
        allowed: above(0.0, MAX_SAMPLE_RATE_HZ),
        comment: "Hz, 0 < fs ≤ 1e6; rate of every gyro and accelerometer channel",
    };
    pub(crate) const AXES: Key = Key {
        name: "axes",
        unit: "",
        allowed: Allowed::OneOf(&["x", "y", "z"]),
        comment: "sensed and filtered rotation axes, from \"x\", \"y\", \"z\"",
    };

    pub(crate) const TABLE: Table = Table {
        name: "",
        array: false,
        comment: "",
        keys: &[NAME, DESCRIPTION, SAMPLE_RATE_HZ, AXES],
        show_unset: false,
    };
}

/// `[[gyro]]`.
pub(crate) mod gyro {
    use super::{Allowed, Key, Table, above, closed};
    pub(crate) use super::{BANDWIDTH_HZ, RESPONSE};

    pub(crate) const NAME: Key = Key {
        name: "name",
        unit: "",
        allowed: Allowed::Any,
        comment: "default: the axis",
    };
    pub(crate) const AXIS: Key = Key {
        name: "axis",
        unit: "",
        allowed: Allowed::Any,
        comment: "\"x\", \"y\" or \"z\", one of `axes`",
    };
    pub(crate) const COLUMN: Key = Key {
        name: "column",
        unit: "",
        allowed: Allowed::Any,
        comment: "log column; default gyro_<axis>",
    };
    pub(crate) const COLUMN_UNIT: Key = Key {
        name: "column_unit",
        unit: "",
        allowed: Allowed::OneOf(&["deg/s", "rad/s"]),
        comment: "\"deg/s\" (default) or \"rad/s\", when the header has no [unit]",
    };
    pub(crate) const NOISE_DENSITY_DEG_S_RT_HZ: Key = Key {
        name: "noise_density_deg_s_rt_hz",
        unit: "°/s/√Hz",
        allowed: closed(0.0, 1e3),
        comment: "°/s/√Hz ≥ 0, white rate noise (or noise_rms_deg_s)",
    };
    pub(crate) const NOISE_RMS_DEG_S: Key = Key {
        name: "noise_rms_deg_s",
        unit: "°/s",
        allowed: closed(0.0, 1e5),
        comment: "°/s ≥ 0, RMS of one sample (instead of the density)",
    };
    pub(crate) const NOISE_FILTERED: Key = Key {
        name: "noise_filtered",
        unit: "",
        allowed: Allowed::Any,
        comment: "false: white to Nyquist (default); true: through the bandwidth",
    };
    pub(crate) const BIAS_DEG_S: Key = Key {
        name: "bias_deg_s",
        unit: "°/s",
        allowed: closed(-1e5, 1e5),
        comment: "°/s, constant bias",
    };
    pub(crate) const BIAS_INSTABILITY_DEG_H: Key = Key {
        name: "bias_instability_deg_h",
        unit: "°/h",
        allowed: closed(0.0, 1e6),
        comment: "°/h ≥ 0, IEEE 952 B (Allan floor 0.664 B)",
    };
    pub(crate) const BIAS_INSTABILITY_BAND_HZ: Key = Key {
        name: "bias_instability_band_hz",
        unit: "Hz",
        allowed: Allowed::Band { hi: 1e6 },
        comment: "[low, high] Hz of the 1/f band, default [1e-4, 10]",
    };
    pub(crate) const RATE_RANDOM_WALK_DEG_H_RT_H: Key = Key {
        name: "rate_random_walk_deg_h_rt_h",
        unit: "°/h/√h",
        allowed: closed(0.0, 1e6),
        comment: "°/h/√h ≥ 0, IEEE 952 K",
    };
    pub(crate) const SCALE_FACTOR_ERROR_PPM: Key = Key {
        name: "scale_factor_error_ppm",
        unit: "ppm",
        allowed: above(-1e6, 1e6),
        comment: "ppm, −1e6 < e ≤ 1e6",
    };
    pub(crate) const DAMPING: Key = Key {
        name: "damping",
        unit: "",
        allowed: above(0.0, 10.0),
        comment: "0 < ζ ≤ 10, second order only (default 0.7071)",
    };
    pub(crate) const QUANTIZATION_DEG_S: Key = Key {
        name: "quantization_deg_s",
        unit: "°/s",
        allowed: closed(0.0, 1e3),
        comment: "°/s, LSB; absent = none",
    };
    pub(crate) const RANGE_DEG_S: Key = Key {
        name: "range_deg_s",
        unit: "°/s",
        allowed: above(0.0, 1e7),
        comment: "°/s, ± full scale; absent = none",
    };
    pub(crate) const G_SENSITIVITY_DEG_S_PER_G: Key = Key {
        name: "g_sensitivity_deg_s_per_g",
        unit: "(°/s)/g",
        allowed: Allowed::Components { bound: 1e3 },
        comment: "(°/s)/g per axis of the specific force",
    };

    pub(crate) const TABLE: Table = Table {
        name: "gyro",
        array: true,
        comment: "A rate gyro; one [[gyro]] per axis (or several).",
        keys: &[
            NAME,
            AXIS,
            COLUMN,
            COLUMN_UNIT,
            NOISE_DENSITY_DEG_S_RT_HZ,
            NOISE_RMS_DEG_S,
            NOISE_FILTERED,
            BIAS_DEG_S,
            BIAS_INSTABILITY_DEG_H,
            BIAS_INSTABILITY_BAND_HZ,
            RATE_RANDOM_WALK_DEG_H_RT_H,
            SCALE_FACTOR_ERROR_PPM,
            BANDWIDTH_HZ,
            RESPONSE,
            DAMPING,
            QUANTIZATION_DEG_S,
            RANGE_DEG_S,
            G_SENSITIVITY_DEG_S_PER_G,
        ],
        show_unset: true,
    };
}

/// `[[accelerometer]]`.
pub(crate) mod accelerometer {
    use super::{Allowed, Key, Table, above, closed};
    pub(crate) use super::{BANDWIDTH_HZ, RESPONSE};

    pub(crate) const NAME: Key = Key {
        name: "name",
        unit: "",
        allowed: Allowed::Any,
        comment: "default A<n>",
    };
    pub(crate) const COLUMN: Key = Key {
        name: "column",
        unit: "",
        allowed: Allowed::Any,
        comment: "log column; default acc_<n>",
    };
    pub(crate) const COLUMN_UNIT: Key = Key {
        name: "column_unit",
        unit: "",
        allowed: Allowed::OneOf(&["m/s^2", "g", "mg"]),
        comment: "\"m/s^2\" (default), \"g\" or \"mg\"",
    };
    pub(crate) const POSITION_M: Key = Key {
        name: "position_m",
        unit: "m",
        allowed: Allowed::Components { bound: 100.0 },
        comment: "m, platform frame, |component| ≤ 100",
    };
    pub(crate) const AXIS: Key = Key {
        name: "axis",
        unit: "",
        allowed: Allowed::Components { bound: 1e6 },
        comment: "sensitive axis, normalized, not zero",
    };
    pub(crate) const NOISE_RMS_UG: Key = Key {
        name: "noise_rms_ug",
        unit: "µg",
        allowed: closed(0.0, 1e8),
        comment: "µg ≥ 0, RMS of one sample (or noise_density_ug_rt_hz)",
    };
    pub(crate) const NOISE_DENSITY_UG_RT_HZ: Key = Key {
        name: "noise_density_ug_rt_hz",
        unit: "µg/√Hz",
        allowed: closed(0.0, 1e7),
        comment: "µg/√Hz ≥ 0 (instead of the RMS)",
    };
    pub(crate) const NOISE_FILTERED: Key = Key {
        name: "noise_filtered",
        unit: "",
        allowed: Allowed::Any,
        comment: "true: through the bandwidth (default); false: white to Nyquist",
    };
    pub(crate) const DAMPING: Key = Key {
        name: "damping",
        unit: "",
        allowed: above(0.0, 10.0),
        comment: "0 < ζ ≤ 10, second order only",
    };
    pub(crate) const BIAS_MG: Key = Key {
        name: "bias_mg",
        unit: "mg",
        allowed: closed(-1e5, 1e5),
        comment: "mg, constant bias",
    };
    pub(crate) const BIAS_DRIFT_UG: Key = Key {
        name: "bias_drift_ug",
        unit: "µg",
        allowed: closed(0.0, 1e8),
        comment: "µg ≥ 0, Gauss–Markov drift RMS",
    };
    pub(crate) const BIAS_DRIFT_TAU_S: Key = Key {
        name: "bias_drift_tau_s",
        unit: "s",
        allowed: above(0.0, 1e9),
        comment: "s > 0, drift correlation time",
    };
    pub(crate) const SCALE_FACTOR_ERROR_PPM: Key = Key {
        name: "scale_factor_error_ppm",
        unit: "ppm",
        allowed: above(-1e6, 1e6),
        comment: "ppm",
    };
    pub(crate) const MISALIGNMENT_MRAD: Key = Key {
        name: "misalignment_mrad",
        unit: "mrad",
        allowed: Allowed::Components { bound: 500.0 },
        comment: "mrad, small rotation of the axis",
    };
    pub(crate) const QUANTIZATION_UG: Key = Key {
        name: "quantization_ug",
        unit: "µg",
        allowed: closed(0.0, 1e8),
        comment: "µg, LSB; absent = none",
    };
    pub(crate) const RANGE_G: Key = Key {
        name: "range_g",
        unit: "g",
        allowed: above(0.0, 1e6),
        comment: "g, ± full scale; absent = none",
    };

    pub(crate) const TABLE: Table = Table {
        name: "accelerometer",
        array: true,
        comment: "A single-axis linear accelerometer.",
        keys: &[
            NAME,
            COLUMN,
            COLUMN_UNIT,
            POSITION_M,
            AXIS,
            NOISE_RMS_UG,
            NOISE_DENSITY_UG_RT_HZ,
            NOISE_FILTERED,
            BANDWIDTH_HZ,
            RESPONSE,
            DAMPING,
            BIAS_MG,
            BIAS_DRIFT_UG,
            BIAS_DRIFT_TAU_S,
            SCALE_FACTOR_ERROR_PPM,
            MISALIGNMENT_MRAD,
            QUANTIZATION_UG,
            RANGE_G,
        ],
        show_unset: true,
    };
}

/// `[filter]`.
pub(crate) mod filter {
    use super::{Allowed, Key, Table, above, closed};

    pub(crate) const KIND: Key = Key {
        name: "kind",
        unit: "",
        allowed: Allowed::OneOf(&[
            "kalman",
            "bias-aware",
            "optimal",
            "smoother",
            "butterworth",
            "pt1",
            "none",
        ]),
        comment: "\"kalman\", \"bias-aware\", \"optimal\", \"smoother\", \"butterworth\", \"pt1\" or \"none\"",
    };
    pub(crate) const NOISE_SOURCE: Key = Key {
        name: "noise_source",
        unit: "",
        allowed: Allowed::OneOf(&["specs", "explicit", "paper-literal"]),
        comment: "R, Q from \"specs\", \"explicit\" or \"paper-literal\" (R=35, Q=0.3, Γ=1)",
    };
    pub(crate) const R_DEG2_S2: Key = Key {
        name: "r_deg2_s2",
        unit: "(°/s)²",
        allowed: above(0.0, 1e12),
        comment: "(°/s)², variance of one gyro sample (explicit)",
    };
    pub(crate) const Q_DEG2_S4: Key = Key {
        name: "q_deg2_s4",
        unit: "(°/s²)²",
        allowed: above(0.0, 1e16),
        comment: "(°/s²)², variance of one α sample (explicit)",
    };
    pub(crate) const BUTTERWORTH_ORDER: Key = Key {
        name: "butterworth_order",
        unit: "",
        allowed: Allowed::Order { lo: 1, hi: 8 },
        comment: "1 … 8",
    };
    pub(crate) const BUTTERWORTH_CUTOFF_HZ: Key = Key {
        name: "butterworth_cutoff_hz",
        unit: "Hz",
        allowed: Allowed::BelowNyquist,
        comment: "Hz, below Nyquist",
    };
    pub(crate) const PT1_CUTOFF_HZ: Key = Key {
        name: "pt1_cutoff_hz",
        unit: "Hz",
        allowed: Allowed::BelowNyquist,
        comment: "Hz, below Nyquist",
    };
    pub(crate) const BIAS_RANDOM_WALK_DEG_S2_RT_S: Key = Key {
        name: "bias_random_walk_deg_s2_rt_s",
        unit: "(°/s²)/√s",
        allowed: closed(0.0, 1e6),
        comment: "(°/s²)/√s ≥ 0, bias state of \"bias-aware\"",
    };
    pub(crate) const INNOVATION_GATE_SIGMA: Key = Key {
        name: "innovation_gate_sigma",
        unit: "σ",
        allowed: above(0.0, 1e3),
        comment: "σ > 0; absent = no gate",
    };

    pub(crate) const TABLE: Table = Table {
        name: "filter",
        array: false,
        comment: "What `gyroaid filter` runs, and the baseline filters it is compared with.",
        keys: &[
            KIND,
            NOISE_SOURCE,
            R_DEG2_S2,
            Q_DEG2_S4,
            BUTTERWORTH_ORDER,
            BUTTERWORTH_CUTOFF_HZ,
            PT1_CUTOFF_HZ,
            BIAS_RANDOM_WALK_DEG_S2_RT_S,
            INNOVATION_GATE_SIGMA,
        ],
        show_unset: true,
    };
}

/// `[log]`.
pub(crate) mod log {
    use super::{Allowed, Key, Table};

    pub(crate) const TIME_COLUMN: Key = Key {
        name: "time_column",
        unit: "s",
        allowed: Allowed::Any,
        comment: "seconds; default \"t\"",
    };
    pub(crate) const EXCLUDE_COLUMN: Key = Key {
        name: "exclude_column",
        unit: "",
        allowed: Allowed::Any,
        comment: "rows with a nonzero value are excluded",
    };

    pub(crate) const TABLE: Table = Table {
        name: "log",
        array: false,
        comment: "How a real log names its columns.",
        keys: &[TIME_COLUMN, EXCLUDE_COLUMN],
        show_unset: true,
    };
}
