//! From the file as typed to the validated model: every range check is the one its key states
//! in [`super::keys`], every error names the key with its 1-based table index
//! (`accelerometer[2].bandwidth_hz`), and every value is converted to SI once, here.
//!
//! Tables are checked in file order (top level, each gyro, each accelerometer, `[filter]`) and
//! the first failing check is the error. A check called with a key of another kind (a vector
//! key for a number) is a bug in this file, not in the user's, and panics; the tests run every
//! key of [`super::keys`] through its check.

use std::path::Path;

use gyroaid_core::Axis;
use gyroaid_core::units::{
    MICRO, MILLI, RAD_PER_DEG, S_PER_H, SQRT_S_PER_H, STANDARD_GRAVITY_M_S2,
};

use super::FilterKind;
use super::error::PlatformError;
use super::keys::{self, Allowed, Key};
use super::model::{FilterSettings, LogSettings, NoiseSource, Platform};
use super::schema::{
    AccelerometerFile, AxisName, FilterFile, GyroFile, NoiseSourceKind, PlatformFile, ResponseKind,
};
use super::sensor::{Accelerometer, ColumnUnit, Gyro, Response, noise_band_hz};

impl Platform {
    /// Parses and validates a platform file's text.
    pub fn from_toml_str(text: &str) -> Result<Platform, PlatformError> {
        let file = PlatformFile::from_toml_str(text, None)?;
        Platform::from_file(&file)
    }

    /// Reads, parses and validates a platform file.
    pub fn read(path: &Path) -> Result<Platform, PlatformError> {
        let text = std::fs::read_to_string(path).map_err(|source| PlatformError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let file = PlatformFile::from_toml_str(&text, Some(path))?;
        Platform::from_file(&file)
    }

    /// Validates a parsed file and converts it to SI.
    pub fn from_file(f: &PlatformFile) -> Result<Platform, PlatformError> {
        let fs = Check::TOP.number(&keys::top::SAMPLE_RATE_HZ, f.sample_rate_hz)?;
        let axes = axes(&f.axes)?;
        let gyros = gyros(&f.gyro, &axes, fs)?;
        let accelerometers = f
            .accelerometer
            .iter()
            .enumerate()
            .map(|(i, a)| accelerometer(i, a, fs))
            .collect::<Result<Vec<_>, _>>()?;
        unique_columns_and_names(&gyros, &accelerometers)?;
        let filter = filter_settings(&f.filter, fs)?;
        if matches!(filter.kind, FilterKind::Kalman | FilterKind::BiasAware)
            && accelerometers.is_empty()
        {
            return Err(PlatformError::Missing {
                key: keys::accelerometer::TABLE.name.into(),
                why: format!(
                    "filter.kind = \"{}\" needs accelerometers for the angular acceleration",
                    if filter.kind == FilterKind::Kalman {
                        "kalman"
                    } else {
                        "bias-aware"
                    }
                ),
            });
        }
        Ok(Platform {
            name: f.name.clone().unwrap_or_else(|| "platform".into()),
            description: f.description.clone().unwrap_or_default(),
            sample_rate_hz: fs,
            axes,
            gyros,
            accelerometers,
            filter,
            log: LogSettings {
                time_column: f.log.time_column.clone().unwrap_or_else(|| "t".into()),
                exclude_column: f.log.exclude_column.clone(),
            },
        })
    }
}

/// Checks the values of one table against their keys, naming each key with the table's prefix.
struct Check<'a> {
    prefix: &'a str,
}

