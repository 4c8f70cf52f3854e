//! The one spelling of a filter on the command line: `butterworth:2:50`, `pt1:80`,
//! `notch:220:40`, `kalman`, and chains of them, `pt1:80+notch:220:40`.
//!
//! # Grammar
//!
//! ```text
//! spec   = stage *( "+" stage )
//! stage  = name *( ":" number )
//! number = decimal [ "Hz" ]          (a unit suffix is accepted on frequencies, any case)
//! ```
//!
//! | stage | means |
//! | --- | --- |
//! | `butterworth:ORDER:CUTOFF_HZ` (`bw:…`) | Butterworth low-pass, order 1–8, −3 dB at the cutoff (scipy's `butter`) |
//! | `pt1:CUTOFF_HZ` | Betaflight's PT1 |
//! | `pt2:CUTOFF_HZ`, `pt3:CUTOFF_HZ` | Betaflight's PT2 / PT3 (stages at the corrected cutoff) |
//! | `notch:CENTRE_HZ:BANDWIDTH_HZ` | notch, −3 dB bandwidth, i.e. scipy's `iirnotch(centre, Q = centre/bandwidth, fs)` |
//! | `dyn-notch[:COUNT[:MIN_HZ:MAX_HZ[:Q]]]` | Betaflight's dynamic notch: `COUNT` notches (1–7) that follow the largest peaks of the gyro spectrum between `MIN_HZ` and `MAX_HZ` (a sliding DFT, [`gyroaid_core::dyn_notch`]); defaults `3:100:600:3` |
//! | `rpm[:HARMONICS[:MIN_HZ[:Q]]]` | RPM-harmonic notches: on each motor's frequency and its harmonics 2…`HARMONICS` (1–6), off below `MIN_HZ` and faded in over 50 Hz above it ([`gyroaid_core::rpm`]); defaults `3:100:5`; needs the motor frequencies (`gyroaid filter --motor-column`) |
//! | `kalman` | the paper's Kalman filter, `R` and `Q` from the platform |
//! | `bias-aware` | the two-state filter that removes an accelerometer bias |
//! | `optimal[:OBJECTIVE]` | the sensor-aware model filter, objective `rate` (default), `noise` or `los` |
//! | `smoother[:LAG_MS]` | the fixed-lag smoother of the same model (offline), lag in ms (default 40) |
//! | `raw` (`none`) | the gyro as it is |
//!
//! `Q` is the quality factor itself, `centre / bandwidth`: Betaflight's settings store 100·Q
//! (`dyn_notch_q = 300` is `Q = 3`, `rpm_filter_q = 500` is `Q = 5`), so a value above the
//! Betaflight range (10 for the dynamic notch, 30 for the RPM notches) is refused with that hint.
//! The defaults are Betaflight's (4.3 and later; `src/main/pg/dyn_notch.c` and
//! `src/main/pg/rpm_filter.c` of its source): `dyn_notch_count = 3`, `dyn_notch_min_hz = 100`,
//! `dyn_notch_max_hz = 600`, `dyn_notch_q = 300`; three RPM harmonics (`rpm_filter_weights =
//! 100,100,100`), `rpm_filter_min_hz = 100`, `rpm_filter_q = 500`, `rpm_filter_fade_range_hz =
//! 50`, `rpm_filter_lpf_hz = 150` (the last two fixed here).
//!
//! Stages run left to right. The chain separator is `+`, not `,`: commas separate the items of
//! list-valued flags (several filters to compare), so `pt1:80,notch:220:40` is refused with a
//! hint. Names are case-insensitive; blanks around `+` and `:` are ignored.
//! [`Display`](std::fmt::Display) prints the canonical spelling, which parses back to the same
//! spec; [`FilterSpec::summary`] the settings in words with their units, for report headers.

use std::fmt;
use std::str::FromStr;

use gyroaid_core::biquad::Sos;
use gyroaid_core::dyn_notch::{DynamicNotch, DynamicNotchConfig};
use gyroaid_core::pt_n::{Pt2, Pt3};
use gyroaid_core::pt1::Pt1;
use gyroaid_core::rpm::{RpmNotch, RpmNotchConfig};
use gyroaid_core::{RateFilter, Response, butterworth, notch};

use crate::filter_kind::FilterKind;
use crate::optimal::Objective;

