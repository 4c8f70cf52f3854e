//! Angular acceleration from linear accelerometers (paper §4, and beyond it).
//!
//! # Model
//!
//! An accelerometer at position `r` (m, platform frame, from the platform origin) with unit
//! sensitive axis `u` reads the specific force along `u`:
//!
//! ```text
//! a = u · (f0 + α × r + ω × (ω × r))          [m/s²]
//! ```
//!
//! where `f0 = a0 − g` is the specific force at the origin (translational acceleration minus
//! gravity, so a level accelerometer at rest with its axis up reads +1 g), `α` the angular
//! acceleration (rad/s²) and `ω` the angular rate (rad/s). Since `u · (α × r) = α · (r × u)`,
//! every reading is linear in the unknowns `[α, f0]` once the centripetal term
//! `u · (ω × (ω × r)) = (u·ω)(ω·r) − (u·r)|ω|²` is taken from the gyro.
//!
//! * [`AccelPair`]: two accelerometers with parallel sensitive axes, separated by a baseline `L`
//!   perpendicular to the axes and to the rotation axis: `α = (a1 − a2) / L` (paper eq. 11). The
//!   common translational acceleration and gravity cancel; the centripetal terms are ignored
//!   (they are second order in ω).
//! * [`Triangle`]: the paper's three accelerometers giving two axes (eqs. 13–14):
//!   `αx = (a1 − a2) / Lx`, `αy = (a3 − a2) / Ly`, A2 the common corner. With all sensitive axes
//!   along +z, the sign convention of the model above holds for A2 at the origin, A1 at
//!   `(0, Lx, 0)` and A3 at `(−Ly, 0, 0)` ([`Triangle::mounts`]).
//! * [`AccelArray`]: N accelerometers at any positions and axes, solved by least squares for `α`
//!   and `f0` with the centripetal term from the gyro rate. The pseudo-inverse is computed once
//!   at construction (in `f64`, by QR); a layout that cannot resolve an axis is refused there.

use num_traits::Float;

use crate::axis::Axis;
use crate::error::{Error, finite, positive};
use crate::real::Real;

/// Two accelerometers with parallel sensitive axes a baseline apart (paper eq. 11).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AccelPair<T> {
    baseline_m: T,
    inv_baseline_per_m: T,
}

impl<T: Real> AccelPair<T> {
    /// A pair whose sensitive axes are `baseline_m` apart, measured perpendicular to the axes and
    /// to the rotation axis. The sign of `α` follows the order of the readings: `(a1 − a2) / L`.
    pub fn new(baseline_m: f64) -> Result<Self, Error> {
        let baseline_m = positive("baseline_m", baseline_m)?;
        Ok(Self {
            baseline_m: T::from_f64(baseline_m),
            inv_baseline_per_m: T::from_f64(1.0 / baseline_m),
        })
    }

    /// The baseline, m.
    pub fn baseline_m(&self) -> T {
        self.baseline_m
    }

    /// Angular acceleration `(a1 − a2) / L`, rad/s², from two readings in m/s².
    #[inline(always)]
    pub fn angular_accel_rad_s2(&self, a1_m_s2: T, a2_m_s2: T) -> T {
        (a1_m_s2 - a2_m_s2) * self.inv_baseline_per_m
    }

    /// Variance of the angular acceleration, (rad/s²)², from the two accelerometers' noise
    /// variances in (m/s²)²: `(σ1² + σ2²) / L²` (independent noise).
    pub fn angular_accel_variance(&self, var1_m2_s4: T, var2_m2_s4: T) -> T {
        (var1_m2_s4 + var2_m2_s4) * self.inv_baseline_per_m * self.inv_baseline_per_m
    }
}

/// Three accelerometers in a triangle, A2 the common corner, giving two axes (paper eqs. 13–14).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Triangle<T> {
    x: AccelPair<T>,
    y: AccelPair<T>,
}

impl<T: Real> Triangle<T> {
    /// A triangle with baselines `Lx` (A1–A2) and `Ly` (A3–A2), m.
    pub fn new(baseline_x_m: f64, baseline_y_m: f64) -> Result<Self, Error> {
        let x = AccelPair::new(positive("baseline_x_m", baseline_x_m)?)?;
        let y = AccelPair::new(positive("baseline_y_m", baseline_y_m)?)?;
        Ok(Self { x, y })
    }