impl Check<'_> {
    const TOP: Check<'static> = Check { prefix: "" };

    fn key(&self, name: &str) -> String {
        if self.prefix.is_empty() {
            name.to_string()
        } else {
            format!("{}.{name}", self.prefix)
        }
    }

    /// `lo < v ≤ hi` (or `lo ≤ v` when `lo_inclusive`), finite.
    fn within(
        &self,
        name: &str,
        v: f64,
        (lo, lo_inclusive, hi): (f64, bool, f64),
        unit: &str,
    ) -> Result<f64, PlatformError> {
        let ok_lo = if lo_inclusive { v >= lo } else { v > lo };
        if v.is_finite() && ok_lo && v <= hi {
            Ok(v)
        } else {
            Err(PlatformError::OutOfRange {
                key: self.key(name),
                value: format!("{v}"),
                allowed: format!(
                    "{lo} {} value ≤ {hi}{}",
                    if lo_inclusive { "≤" } else { "<" },
                    if unit.is_empty() {
                        String::new()
                    } else {
                        format!(" {unit}")
                    }
                ),
            })
        }
    }

    /// A number in the range of `key` (an [`Allowed::Number`] key).
    fn number(&self, key: &Key, v: f64) -> Result<f64, PlatformError> {
        let Allowed::Number {
            lo,
            lo_inclusive,
            hi,
        } = key.allowed
        else {
            unreachable!("`{}` is not a number key", key.name)
        };
        self.within(key.name, v, (lo, lo_inclusive, hi), key.unit)
    }

    /// An optional number: absent means 0 (a perfect sensor in that respect).
    fn optional(&self, key: &Key, v: Option<f64>) -> Result<f64, PlatformError> {
        v.map_or(Ok(0.0), |v| self.number(key, v))
    }

    /// A cutoff below the Nyquist frequency (an [`Allowed::BelowNyquist`] key).
    fn below_nyquist(&self, key: &Key, v: f64, nyquist: f64) -> Result<f64, PlatformError> {
        let Allowed::BelowNyquist = key.allowed else {
            unreachable!("`{}` is not a cutoff key", key.name)
        };
        let unit = key.unit;
        let v = self.within(
            key.name,
            v,
            (0.0, false, nyquist),
            &format!("{unit} (below Nyquist {nyquist} {unit})"),
        )?;
        if v >= nyquist {
            return Err(PlatformError::OutOfRange {
                key: self.key(key.name),
                value: v.to_string(),
                allowed: format!("0 < value < {nyquist} {unit} (Nyquist)"),
            });
        }
        Ok(v)
    }

    /// `[x, y, z]` with every component in the bound of `key` (an [`Allowed::Components`] key).
    fn vector(&self, key: &Key, v: [f64; 3]) -> Result<[f64; 3], PlatformError> {
        let Allowed::Components { bound } = key.allowed else {
            unreachable!("`{}` is not a vector key", key.name)
        };
        if v.iter().all(|c| c.is_finite() && c.abs() <= bound) {
            return Ok(v);
        }
        Err(PlatformError::OutOfRange {
            key: self.key(key.name),
            value: format!("{v:?}"),
            allowed: format!("components in −{bound} … {bound} {}", key.unit),
        })
    }

    /// A band `[low, high]` (an [`Allowed::Band`] key).
    fn band(&self, key: &Key, v: [f64; 2]) -> Result<[f64; 2], PlatformError> {
        let Allowed::Band { hi: max } = key.allowed else {
            unreachable!("`{}` is not a band key", key.name)
        };
        let [lo, hi] = v;
        if lo > 0.0 && hi > lo && hi <= max && lo.is_finite() {
            return Ok(v);
        }
        Err(PlatformError::OutOfRange {
            key: self.key(key.name),
            value: format!("[{lo}, {hi}]"),
            allowed: format!("[low, high] with 0 < low < high ≤ {max:e} {}", key.unit),
        })
    }

    /// A filter order (an [`Allowed::Order`] key).
    fn order(&self, key: &Key, v: u32) -> Result<u32, PlatformError> {
        let Allowed::Order { lo, hi } = key.allowed else {
            unreachable!("`{}` is not an order key", key.name)
        };
        if (lo..=hi).contains(&v) {
            return Ok(v);
        }
        Err(PlatformError::OutOfRange {
            key: self.key(key.name),
            value: v.to_string(),
            allowed: format!("{lo} ≤ order ≤ {hi}"),
        })
    }

    /// One of the names of `key` (an [`Allowed::OneOf`] key); absent means the first.
    fn one_of(&self, key: &Key, v: Option<&str>) -> Result<&'static str, PlatformError> {
        let Allowed::OneOf(names) = key.allowed else {
            unreachable!("`{}` is not a names key", key.name)
        };
        let Some(v) = v else {
            return Ok(names.first().copied().unwrap_or_default());
        };
        if let Some(name) = names.iter().find(|n| **n == v) {
            return Ok(name);
        }
        let quoted: Vec<String> = names.iter().map(|n| format!("\"{n}\"")).collect();
        let allowed = match quoted.split_last() {
            Some((last, [])) => last.clone(),
            Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
            None => String::new(),
        };
        Err(PlatformError::OutOfRange {
            key: self.key(key.name),
            value: format!("{v:?}"),
            allowed,
        })
    }

    /// A sensor's bandwidth model from its `bandwidth_hz`, `response` and `damping` keys.
    fn response(
        &self,
        bandwidth_key: &Key,
        damping_key: &Key,
        (bandwidth_hz, kind, damping): (Option<f64>, Option<ResponseKind>, Option<f64>),
    ) -> Result<Response, PlatformError> {
        let Some(bw) = bandwidth_hz else {
            let why = match (kind, damping) {
                (Some(_), _) => "`response` describes the bandwidth model, so it needs a bandwidth",
                (None, Some(_)) => "`damping` belongs to a second-order bandwidth model",
                (None, None) => return Ok(Response::Ideal),
            };
            return Err(PlatformError::Missing {
                key: self.key(bandwidth_key.name),
                why: why.into(),
            });
        };
        let bw = self.number(bandwidth_key, bw)?;
        match kind.unwrap_or_default() {
            ResponseKind::FirstOrder if damping.is_some() => Err(PlatformError::Invalid {
                key: self.key(damping_key.name),
                message: "only a second-order response has a damping ratio; set `response = \"second-order\"`".into(),
            }),
            ResponseKind::FirstOrder => Ok(Response::FirstOrder { bandwidth_hz: bw }),
            ResponseKind::SecondOrder => Ok(Response::SecondOrder {
                bandwidth_hz: bw,
                damping: self.number(
                    damping_key,
                    damping.unwrap_or(core::f64::consts::FRAC_1_SQRT_2),
                )?,
            }),
        }
    }

    /// A white-noise density from the density key or the RMS key (at most one is given), in
    /// the file unit of the density: `N = RMS / √band`.
    fn density_or_rms(
        &self,
        (density_key, density): (&Key, Option<f64>),
        (rms_key, rms): (&Key, Option<f64>),
        band_hz: f64,
    ) -> Result<f64, PlatformError> {
        match (density, rms) {
            (Some(_), Some(_)) => Err(PlatformError::Conflict {
                key: self.key(density_key.name),
                other: self.key(rms_key.name),
            }),
            (Some(d), None) => self.number(density_key, d),
            (None, Some(r)) => Ok(self.number(rms_key, r)? / band_hz.sqrt()),
            (None, None) => Ok(0.0),
        }
    }
}