/// One stage of a [`FilterSpec`] (module docs for the spellings). Frequencies in Hz.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stage {
    /// Butterworth low-pass.
    Butterworth {
        /// Order, 1–8.
        order: usize,
        /// −3 dB cutoff, Hz.
        cutoff_hz: f64,
    },
    /// PT1 low-pass.
    Pt1 {
        /// Cutoff, Hz.
        cutoff_hz: f64,
    },
    /// PT2 low-pass (Betaflight's correction).
    Pt2 {
        /// Cutoff, Hz.
        cutoff_hz: f64,
    },
    /// PT3 low-pass (Betaflight's correction).
    Pt3 {
        /// Cutoff, Hz.
        cutoff_hz: f64,
    },
    /// Static notch.
    Notch {
        /// Centre, Hz.
        centre_hz: f64,
        /// −3 dB bandwidth, Hz.
        bandwidth_hz: f64,
    },
    /// Betaflight's dynamic notch ([`gyroaid_core::dyn_notch`]).
    DynNotch {
        /// Notches, 1–7 (`dyn_notch_count`).
        count: usize,
        /// Lowest notch centre, Hz (`dyn_notch_min_hz`).
        min_hz: f64,
        /// Highest notch centre, Hz (`dyn_notch_max_hz`).
        max_hz: f64,
        /// Quality factor of each notch (`dyn_notch_q / 100`).
        q: f64,
    },
    /// RPM-harmonic notches on the motor frequencies ([`gyroaid_core::rpm`]).
    Rpm {
        /// Harmonics per motor, 1–6 (the fundamental is the first).
        harmonics: usize,
        /// Below this harmonic frequency a notch is off, Hz (`rpm_filter_min_hz`).
        min_hz: f64,
        /// Quality factor of each notch (`rpm_filter_q / 100`).
        q: f64,
    },
    /// The paper's Kalman filter.
    Kalman,
    /// The bias-aware Kalman filter.
    BiasAware,
    /// The sensor-aware model filter ([`crate::optimal`]).
    Optimal {
        /// What it is tuned for; `None`: the caller's default (`rate`).
        objective: Option<Objective>,
    },
    /// The fixed-lag smoother of the model filter's model.
    Smoother {
        /// Lag, ms; `None`: the caller's default ([`DEFAULT_SMOOTHER_LAG_MS`]).
        lag_ms: Option<f64>,
    },
    /// No filter.
    Raw,
}

impl Stage {
    /// The family in the platform file's vocabulary, for the stages that have one there.
    pub fn kind(&self) -> Option<FilterKind> {
        Some(match self {
            Stage::Butterworth { .. } => FilterKind::Butterworth,
            Stage::Pt1 { .. } => FilterKind::Pt1,
            Stage::Kalman => FilterKind::Kalman,
            Stage::BiasAware => FilterKind::BiasAware,
            Stage::Raw => FilterKind::None,
            Stage::Optimal { .. } => FilterKind::Optimal,
            Stage::Smoother { .. } => FilterKind::Smoother,
            Stage::Pt2 { .. }
            | Stage::Pt3 { .. }
            | Stage::Notch { .. }
            | Stage::DynNotch { .. }
            | Stage::Rpm { .. } => {
                return None;
            }
        })
    }

    /// Whether the stage follows the motor frequencies ([`Stage::Rpm`]).
    pub fn needs_motors(&self) -> bool {
        matches!(self, Stage::Rpm { .. })
    }

    /// Whether the stage moves as it runs (the dynamic and RPM notches), so that it has no
    /// response of its own apart from a log.
    pub fn is_tracking(&self) -> bool {
        matches!(self, Stage::Rpm { .. } | Stage::DynNotch { .. })
    }

    /// Whether the stage needs the angular acceleration (and so the accelerometers; the model
    /// filters use them when there are some and run on the gyro alone otherwise).
    pub fn uses_acceleration(&self) -> bool {
        matches!(self, Stage::Kalman | Stage::BiasAware)
    }

    /// Whether the stage is a model filter ([`Stage::Optimal`], [`Stage::Smoother`]).
    pub fn is_model(&self) -> bool {
        matches!(self, Stage::Optimal { .. } | Stage::Smoother { .. })
    }

    /// The stage in words, with units (`"notch at 220 Hz, −3 dB bandwidth 40 Hz"`).
    pub fn summary(&self) -> String {
        match *self {
            Stage::Butterworth { order, cutoff_hz } => {
                format!("Butterworth low-pass, order {order}, cutoff {cutoff_hz} Hz")
            }
            Stage::Pt1 { cutoff_hz } => format!("PT1 low-pass, cutoff {cutoff_hz} Hz"),
            Stage::Pt2 { cutoff_hz } => format!("PT2 low-pass, cutoff {cutoff_hz} Hz"),
            Stage::Pt3 { cutoff_hz } => format!("PT3 low-pass, cutoff {cutoff_hz} Hz"),
            Stage::Notch {
                centre_hz,
                bandwidth_hz,
            } => format!("notch at {centre_hz} Hz, −3 dB bandwidth {bandwidth_hz} Hz"),
            Stage::DynNotch {
                count,
                min_hz,
                max_hz,
                q,
            } => format!(
                "dynamic notch, {count} notch{} following the gyro spectrum's peaks in {min_hz}–{max_hz} Hz, Q {q}",
                if count == 1 { "" } else { "es" }
            ),
            Stage::Rpm {
                harmonics,
                min_hz,
                q,
            } => format!(
                "RPM notches on {harmonics} harmonic{} of each motor's frequency, Q {q}, off below {min_hz} Hz and faded in over {RPM_FADE_RANGE_HZ} Hz, motor frequencies through a {RPM_MOTOR_LPF_HZ} Hz PT1",
                if harmonics == 1 { "" } else { "s" }
            ),
            Stage::Kalman => "Kalman filter (R, Q from the platform)".into(),
            Stage::BiasAware => "bias-aware Kalman filter (R, Q from the platform)".into(),
            Stage::Optimal { objective } => format!(
                "sensor-aware model filter, objective {}",
                objective.unwrap_or_default().name()
            ),
            Stage::Smoother { lag_ms } => format!(
                "fixed-lag smoother of the model, lag {} ms",
                lag_ms.unwrap_or(DEFAULT_SMOOTHER_LAG_MS)
            ),
            Stage::Raw => "raw gyro".into(),
        }
    }
}