    /// The pair A1–A2 that measures `αx`.
    pub fn pair_x(&self) -> &AccelPair<T> {
        &self.x
    }

    /// The pair A3–A2 that measures `αy`.
    pub fn pair_y(&self) -> &AccelPair<T> {
        &self.y
    }

    /// `[αx, αy]` in rad/s² from the readings of A1, A2, A3 in m/s² (eqs. 13–14).
    #[inline(always)]
    pub fn angular_accel_rad_s2(&self, a1_m_s2: T, a2_m_s2: T, a3_m_s2: T) -> [T; 2] {
        [
            self.x.angular_accel_rad_s2(a1_m_s2, a2_m_s2),
            self.y.angular_accel_rad_s2(a3_m_s2, a2_m_s2),
        ]
    }

    /// The geometry for which eqs. 13–14 agree with the array model of this module: sensitive
    /// axes +z, A1 at `(0, Lx, 0)`, A2 at the origin, A3 at `(−Ly, 0, 0)`.
    pub fn mounts(&self) -> [AccelMount<T>; 3] {
        let zero = T::zero();
        let z_axis = [zero, zero, T::one()];
        [
            AccelMount {
                position_m: [zero, self.x.baseline_m, zero],
                axis: z_axis,
            },
            AccelMount {
                position_m: [zero, zero, zero],
                axis: z_axis,
            },
            AccelMount {
                position_m: [-self.y.baseline_m, zero, zero],
                axis: z_axis,
            },
        ]
    }
}

/// Where one accelerometer sits and which way it points.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct AccelMount<T> {
    /// Position in the platform frame, m.
    pub position_m: [T; 3],
    /// Sensitive axis in the platform frame (normalized by [`AccelArray::new`]).
    pub axis: [T; 3],
}

/// What an [`AccelArray`] solves for, in the order of [`AccelArray`]'s unknown vector.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Unknown {
    AngularAccel(usize),
    SpecificForce(usize),
}

/// The least-squares solution of one sample of an [`AccelArray`].
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ArraySolution<T> {
    /// Angular acceleration, rad/s². Axes the layout does not see are 0 (see
    /// [`AccelArray::resolves`]).
    pub angular_accel_rad_s2: [T; 3],
    /// Specific force at the platform origin, `a0 − g`, m/s². Components the layout does not see
    /// are 0; components it cannot tell apart are folded into one of them.
    pub specific_force_m_s2: [T; 3],
    /// Root-mean-square residual of the fit, m/s² (0 when the layout has no redundancy).
    pub residual_rms_m_s2: T,
}

/// N ≤ `CAP` accelerometers at known positions and axes, solved by least squares for the angular
/// acceleration and the specific force at the origin, with the centripetal term from the gyro.
///
/// `CAP` is the capacity (a const generic, so the array needs no heap); the layout may use fewer.
/// The unknowns are every component of `α` and `f0` that the layout sees (a column of the design
/// matrix that is not zero). Construction fails with [`Error::UnresolvableAxis`] when a requested
/// axis is not seen, or when any seen axis of `α` cannot be told apart from the other unknowns;
/// it never produces a NaN at run time from finite readings.
#[derive(Clone, Debug)]
pub struct AccelArray<T, const CAP: usize> {
    len: usize,
    mounts: [AccelMount<T>; CAP],
    /// `u_i · r_i`, m, for the centripetal term.
    axis_dot_position_m: [T; CAP],
    unknowns: [Unknown; 6],
    unknown_count: usize,
    /// Rows of the pseudo-inverse `(AᵀA)⁻¹Aᵀ`, one per unknown.
    pinv: [[T; CAP]; 6],
    /// Rows of the design matrix, one per accelerometer, over the unknowns.
    design: [[T; 6]; CAP],
    resolves: [bool; 3],
}

/// Relative size below which a design-matrix column is taken as zero.
const ZERO_TOLERANCE: f64 = 1e-9;
/// Relative size of what is left of a column after projecting out the others, below which the
/// column is taken as dependent on them.
const DEPENDENCE_TOLERANCE: f64 = 1e-8;