/// The platform's axes: at least one, none twice.
fn axes(names: &[AxisName]) -> Result<Vec<Axis>, PlatformError> {
    let key = keys::top::AXES.name;
    if names.is_empty() {
        return Err(PlatformError::Missing {
            key: key.into(),
            why: "list at least one of \"x\", \"y\", \"z\"".into(),
        });
    }
    let mut axes: Vec<Axis> = Vec::with_capacity(names.len());
    for a in names {
        let a = Axis::from(*a);
        if axes.contains(&a) {
            return Err(PlatformError::Invalid {
                key: key.into(),
                message: format!("axis \"{a}\" is listed twice"),
            });
        }
        axes.push(a);
    }
    Ok(axes)
}

/// Every gyro, each axis covered, with the default columns filled in: `gyro_<axis>` when the
/// axis has one gyro, else `gyro_<name>`.
fn gyros(files: &[GyroFile], axes: &[Axis], fs: f64) -> Result<Vec<Gyro>, PlatformError> {
    let mut gyros = files
        .iter()
        .enumerate()
        .map(|(i, g)| gyro(i, g, axes, fs))
        .collect::<Result<Vec<_>, _>>()?;
    for a in axes {
        if !gyros.iter().any(|g| g.axis == *a) {
            return Err(PlatformError::Missing {
                key: keys::gyro::TABLE.name.into(),
                why: format!("axis \"{a}\" is in `axes` but has no [[gyro]] with axis = \"{a}\""),
            });
        }
    }
    for i in 0..gyros.len() {
        if gyros[i].column.is_empty() {
            let axis = gyros[i].axis;
            let shared = gyros.iter().filter(|g| g.axis == axis).count() > 1;
            gyros[i].column = if shared {
                format!("gyro_{}", gyros[i].name)
            } else {
                format!("gyro_{axis}")
            };
        }
    }
    Ok(gyros)
}