impl fmt::Display for Stage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Stage::Butterworth { order, cutoff_hz } => write!(f, "butterworth:{order}:{cutoff_hz}"),
            Stage::Pt1 { cutoff_hz } => write!(f, "pt1:{cutoff_hz}"),
            Stage::Pt2 { cutoff_hz } => write!(f, "pt2:{cutoff_hz}"),
            Stage::Pt3 { cutoff_hz } => write!(f, "pt3:{cutoff_hz}"),
            Stage::Notch {
                centre_hz,
                bandwidth_hz,
            } => write!(f, "notch:{centre_hz}:{bandwidth_hz}"),
            Stage::DynNotch {
                count,
                min_hz,
                max_hz,
                q,
            } => write!(f, "dyn-notch:{count}:{min_hz}:{max_hz}:{q}"),
            Stage::Rpm {
                harmonics,
                min_hz,
                q,
            } => write!(f, "rpm:{harmonics}:{min_hz}:{q}"),
            Stage::Kalman => f.write_str("kalman"),
            Stage::BiasAware => f.write_str("bias-aware"),
            Stage::Optimal { objective: None } => f.write_str("optimal"),
            Stage::Optimal { objective: Some(o) } => write!(f, "optimal:{}", o.name()),
            Stage::Smoother { lag_ms: None } => f.write_str("smoother"),
            Stage::Smoother { lag_ms: Some(l) } => write!(f, "smoother:{l}"),
            Stage::Raw => f.write_str("raw"),
        }
    }
}

/// A filter spec: one or more stages run left to right.
#[derive(Clone, Debug, PartialEq)]
pub struct FilterSpec {
    stages: Vec<Stage>,
}

/// What is wrong with a filter spec; every message quotes the spec and the bad stage.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FilterSpecError {
    /// The spec, or one stage of a chain, is empty.
    #[error("filter spec {spec:?}: stage {index} is empty; {HINT}")]
    EmptyStage {
        /// The whole spec.
        spec: String,
        /// 1-based stage number.
        index: usize,
    },
    /// A comma where a chain needs `+`.
    #[error("filter spec {spec:?}: chain stages with `+`, not `,` (e.g. pt1:80+notch:220:40)")]
    Comma {
        /// The whole spec.
        spec: String,
    },
    /// A stage name that is not a filter.
    #[error("filter spec {spec:?}: stage {index} {stage:?}: unknown filter {name:?}; {HINT}")]
    UnknownFilter {
        /// The whole spec.
        spec: String,
        /// 1-based stage number.
        index: usize,
        /// The stage as written.
        stage: String,
        /// Its name.
        name: String,
    },
    /// The wrong number of values after a name.
    #[error("filter spec {spec:?}: stage {index} {stage:?}: expected {expected}")]
    Arity {
        /// The whole spec.
        spec: String,
        /// 1-based stage number.
        index: usize,
        /// The stage as written.
        stage: String,
        /// The form it takes.
        expected: &'static str,
    },
    /// A value that is not a number of the right kind.
    #[error("filter spec {spec:?}: stage {index} {stage:?}: {field} {text:?} {why}")]
    BadValue {
        /// The whole spec.
        spec: String,
        /// 1-based stage number.
        index: usize,
        /// The stage as written.
        stage: String,
        /// Which value (`"cutoff_hz"`).
        field: &'static str,
        /// The value as written.
        text: String,
        /// What it must be.
        why: &'static str,
    },
    /// A valid stage the caller cannot build (needs a platform, not implemented, not for this
    /// sample rate).
    #[error("filter {stage}: {why}")]
    CannotBuild {
        /// The stage, canonical spelling.
        stage: String,
        /// Why.
        why: String,
    },
}

const HINT: &str = "filters are butterworth:ORDER:CUTOFF_HZ, pt1:CUTOFF_HZ, pt2:CUTOFF_HZ, \
                    pt3:CUTOFF_HZ, notch:CENTRE_HZ:BANDWIDTH_HZ, \
                    dyn-notch[:COUNT[:MIN_HZ:MAX_HZ[:Q]]], rpm[:HARMONICS[:MIN_HZ[:Q]]], kalman, \
                    bias-aware, optimal[:rate|noise|los], smoother[:LAG_MS], raw, chained with +";