impl<T: Real, const CAP: usize> AccelArray<T, CAP> {
    /// An array that must resolve the angular acceleration about every axis in `axes`.
    ///
    /// Positions in m; axes need not be unit vectors (they are normalized). Errors:
    /// [`Error::LengthMismatch`] when there are more mounts than `CAP`,
    /// [`Error::ZeroSensitiveAxis`], [`Error::NonFinite`], [`Error::NoAxisRequested`] and
    /// [`Error::UnresolvableAxis`].
    pub fn new(mounts: &[AccelMount<f64>], axes: &[Axis]) -> Result<Self, Error> {
        if mounts.len() > CAP || mounts.is_empty() {
            return Err(Error::LengthMismatch {
                parameter: "mounts",
                expected: CAP,
                got: mounts.len(),
            });
        }
        if axes.is_empty() {
            return Err(Error::NoAxisRequested);
        }
        let n = mounts.len();
        let mut unit = [AccelMount::<f64>::default(); CAP];
        for (i, m) in mounts.iter().enumerate() {
            for k in 0..3 {
                finite("mounts.position_m", m.position_m[k])?;
                finite("mounts.axis", m.axis[k])?;
            }
            let norm = norm3(m.axis);
            if norm == 0.0 {
                return Err(Error::ZeroSensitiveAxis { accelerometer: i });
            }
            unit[i] = AccelMount {
                position_m: m.position_m,
                axis: [m.axis[0] / norm, m.axis[1] / norm, m.axis[2] / norm],
            };
        }

        // Design-matrix columns: α about x, y, z (entries (r × u)), then f0 along x, y, z (u).
        let mut columns = [[0.0f64; CAP]; 6];
        for (i, m) in unit.iter().take(n).enumerate() {
            let c = cross3(m.position_m, m.axis);
            for k in 0..3 {
                columns[k][i] = c[k];
                columns[3 + k][i] = m.axis[k];
            }
        }
        // Scale for "zero": the largest lever arm and unit axes.
        let lever_scale_m = unit
            .iter()
            .take(n)
            .map(|m| norm3(m.position_m))
            .fold(0.0f64, f64::max);

        // Modified Gram-Schmidt with the specific-force columns first, so an axis of α that
        // the layout confuses with a translation is the one reported.
        let order = [3usize, 4, 5, 0, 1, 2];
        let mut q = [[0.0f64; CAP]; 6];
        let mut r = [[0.0f64; 6]; 6];
        let mut unknowns = [Unknown::SpecificForce(0); 6];
        let mut kept_columns = [0usize; 6];
        let mut count = 0usize;
        let mut resolves = [false; 3];
        for &col in &order {
            let scale = if col < 3 { lever_scale_m } else { 1.0 };
            let original_norm = norm(&columns[col][..n]);
            if original_norm <= ZERO_TOLERANCE * scale {
                continue; // the layout does not see this unknown at all
            }
            let mut v = columns[col];
            let mut coeffs = [0.0f64; 6];
            for j in 0..count {
                let d = dot(&q[j][..n], &v[..n]);
                coeffs[j] = d;
                for i in 0..n {
                    v[i] -= d * q[j][i];
                }
            }
            // Re-orthogonalize once for accuracy (classical "twice is enough").
            for j in 0..count {
                let d = dot(&q[j][..n], &v[..n]);
                coeffs[j] += d;
                for i in 0..n {
                    v[i] -= d * q[j][i];
                }
            }
            let residual = norm(&v[..n]);
            if residual <= DEPENDENCE_TOLERANCE * original_norm {
                if col < 3 {
                    return Err(Error::UnresolvableAxis {
                        axis: Axis::ALL[col],
                    });
                }
                continue; // a translation the layout cannot separate: fold it into the others
            }
            for i in 0..n {
                q[count][i] = v[i] / residual;
            }
            for (j, c) in coeffs.iter().enumerate().take(count) {
                r[j][count] = *c;
            }
            r[count][count] = residual;
            unknowns[count] = if col < 3 {
                resolves[col] = true;
                Unknown::AngularAccel(col)
            } else {
                Unknown::SpecificForce(col - 3)
            };
            kept_columns[count] = col;
            count += 1;
        }
        for &axis in axes {
            if !resolves[axis.index()] {
                return Err(Error::UnresolvableAxis { axis });
            }
        }

        // Pseudo-inverse rows: solve R X = Qᵀ by back substitution (X = R⁻¹ Qᵀ).
        let mut pinv64 = [[0.0f64; CAP]; 6];
        for i in 0..n {
            for row in (0..count).rev() {
                let mut s = q[row][i];
                for k in row + 1..count {
                    s -= r[row][k] * pinv64[k][i];
                }
                pinv64[row][i] = s / r[row][row];
            }
        }

        let mut mounts_t = [AccelMount::<T>::default(); CAP];
        let mut axis_dot_position_m = [T::zero(); CAP];
        let mut pinv = [[T::zero(); CAP]; 6];
        let mut design = [[T::zero(); 6]; CAP];
        for i in 0..n {
            let m = unit[i];
            mounts_t[i] = AccelMount {
                position_m: m.position_m.map(T::from_f64),
                axis: m.axis.map(T::from_f64),
            };
            axis_dot_position_m[i] = T::from_f64(dot3(m.axis, m.position_m));
            for j in 0..count {
                pinv[j][i] = T::from_f64(pinv64[j][i]);
                design[i][j] = T::from_f64(columns[kept_columns[j]][i]);
            }
        }
        Ok(Self {
            len: n,
            mounts: mounts_t,
            axis_dot_position_m,
            unknowns,
            unknown_count: count,
            pinv,
            design,
            resolves,
        })
    }