/// The `i`-th (0-based) `[[gyro]]` table; its column stays empty when not given.
fn gyro(i: usize, g: &GyroFile, axes: &[Axis], fs: f64) -> Result<Gyro, PlatformError> {
    use keys::gyro as k;
    let prefix = format!("{}[{}]", k::TABLE.name, i + 1);
    let c = Check { prefix: &prefix };
    let axis = Axis::from(g.axis);
    if !axes.contains(&axis) {
        return Err(PlatformError::Invalid {
            key: c.key(k::AXIS.name),
            message: format!("\"{axis}\" is not one of the platform's `axes`"),
        });
    }
    let bandwidth = (g.bandwidth_hz, g.response, g.damping);
    let response = c.response(&k::BANDWIDTH_HZ, &k::DAMPING, bandwidth)?;
    let noise_filtered = g.noise_filtered.unwrap_or(false);
    let density_deg_s_rt_hz = c.density_or_rms(
        (&k::NOISE_DENSITY_DEG_S_RT_HZ, g.noise_density_deg_s_rt_hz),
        (&k::NOISE_RMS_DEG_S, g.noise_rms_deg_s),
        noise_band_hz(&response, noise_filtered, fs),
    )?;
    let bias_instability_band_hz = match g.bias_instability_band_hz {
        None => [1e-4, 10.0],
        Some(band) => c.band(&k::BIAS_INSTABILITY_BAND_HZ, band)?,
    };
    let column_unit = match c.one_of(&k::COLUMN_UNIT, g.column_unit.as_deref())? {
        "rad/s" => ColumnUnit::RadPerS,
        _ => ColumnUnit::DegPerS,
    };
    Ok(Gyro {
        name: g.name.clone().unwrap_or_else(|| axis.name().to_string()),
        axis,
        column: g.column.clone().unwrap_or_default(),
        column_unit,
        noise_density_rad_s_rt_hz: density_deg_s_rt_hz * RAD_PER_DEG,
        noise_filtered,
        bias_rad_s: c.optional(&k::BIAS_DEG_S, g.bias_deg_s)? * RAD_PER_DEG,
        bias_instability_rad_s: c.optional(&k::BIAS_INSTABILITY_DEG_H, g.bias_instability_deg_h)?
            * RAD_PER_DEG
            / S_PER_H,
        bias_instability_band_hz,
        rate_random_walk_rad_s_rt_s: c.optional(
            &k::RATE_RANDOM_WALK_DEG_H_RT_H,
            g.rate_random_walk_deg_h_rt_h,
        )? * RAD_PER_DEG
            / (S_PER_H * SQRT_S_PER_H),
        scale_factor_error: c.optional(&k::SCALE_FACTOR_ERROR_PPM, g.scale_factor_error_ppm)?
            * MICRO,
        response,
        quantization_rad_s: c.optional(&k::QUANTIZATION_DEG_S, g.quantization_deg_s)? * RAD_PER_DEG,
        range_rad_s: match g.range_deg_s {
            None => f64::INFINITY,
            Some(r) => c.number(&k::RANGE_DEG_S, r)? * RAD_PER_DEG,
        },
        g_sensitivity_rad_s_per_m_s2: c
            .vector(
                &k::G_SENSITIVITY_DEG_S_PER_G,
                g.g_sensitivity_deg_s_per_g.unwrap_or([0.0; 3]),
            )?
            .map(|x| x * RAD_PER_DEG / STANDARD_GRAVITY_M_S2),
    })
}