/// The dynamic notch's defaults (Betaflight 4.3 and later): `dyn_notch_count`,
/// `dyn_notch_min_hz`, `dyn_notch_max_hz`, `dyn_notch_q / 100`.
pub const DYN_NOTCH_DEFAULT: Stage = Stage::DynNotch {
    count: 3,
    min_hz: 100.0,
    max_hz: 600.0,
    q: 3.0,
};
/// The RPM notches' defaults (Betaflight 4.3 and later): three harmonics,
/// `rpm_filter_min_hz`, `rpm_filter_q / 100`.
pub const RPM_DEFAULT: Stage = Stage::Rpm {
    harmonics: 3,
    min_hz: 100.0,
    q: 5.0,
};
/// Betaflight's `DYN_NOTCH_COUNT_MAX`.
pub const DYN_NOTCH_MAX_COUNT: usize = 7;
/// The most harmonics per motor the core's RPM notches take (Betaflight stops at 3).
pub const RPM_MAX_HARMONICS: usize = 6;
/// The sliding DFT's window of the dynamic notch, averaged samples (Betaflight's
/// `SDFT_SAMPLE_SIZE`).
pub const DYN_NOTCH_WINDOW: usize = 72;
/// The band over which an RPM notch fades in above its minimum, Hz (`rpm_filter_fade_range_hz`).
pub const RPM_FADE_RANGE_HZ: f64 = 50.0;
/// The PT1 on the motor frequencies, Hz (`rpm_filter_lpf_hz`).
pub const RPM_MOTOR_LPF_HZ: f64 = 150.0;

/// The smoother's lag when neither the spec nor the caller gives one, ms.
pub const DEFAULT_SMOOTHER_LAG_MS: f64 = 40.0;

impl FilterSpec {
    /// A spec of the given stages (at least one).
    pub fn new(stages: Vec<Stage>) -> Option<Self> {
        (!stages.is_empty()).then_some(Self { stages })
    }

    /// A spec of one stage.
    pub fn single(stage: Stage) -> Self {
        Self {
            stages: vec![stage],
        }
    }

    /// The stages, first applied first.
    pub fn stages(&self) -> &[Stage] {
        &self.stages
    }

    /// Whether some stage reads the angular acceleration.
    pub fn uses_acceleration(&self) -> bool {
        self.stages.iter().any(Stage::uses_acceleration)
    }

    /// Whether some stage follows the motor frequencies ([`Stage::Rpm`]).
    pub fn needs_motors(&self) -> bool {
        self.stages.iter().any(Stage::needs_motors)
    }

    /// The settings in words with units, stages joined by `, then `.
    pub fn summary(&self) -> String {
        let parts: Vec<String> = self.stages.iter().map(Stage::summary).collect();
        parts.join(", then ")
    }

    /// Builds the chain of gyro-only stages for `sample_rate_hz`. The Kalman stages need the
    /// accelerometers and the platform's noise (they are built through
    /// [`rate_filter`](crate::rate_filter)) and the model filters the platform's sensor models
    /// ([`log_filter`](crate::log_filter)); a frequency at or above Nyquist is refused with the
    /// core's message, which names the parameter.
    pub fn build_gyro(&self, sample_rate_hz: f64) -> Result<GyroChain, FilterSpecError> {
        let mut stages = Vec::with_capacity(self.stages.len());
        for stage in &self.stages {
            let refuse = |why: String| FilterSpecError::CannotBuild {
                stage: stage.to_string(),
                why,
            };
            let core = |e: gyroaid_core::Error| refuse(format!("{e} at {sample_rate_hz} Hz"));
            stages.push(match *stage {
                Stage::Butterworth { order, cutoff_hz } => GyroStage::Sos(
                    butterworth::lowpass(order, cutoff_hz, sample_rate_hz).map_err(core)?,
                ),
                Stage::Notch {
                    centre_hz,
                    bandwidth_hz,
                } => GyroStage::Sos(
                    notch::design(centre_hz, bandwidth_hz, sample_rate_hz).map_err(core)?,
                ),
                Stage::Pt1 { cutoff_hz } => {
                    GyroStage::Pt1(Pt1::new(cutoff_hz, sample_rate_hz).map_err(core)?)
                }
                Stage::Pt2 { cutoff_hz } => {
                    GyroStage::Pt2(Pt2::new(cutoff_hz, sample_rate_hz).map_err(core)?)
                }
                Stage::Pt3 { cutoff_hz } => {
                    GyroStage::Pt3(Pt3::new(cutoff_hz, sample_rate_hz).map_err(core)?)
                }
                Stage::DynNotch {
                    count,
                    min_hz,
                    max_hz,
                    q,
                } => GyroStage::DynNotch(Box::new(
                    DynNotchN::new(
                        count,
                        DynamicNotchConfig {
                            sample_rate_hz,
                            min_hz,
                            max_hz,
                            q,
                        },
                    )
                    .map_err(core)?,
                )),
                Stage::Rpm {
                    harmonics,
                    min_hz,
                    q,
                } => GyroStage::Rpm {
                    notch: RpmNotch::new(RpmNotchConfig {
                        sample_rate_hz,
                        q,
                        min_hz,
                        fade_range_hz: RPM_FADE_RANGE_HZ,
                        motor_lpf_hz: Some(RPM_MOTOR_LPF_HZ),
                    })
                    .map_err(core)?,
                    harmonics,
                },
                Stage::Raw => continue,
                Stage::Kalman | Stage::BiasAware => {
                    return Err(refuse(
                        "reads the accelerometers and the platform's noise levels; it is not a \
                         gyro-only stage"
                            .into(),
                    ));
                }
                Stage::Optimal { .. } | Stage::Smoother { .. } => {
                    return Err(refuse(
                        "is designed from the platform's sensor models; it is not a gyro-only \
                         stage and runs alone, not in a chain"
                            .into(),
                    ));
                }
            });
        }
        Ok(GyroChain {
            stages,
            sample_rate_hz,
        })
    }
}