    /// The paper's triangle as an array (centripetal terms included), resolving x and y.
    pub fn from_triangle(baseline_x_m: f64, baseline_y_m: f64) -> Result<Self, Error> {
        let t = Triangle::<f64>::new(baseline_x_m, baseline_y_m)?;
        Self::new(&t.mounts(), &[Axis::X, Axis::Y])
    }

    /// Number of accelerometers.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Always false: an array has at least one accelerometer.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The mounts, with unit sensitive axes.
    pub fn mounts(&self) -> &[AccelMount<T>] {
        &self.mounts[..self.len]
    }

    /// Whether the layout resolves the angular acceleration about each axis (x, y, z).
    pub fn resolves(&self) -> [bool; 3] {
        self.resolves
    }

    /// Number of unknowns solved for (resolved axes of `α` plus seen components of `f0`).
    pub fn unknown_count(&self) -> usize {
        self.unknown_count
    }

    /// Variance of the solved angular acceleration about each axis, (rad/s²)², for independent
    /// accelerometer noise of variance `noise_var_m2_s4[i]` ((m/s²)², one per accelerometer):
    /// `Σ_i M_ji² σ_i²` with `M` the pseudo-inverse. For a pair it is `(σ1² + σ2²)/L²`. Axes the
    /// layout does not resolve are 0.
    pub fn angular_accel_variance(&self, noise_var_m2_s4: &[T]) -> Result<[T; 3], Error> {
        if noise_var_m2_s4.len() != self.len {
            return Err(Error::LengthMismatch {
                parameter: "noise_var_m2_s4",
                expected: self.len,
                got: noise_var_m2_s4.len(),
            });
        }
        let mut out = [T::zero(); 3];
        for (j, u) in self.unknowns[..self.unknown_count].iter().enumerate() {
            if let Unknown::AngularAccel(k) = *u {
                out[k] = self.pinv[j][..self.len]
                    .iter()
                    .zip(noise_var_m2_s4)
                    .fold(T::zero(), |s, (&m, &v)| s + m * m * v);
            }
        }
        Ok(out)
    }

    /// The centripetal part of accelerometer `i`'s reading, `u·(ω×(ω×r))`, m/s².
    #[inline(always)]
    fn centripetal_m_s2(&self, i: usize, rate_rad_s: [T; 3]) -> T {
        let m = &self.mounts[i];
        let u_dot_w = dot3(m.axis, rate_rad_s);
        let w_dot_r = dot3(rate_rad_s, m.position_m);
        let w2 = dot3(rate_rad_s, rate_rad_s);
        u_dot_w * w_dot_r - self.axis_dot_position_m[i] * w2
    }