/// The `i`-th (0-based) `[[accelerometer]]` table.
fn accelerometer(i: usize, a: &AccelerometerFile, fs: f64) -> Result<Accelerometer, PlatformError> {
    use keys::accelerometer as k;
    let prefix = format!("{}[{}]", k::TABLE.name, i + 1);
    let c = Check { prefix: &prefix };
    let position_m = c.vector(&k::POSITION_M, a.position_m)?;
    let axis = c.vector(&k::AXIS, a.axis)?;
    let norm = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
    if norm == 0.0 {
        return Err(PlatformError::Invalid {
            key: c.key(k::AXIS.name),
            message: "the sensitive axis must not be the zero vector".into(),
        });
    }
    let response = c.response(
        &k::BANDWIDTH_HZ,
        &k::DAMPING,
        (a.bandwidth_hz, a.response, a.damping),
    )?;
    let noise_filtered = a.noise_filtered.unwrap_or(true);
    let density_ug_rt_hz = c.density_or_rms(
        (&k::NOISE_DENSITY_UG_RT_HZ, a.noise_density_ug_rt_hz),
        (&k::NOISE_RMS_UG, a.noise_rms_ug),
        noise_band_hz(&response, noise_filtered, fs),
    )?;
    let drift_ug = c.optional(&k::BIAS_DRIFT_UG, a.bias_drift_ug)?;
    let bias_drift_tau_s = match a.bias_drift_tau_s {
        None if drift_ug > 0.0 => {
            return Err(PlatformError::Missing {
                key: c.key(k::BIAS_DRIFT_TAU_S.name),
                why: "a bias drift needs its correlation time".into(),
            });
        }
        None => 1.0,
        Some(t) => c.number(&k::BIAS_DRIFT_TAU_S, t)?,
    };
    let column_unit = match c.one_of(&k::COLUMN_UNIT, a.column_unit.as_deref())? {
        "g" => ColumnUnit::G,
        "mg" => ColumnUnit::MilliG,
        _ => ColumnUnit::MPerS2,
    };
    let ug = MICRO * STANDARD_GRAVITY_M_S2;
    Ok(Accelerometer {
        name: a.name.clone().unwrap_or_else(|| format!("A{}", i + 1)),
        column: a.column.clone().unwrap_or_else(|| format!("acc_{}", i + 1)),
        column_unit,
        position_m,
        axis: axis.map(|x| x / norm),
        noise_density_m_s2_rt_hz: density_ug_rt_hz * ug,
        noise_filtered,
        response,
        bias_m_s2: c.optional(&k::BIAS_MG, a.bias_mg)? * MILLI * STANDARD_GRAVITY_M_S2,
        bias_drift_m_s2: drift_ug * ug,
        bias_drift_tau_s,
        scale_factor_error: c.optional(&k::SCALE_FACTOR_ERROR_PPM, a.scale_factor_error_ppm)?
            * MICRO,
        misalignment_rad: c
            .vector(
                &k::MISALIGNMENT_MRAD,
                a.misalignment_mrad.unwrap_or([0.0; 3]),
            )?
            .map(|x| x * MILLI),
        quantization_m_s2: c.optional(&k::QUANTIZATION_UG, a.quantization_ug)? * ug,
        range_m_s2: match a.range_g {
            None => f64::INFINITY,
            Some(r) => c.number(&k::RANGE_G, r)? * STANDARD_GRAVITY_M_S2,
        },
    })
}