impl fmt::Display for FilterSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, s) in self.stages.iter().enumerate() {
            if i > 0 {
                f.write_str("+")?;
            }
            write!(f, "{s}")?;
        }
        Ok(())
    }
}

impl FromStr for FilterSpec {
    type Err = FilterSpecError;

    fn from_str(spec: &str) -> Result<Self, FilterSpecError> {
        if spec.contains(',') {
            return Err(FilterSpecError::Comma { spec: spec.into() });
        }
        let stages = spec
            .split('+')
            .enumerate()
            .map(|(i, stage)| parse_stage(spec, i + 1, stage.trim()))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self { stages })
    }
}

fn parse_stage(spec: &str, index: usize, stage: &str) -> Result<Stage, FilterSpecError> {
    if stage.is_empty() {
        return Err(FilterSpecError::EmptyStage {
            spec: spec.into(),
            index,
        });
    }
    let parts: Vec<&str> = stage.split(':').map(str::trim).collect();
    let name = parts[0].to_ascii_lowercase();
    let args = &parts[1..];
    let arity = |expected: &'static str| FilterSpecError::Arity {
        spec: spec.into(),
        index,
        stage: stage.into(),
        expected,
    };
    let bad = |field: &'static str, text: &str, why: &'static str| FilterSpecError::BadValue {
        spec: spec.into(),
        index,
        stage: stage.into(),
        field,
        text: text.into(),
        why,
    };
    let hz = |field: &'static str, text: &str| -> Result<f64, FilterSpecError> {
        let digits = text
            .len()
            .checked_sub(2)
            .filter(|&n| text.is_char_boundary(n) && text[n..].eq_ignore_ascii_case("hz"))
            .map_or(text, |n| text[..n].trim_end());
        digits
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite() && *v > 0.0)
            .ok_or_else(|| bad(field, text, "is not a positive number of Hz"))
    };
    let bare = |stage: Stage, form: &'static str| {
        if args.is_empty() {
            Ok(stage)
        } else {
            Err(arity(form))
        }
    };
    match name.as_str() {
        "butterworth" | "bw" => {
            let [order, cutoff] = args else {
                return Err(arity("butterworth:ORDER:CUTOFF_HZ (e.g. butterworth:2:50)"));
            };
            let order = order
                .parse::<usize>()
                .ok()
                .filter(|o| (1..=butterworth::MAX_ORDER).contains(o))
                .ok_or_else(|| bad("order", order, "must be an integer from 1 to 8"))?;
            Ok(Stage::Butterworth {
                order,
                cutoff_hz: hz("cutoff_hz", cutoff)?,
            })
        }
        "pt1" | "pt2" | "pt3" => {
            let [cutoff] = args else {
                return Err(arity(match name.as_str() {
                    "pt1" => "pt1:CUTOFF_HZ (e.g. pt1:80)",
                    "pt2" => "pt2:CUTOFF_HZ (e.g. pt2:80)",
                    _ => "pt3:CUTOFF_HZ (e.g. pt3:80)",
                }));
            };
            let cutoff_hz = hz("cutoff_hz", cutoff)?;
            Ok(match name.as_str() {
                "pt1" => Stage::Pt1 { cutoff_hz },
                "pt2" => Stage::Pt2 { cutoff_hz },
                _ => Stage::Pt3 { cutoff_hz },
            })
        }
        "notch" => {
            let [centre, bandwidth] = args else {
                return Err(arity(
                    "notch:CENTRE_HZ:BANDWIDTH_HZ, the −3 dB bandwidth (e.g. notch:220:40)",
                ));
            };
            Ok(Stage::Notch {
                centre_hz: hz("centre_hz", centre)?,
                bandwidth_hz: hz("bandwidth_hz", bandwidth)?,
            })
        }
        "dyn-notch" | "dyn_notch" | "dynnotch" => {
            let Stage::DynNotch {
                count,
                min_hz,
                max_hz,
                q,
            } = DYN_NOTCH_DEFAULT
            else {
                unreachable!("DYN_NOTCH_DEFAULT is a dynamic notch")
            };
            let (count_text, range, q_text) = match args {
                [] => (None, None, None),
                [c] => (Some(*c), None, None),
                [c, lo, hi] => (Some(*c), Some((*lo, *hi)), None),
                [c, lo, hi, q] => (Some(*c), Some((*lo, *hi)), Some(*q)),
                _ => {
                    return Err(arity(
                        "dyn-notch, dyn-notch:COUNT, dyn-notch:COUNT:MIN_HZ:MAX_HZ or dyn-notch:COUNT:MIN_HZ:MAX_HZ:Q (e.g. dyn-notch:3:100:600:3)",
                    ));
                }
            };
            let count = match count_text {
                Some(c) => integer(c, DYN_NOTCH_MAX_COUNT)
                    .ok_or_else(|| bad("count", c, "must be an integer from 1 to 7"))?,
                None => count,
            };
            let (min_hz, max_hz) = match range {
                Some((lo, hi)) => {
                    let (lo_hz, hi_hz) = (hz("min_hz", lo)?, hz("max_hz", hi)?);
                    if hi_hz <= lo_hz {
                        return Err(bad("max_hz", hi, "must be above min_hz"));
                    }
                    (lo_hz, hi_hz)
                }
                None => (min_hz, max_hz),
            };
            let q = match q_text {
                Some(t) => quality(t, 10.0).map_err(|why| bad("q", t, why))?,
                None => q,
            };
            Ok(Stage::DynNotch {
                count,
                min_hz,
                max_hz,
                q,
            })
        }
        "rpm" => {
            let Stage::Rpm {
                harmonics,
                min_hz,
                q,
            } = RPM_DEFAULT
            else {
                unreachable!("RPM_DEFAULT is an RPM stage")
            };
            if args.len() > 3 {
                return Err(arity(
                    "rpm, rpm:HARMONICS, rpm:HARMONICS:MIN_HZ or rpm:HARMONICS:MIN_HZ:Q (e.g. rpm:3:100:5)",
                ));
            }
            let harmonics = match args.first() {
                Some(h) => integer(h, RPM_MAX_HARMONICS)
                    .ok_or_else(|| bad("harmonics", h, "must be an integer from 1 to 6"))?,
                None => harmonics,
            };
            let min_hz = match args.get(1) {
                Some(m) => hz("min_hz", m)?,
                None => min_hz,
            };
            let q = match args.get(2) {
                Some(t) => quality(t, 30.0).map_err(|why| bad("q", t, why))?,
                None => q,
            };
            Ok(Stage::Rpm {
                harmonics,
                min_hz,
                q,
            })
        }
        "kalman" => bare(
            Stage::Kalman,
            "kalman without values (R and Q come from the platform)",
        ),
        "bias-aware" | "bias_aware" => bare(Stage::BiasAware, "bias-aware without values"),
        "optimal" => match args {
            [] => Ok(Stage::Optimal { objective: None }),
            [o] => Ok(Stage::Optimal {
                objective: Some(
                    o.parse()
                        .map_err(|_| bad("objective", o, "is not one of rate, noise, los"))?,
                ),
            }),
            _ => Err(arity("optimal or optimal:OBJECTIVE (rate, noise or los)")),
        },
        "smoother" => match args {
            [] => Ok(Stage::Smoother { lag_ms: None }),
            [l] => {
                let digits = l
                    .len()
                    .checked_sub(2)
                    .filter(|&n| l.is_char_boundary(n) && l[n..].eq_ignore_ascii_case("ms"))
                    .map_or(*l, |n| l[..n].trim_end());
                let lag_ms = digits
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite() && *v >= 0.0)
                    .ok_or_else(|| bad("lag_ms", l, "is not a number of ms ≥ 0"))?;
                Ok(Stage::Smoother {
                    lag_ms: Some(lag_ms),
                })
            }
            _ => Err(arity("smoother or smoother:LAG_MS (e.g. smoother:40)")),
        },
        "raw" | "none" => bare(Stage::Raw, "raw without values"),
        _ => Err(FilterSpecError::UnknownFilter {
            spec: spec.into(),
            index,
            stage: stage.into(),
            name: parts[0].into(),
        }),
    }
}