    /// Solves one sample: readings in m/s² (one per accelerometer, in mount order) and the gyro
    /// rate in rad/s for the centripetal term (pass zeros to neglect it). NaN readings give NaN
    /// in the unknowns they feed; a reading slice of the wrong length is an error.
    #[inline]
    pub fn solve(
        &self,
        readings_m_s2: &[T],
        rate_rad_s: [T; 3],
    ) -> Result<ArraySolution<T>, Error> {
        if readings_m_s2.len() != self.len {
            return Err(Error::LengthMismatch {
                parameter: "readings_m_s2",
                expected: self.len,
                got: readings_m_s2.len(),
            });
        }
        let mut corrected = [T::zero(); CAP];
        for (i, (c, &a)) in corrected.iter_mut().zip(readings_m_s2).enumerate() {
            *c = a - self.centripetal_m_s2(i, rate_rad_s);
        }
        let mut x = [T::zero(); 6];
        for (j, xj) in x.iter_mut().enumerate().take(self.unknown_count) {
            *xj = self.pinv[j]
                .iter()
                .zip(&corrected[..self.len])
                .fold(T::zero(), |s, (&p, &c)| s + p * c);
        }
        let mut sum_sq = T::zero();
        for i in 0..self.len {
            let fitted = self.design[i]
                .iter()
                .zip(&x[..self.unknown_count])
                .fold(T::zero(), |s, (&d, &v)| s + d * v);
            let e = corrected[i] - fitted;
            sum_sq = sum_sq + e * e;
        }
        let mut out = ArraySolution::default();
        for (u, &v) in self.unknowns[..self.unknown_count].iter().zip(&x) {
            match *u {
                Unknown::AngularAccel(k) => out.angular_accel_rad_s2[k] = v,
                Unknown::SpecificForce(k) => out.specific_force_m_s2[k] = v,
            }
        }
        out.residual_rms_m_s2 = (sum_sq / T::from_f64(self.len as f64)).sqrt();
        Ok(out)
    }

    /// The reading each accelerometer would give for a rigid-body state, m/s²: the forward model
    /// of this module (for tests, simulation and residual checks). Writes `out[..len]`.
    pub fn predict_readings(
        &self,
        angular_accel_rad_s2: [T; 3],
        rate_rad_s: [T; 3],
        specific_force_m_s2: [T; 3],
        out: &mut [T],
    ) -> Result<(), Error> {
        if out.len() < self.len {
            return Err(Error::LengthMismatch {
                parameter: "out",
                expected: self.len,
                got: out.len(),
            });
        }
        for (i, o) in out.iter_mut().enumerate().take(self.len) {
            let m = &self.mounts[i];
            let tangential = dot3(angular_accel_rad_s2, cross3(m.position_m, m.axis));
            *o = dot3(m.axis, specific_force_m_s2)
                + tangential
                + self.centripetal_m_s2(i, rate_rad_s);
        }
        Ok(())
    }
}

#[inline(always)]
fn dot3<T: Real>(a: [T; 3], b: [T; 3]) -> T {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline(always)]
fn cross3<T: Real>(a: [T; 3], b: [T; 3]) -> [T; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn norm3(a: [f64; 3]) -> f64 {
    Float::sqrt(dot3(a, a))
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn norm(a: &[f64]) -> f64 {
    Float::sqrt(dot(a, a))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mount(p: [f64; 3], u: [f64; 3]) -> AccelMount<f64> {
        AccelMount {
            position_m: p,
            axis: u,
        }
    }

    #[test]
    fn pair_is_difference_over_baseline() {
        let p = AccelPair::<f64>::new(0.1).unwrap();
        assert_eq!(p.angular_accel_rad_s2(1.5, 0.5), 10.0);
        assert_eq!(
            AccelPair::<f64>::new(0.0),
            Err(Error::NotPositive {
                parameter: "baseline_m",
                value: 0.0
            })
        );
    }

    #[test]
    fn degenerate_layout_names_the_axis() {
        // Two z accelerometers on the x axis see α_y only.
        let m = [
            mount([0.05, 0.0, 0.0], [0.0, 0.0, 1.0]),
            mount([-0.05, 0.0, 0.0], [0.0, 0.0, 1.0]),
        ];
        let e = AccelArray::<f64, 4>::new(&m, &[Axis::X]).unwrap_err();
        assert_eq!(e, Error::UnresolvableAxis { axis: Axis::X });
        assert!(AccelArray::<f64, 4>::new(&m, &[Axis::Y]).is_ok());
    }
}