/// Names and columns must be unique: they become CSV columns and report labels.
fn unique_columns_and_names(
    gyros: &[Gyro],
    accelerometers: &[Accelerometer],
) -> Result<(), PlatformError> {
    let (gyro, accelerometer) = (keys::gyro::TABLE.name, keys::accelerometer::TABLE.name);
    let mut seen: Vec<(&str, String)> = Vec::new();
    for (i, g) in gyros.iter().enumerate() {
        seen.push((g.column.as_str(), format!("{gyro}[{}].column", i + 1)));
    }
    for (i, a) in accelerometers.iter().enumerate() {
        seen.push((
            a.column.as_str(),
            format!("{accelerometer}[{}].column", i + 1),
        ));
    }
    for i in 0..seen.len() {
        if let Some(first) = seen[..i].iter().find(|s| s.0 == seen[i].0) {
            return Err(PlatformError::Invalid {
                key: seen[i].1.clone(),
                message: format!("column \"{}\" is also used by `{}`", seen[i].0, first.1),
            });
        }
    }
    for (list, what) in [
        (
            gyros.iter().map(|g| g.name.as_str()).collect::<Vec<_>>(),
            gyro,
        ),
        (
            accelerometers.iter().map(|a| a.name.as_str()).collect(),
            accelerometer,
        ),
    ] {
        for i in 0..list.len() {
            if list[..i].contains(&list[i]) {
                return Err(PlatformError::Invalid {
                    key: format!("{what}[{}].name", i + 1),
                    message: format!("name \"{}\" is used twice", list[i]),
                });
            }
        }
    }
    Ok(())
}

/// The `[filter]` table at sample rate `fs`.
fn filter_settings(ff: &FilterFile, fs: f64) -> Result<FilterSettings, PlatformError> {
    use keys::filter as k;
    let c = Check {
        prefix: k::TABLE.name,
    };
    let nyquist = 0.5 * fs;
    let noise = noise_source(&c, ff)?;
    let butterworth_order = c.order(&k::BUTTERWORTH_ORDER, ff.butterworth_order.unwrap_or(2))?;
    let cutoff = |key: &Key, v: Option<f64>| {
        c.below_nyquist(key, v.unwrap_or(50.0_f64.min(0.25 * fs)), nyquist)
    };
    Ok(FilterSettings {
        kind: ff.kind.unwrap_or_default(),
        noise,
        butterworth_order,
        butterworth_cutoff_hz: cutoff(&k::BUTTERWORTH_CUTOFF_HZ, ff.butterworth_cutoff_hz)?,
        pt1_cutoff_hz: cutoff(&k::PT1_CUTOFF_HZ, ff.pt1_cutoff_hz)?,
        bias_random_walk_rad_s2_rt_s: c.optional(
            &k::BIAS_RANDOM_WALK_DEG_S2_RT_S,
            ff.bias_random_walk_deg_s2_rt_s,
        )? * RAD_PER_DEG,
        innovation_gate_sigma: match ff.innovation_gate_sigma {
            None => None,
            Some(s) => Some(c.number(&k::INNOVATION_GATE_SIGMA, s)?),
        },
    })
}

/// Where `R` and `Q` come from; explicit values only with `noise_source = "explicit"`.
fn noise_source(c: &Check<'_>, ff: &FilterFile) -> Result<NoiseSource, PlatformError> {
    use keys::filter as k;
    let kind = ff.noise_source.unwrap_or_default();
    if kind != NoiseSourceKind::Explicit && (ff.r_deg2_s2.is_some() || ff.q_deg2_s4.is_some()) {
        let given = if ff.r_deg2_s2.is_some() {
            &k::R_DEG2_S2
        } else {
            &k::Q_DEG2_S4
        };
        return Err(PlatformError::Invalid {
            key: c.key(given.name),
            message: "explicit R and Q need `noise_source = \"explicit\"`".into(),
        });
    }
    let explicit = |key: &Key, v: Option<f64>, what: &str| {
        v.ok_or_else(|| PlatformError::Missing {
            key: c.key(key.name),
            why: format!("`noise_source = \"explicit\"` takes {what} from here"),
        })
    };
    Ok(match kind {
        NoiseSourceKind::Specs => NoiseSource::Specs,
        NoiseSourceKind::PaperLiteral => NoiseSource::PaperLiteral,
        NoiseSourceKind::Explicit => {
            let r = explicit(&k::R_DEG2_S2, ff.r_deg2_s2, "R")?;
            let q = explicit(&k::Q_DEG2_S4, ff.q_deg2_s4, "Q")?;
            NoiseSource::Explicit {
                r_rad2_s2: c.number(&k::R_DEG2_S2, r)? * RAD_PER_DEG * RAD_PER_DEG,
                q_rad2_s4: c.number(&k::Q_DEG2_S4, q)? * RAD_PER_DEG * RAD_PER_DEG,
            }
        }
    })
}