/// `text` as an integer from 1 to `max`.
fn integer(text: &str, max: usize) -> Option<usize> {
    text.parse::<usize>().ok().filter(|n| (1..=max).contains(n))
}

/// `text` as a quality factor in `(0, max]`; the error says why not (a value in Betaflight's
/// 100·Q units gets the conversion).
fn quality(text: &str, max: f64) -> Result<f64, &'static str> {
    let q = text
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite() && *v > 0.0)
        .ok_or("is not a positive number (the notch's Q, centre / bandwidth)")?;
    if q > max {
        return Err(
            "is above Betaflight's range: the spec takes Q itself, Betaflight's setting / 100 (dyn_notch_q = 300 is Q 3, rpm_filter_q = 500 is Q 5)",
        );
    }
    Ok(q)
}

/// A dynamic notch of one of the counts the spec takes (the core sizes its state by the count).
macro_rules! dyn_notch_counts {
    ($($n:literal => $v:ident),* $(,)?) => {
        #[derive(Clone, Copy, Debug, PartialEq)]
        enum DynNotchN {
            $($v(DynamicNotch<f64, DYN_NOTCH_WINDOW, $n>),)*
        }

        impl DynNotchN {
            fn new(count: usize, config: DynamicNotchConfig) -> Result<Self, gyroaid_core::Error> {
                match count {
                    $($n => DynamicNotch::new(config).map(DynNotchN::$v),)*
                    _ => Err(gyroaid_core::Error::OutOfRange {
                        parameter: "count",
                        value: count as f64,
                        min: 1.0,
                        max: DYN_NOTCH_MAX_COUNT as f64,
                    }),
                }
            }

            /// Filters `x` in place, the state started at `first`; the notch centres at the
            /// end, Hz.
            fn run(&self, x: &mut [f64], first: f64) -> Vec<f64> {
                match self {
                    $(DynNotchN::$v(f) => {
                        let mut s = f.start(first);
                        for v in x.iter_mut() {
                            *v = f.step(&mut s, *v, f64::NAN);
                        }
                        s.centres_hz().to_vec()
                    })*
                }
            }

            /// The width of one bin of its analysis, Hz.
            fn resolution_hz(&self) -> f64 {
                match self {
                    $(DynNotchN::$v(f) => f.resolution_hz(),)*
                }
            }
        }
    };
}

dyn_notch_counts!(1 => N1, 2 => N2, 3 => N3, 4 => N4, 5 => N5, 6 => N6, 7 => N7);

/// A built gyro-only stage.
#[derive(Clone, Debug, PartialEq)]
enum GyroStage {
    Sos(Sos<f64>),
    Pt1(Pt1<f64>),
    Pt2(Pt2<f64>),
    Pt3(Pt3<f64>),
    /// Boxed: its window and twiddles are a kilobyte and more.
    DynNotch(Box<DynNotchN>),
    /// One notch of the core's design per motor and harmonic: harmonic `h` of a motor is a
    /// one-harmonic notch driven by `h·f` (the fade, the ceiling and the PT1 on the motor
    /// frequency are linear in it, so this is the core's `RpmNotch<_, M, H>` stage by stage,
    /// in its order: motor by motor, harmonics ascending).
    Rpm {
        notch: RpmNotch<f64, 1, 1>,
        harmonics: usize,
    },
}

/// Evaluates `$body` with `$f` bound to the core filter inside a static [`GyroStage`];
/// `$other` for the tracking stages.
macro_rules! each_static {
    ($stage:expr, $f:ident => $body:expr, $other:expr) => {
        match $stage {
            GyroStage::Sos($f) => $body,
            GyroStage::Pt1($f) => $body,
            GyroStage::Pt2($f) => $body,
            GyroStage::Pt3($f) => $body,
            GyroStage::DynNotch(_) | GyroStage::Rpm { .. } => $other,
        }
    };
}

/// The gyro-only stages of a spec, built for one sample rate ([`FilterSpec::build_gyro`]).
#[derive(Clone, Debug, PartialEq)]
pub struct GyroChain {
    stages: Vec<GyroStage>,
    sample_rate_hz: f64,
}

/// The states of a static [`GyroChain`] run in blocks, one per stage
/// ([`GyroChain::start`], [`GyroChain::step_slice`]).
#[derive(Clone, Debug, PartialEq)]
pub struct ChainState(Vec<StageState>);

#[derive(Clone, Debug, PartialEq)]
enum StageState {
    Sos(<Sos<f64> as RateFilter<f64>>::State),
    Pt1(<Pt1<f64> as RateFilter<f64>>::State),
    Pt2(<Pt2<f64> as RateFilter<f64>>::State),
    Pt3(<Pt3<f64> as RateFilter<f64>>::State),
}

/// What a run of a [`GyroChain`] gives beside the filtered record.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ChainRun {
    /// The filtered record, rad/s.
    pub rate_rad_s: Vec<f64>,
    /// The dynamic notches' centres at the end of the record, Hz, one list per dyn-notch
    /// stage.
    pub dyn_notch_end_hz: Vec<Vec<f64>>,
    /// The width of the dynamic notch's analysis bins, Hz, per dyn-notch stage.
    pub dyn_notch_resolution_hz: Vec<f64>,
}

impl GyroChain {
    /// The sample rate the chain was built for, Hz.
    pub fn sample_rate_hz(&self) -> f64 {
        self.sample_rate_hz
    }

    /// Whether some stage follows the motor frequencies.
    pub fn needs_motors(&self) -> bool {
        self.stages
            .iter()
            .any(|s| matches!(s, GyroStage::Rpm { .. }))
    }

    /// Filters a record, rad/s in and out, every stage started at the first finite sample (no
    /// start-up transient). A missing (NaN) sample comes out NaN and leaves the stages as they
    /// were, so the output keeps the input's gaps. RPM stages need the motor frequencies
    /// ([`GyroChain::run_with_motors`]); here they stay at rest, their notches off.
    pub fn run(&self, gyro_rad_s: &[f64]) -> Vec<f64> {
        self.run_stages(gyro_rad_s, &[]).rate_rad_s
    }

    /// [`GyroChain::run`] with the motor frequencies the RPM stages follow: one record per
    /// motor, Hz, sample-aligned with the gyro (a NaN keeps that motor's notches where they
    /// were). Each motor gets its own set of notches, and every axis all of them, as in
    /// Betaflight. The notches start at the first finite frequency of each motor.
    pub fn run_with_motors(
        &self,
        gyro_rad_s: &[f64],
        motors_hz: &[&[f64]],
    ) -> Result<ChainRun, FilterSpecError> {
        let refuse = |why: String| FilterSpecError::CannotBuild {
            stage: "rpm".into(),
            why,
        };
        if self.needs_motors() && motors_hz.is_empty() {
            return Err(refuse(
                "follows the motor frequencies, and none were given".into(),
            ));
        }
        if let Some(m) = motors_hz.iter().position(|m| m.len() != gyro_rad_s.len()) {
            return Err(refuse(format!(
                "motor {} has {} samples, the gyro {}",
                m + 1,
                motors_hz[m].len(),
                gyro_rad_s.len()
            )));
        }
        Ok(self.run_stages(gyro_rad_s, motors_hz))
    }

    fn run_stages(&self, gyro_rad_s: &[f64], motors_hz: &[&[f64]]) -> ChainRun {
        let mut out = gyro_rad_s.to_vec();
        let first = gyro_rad_s
            .iter()
            .copied()
            .find(|v| v.is_finite())
            .unwrap_or(0.0);
        let mut run = ChainRun::default();
        for stage in &self.stages {
            match stage {
                GyroStage::DynNotch(f) => {
                    run.dyn_notch_end_hz.push(f.run(&mut out, first));
                    run.dyn_notch_resolution_hz.push(f.resolution_hz());
                }
                GyroStage::Rpm { notch, harmonics } => {
                    for motor in motors_hz {
                        let start_hz = motor.iter().copied().find(|v| v.is_finite());
                        for h in 1..=*harmonics {
                            let k = h as f64;
                            let mut s =
                                notch.start_at(first, &[start_hz.map_or(f64::NAN, |f| k * f)]);
                            for (v, &f) in out.iter_mut().zip(motor.iter()) {
                                *v = notch.step_rpm(&mut s, *v, &[k * f]);
                            }
                        }
                    }
                }
                _ => each_static!(stage, f => {
                    let mut state = f.start(first);
                    let input = out.clone();
                    f.step_slice(&mut state, &input, &[], &mut out);
                }, ()),
            }
        }
        run.rate_rad_s = out;
        run
    }

    /// Whether the chain runs in blocks ([`GyroChain::start`]): every stage is static (no
    /// dynamic or RPM notch, whose runs look at the whole record or the motors).
    pub fn streams(&self) -> bool {
        self.stages
            .iter()
            .all(|s| !matches!(s, GyroStage::DynNotch(_) | GyroStage::Rpm { .. }))
    }

    /// The states of a chain that [`streams`](GyroChain::streams), every stage started at
    /// `first_rad_s` (the record's first finite sample, as [`GyroChain::run`] starts them);
    /// `None` for a chain with a dynamic or RPM notch.
    pub fn start(&self, first_rad_s: f64) -> Option<ChainState> {
        let mut states = Vec::with_capacity(self.stages.len());
        for stage in &self.stages {
            states.push(match stage {
                GyroStage::Sos(f) => StageState::Sos(f.start(first_rad_s)),
                GyroStage::Pt1(f) => StageState::Pt1(f.start(first_rad_s)),
                GyroStage::Pt2(f) => StageState::Pt2(f.start(first_rad_s)),
                GyroStage::Pt3(f) => StageState::Pt3(f.start(first_rad_s)),
                GyroStage::DynNotch(_) | GyroStage::Rpm { .. } => return None,
            });
        }
        Some(ChainState(states))
    }

    /// Runs the next block of a record through a chain started with [`GyroChain::start`]:
    /// `out_rad_s[k]` for every `k` below the shorter of the two slices. The blocks of a
    /// record give the bits [`GyroChain::run`] gives on the whole of it (each stage is a
    /// recursion over single samples; a NaN sample comes out NaN and leaves the stages as
    /// they were).
    pub fn step_slice(&self, state: &mut ChainState, gyro_rad_s: &[f64], out_rad_s: &mut [f64]) {
        let n = gyro_rad_s.len().min(out_rad_s.len());
        let out = &mut out_rad_s[..n];
        out.copy_from_slice(&gyro_rad_s[..n]);
        let mut input = vec![0.0; n];
        for (stage, s) in self.stages.iter().zip(&mut state.0) {
            input.copy_from_slice(out);
            match (stage, s) {
                (GyroStage::Sos(f), StageState::Sos(s)) => f.step_slice(s, &input, &[], out),
                (GyroStage::Pt1(f), StageState::Pt1(s)) => f.step_slice(s, &input, &[], out),
                (GyroStage::Pt2(f), StageState::Pt2(s)) => f.step_slice(s, &input, &[], out),
                (GyroStage::Pt3(f), StageState::Pt3(s)) => f.step_slice(s, &input, &[], out),
                _ => unreachable!("a chain's states are made by its own `start`"),
            }
        }
    }

    /// The analytic response of the chain's static stages at `freq_hz` (responses multiplied,
    /// delays added). The dynamic and RPM notches move with the log, so they have no response
    /// of their own and are left out: their effect shows in the spectra before and after.
    pub fn response(&self, freq_hz: f64) -> Response<f64> {
        let mut r = Response {
            freq_hz,
            h: num_complex::Complex::new(1.0, 0.0),
            gain: 1.0,
            phase_rad: 0.0,
            phase_delay_s: 0.0,
            group_delay_s: 0.0,
        };
        for stage in &self.stages {
            r = each_static!(stage, f => r.then(f.gyro_response(freq_hz)), r);
        }
        r
    }
}
