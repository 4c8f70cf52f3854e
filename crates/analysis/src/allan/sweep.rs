//! The hot loops: the phase in rate-samples and the sums of squared differences.
//!
//! **The phase without a buffer.** For rate data the phase `z` is not stored: [`Phase::Rate`]
//! keeps the mean and `z` at every [`ROW`]-th index, and any stretch of `z` is rebuilt from the
//! samples when a sweep needs it (a running sum over at most [`ROW`] samples, eight rows side
//! by side), so the overlapping estimators need one pass over the record for the row totals and
//! then only cache-sized buffers. Rebuilt or stored ([`Phase::materialize`]), `z` is the same
//! to the bit.
//!
//! **Vector code.** The hot loops run inside [`vectorized`], compiled for the widest
//! instruction set the CPU offers (AVX-512, AVX2, or the target's baseline; `pulp` detects it at
//! run time). Accumulation keeps 8 lanes (lane `l` sums the indices `≡ l mod 8`) whatever the
//! vector width, in a fixed order, with fused multiply-adds where the hardware has them: results
//! are bit-identical on AVX-512 and AVX2 (tested; NEON follows the same order) and for any
//! number of threads (work is split in tasks fixed by the record length and combined in order);
//! only the scalar fallback, without fused multiply-add, rounds its last bits differently. The
//! order does depend on which other factors are asked for (four octave-spaced factors share a
//! loop, large ones are grouped): a `τ` computed alone may differ from the same `τ` in an octave
//! run in its last bit.

use pulp::{Simd, WithSimd};
use rayon::prelude::*;

use super::{AllanKind, Sum};
use crate::progress::Progress;

/// Indices per block of the sweep: a block of each region it reads fits in L1.
pub(super) const BLOCK: usize = 2048;
/// Blocks per parallel task (fixed, so results do not depend on the thread count).
const BLOCKS_PER_TASK: usize = 64;
/// Independent accumulator lanes (one AVX-512 register, two AVX2 registers).
const LANES: usize = 8;

/// Runs `op` compiled for the best instruction set the CPU has (see the module docs).
///
/// `op` is a [`WithSimd`] whose `with_simd` is `#[inline(always)]` and calls only
/// `#[inline(always)]` functions, so that all of it is compiled for the detected target (a
/// closure would not be inlined, and would run as baseline code).
#[inline(always)]
fn vectorized<Op: WithSimd>(op: Op) -> Op::Output {
    #[cfg(all(test, target_arch = "x86_64"))]
    let op = match tests::forced(op) {
        Ok(out) => return out,
        Err(op) => op,
    };
    pulp::Arch::new().dispatch(op)
}

/// Declares a [`WithSimd`] operation: a struct of the arguments and the body to vectorize.
macro_rules! simd_op {
    ($name:ident<$lt:lifetime>($simd:ident) { $($field:ident: $ty:ty),* $(,)? } -> $out:ty $body:block) => {
        struct $name<$lt> { $($field: $ty),* }
        impl<$lt> WithSimd for $name<$lt> {
            type Output = $out;
            #[inline(always)]
            fn with_simd<S: Simd>(self, $simd: S) -> $out {
                let $name { $($field),* } = self;
                $body
            }
        }
    };
}

simd_op!(RowTotals<'a>(_simd) { y: &'a [f64], y0: f64 } -> Vec<f64> {
    y.chunks(ROW).map(|row| lane_sum(row, y0)).collect()
});

simd_op!(Fill<'a>(_simd) { phase: &'a Phase<'a>, from: usize, out: &'a mut [f64] } -> () {
    phase.fill(from, out)
});

simd_op!(NaturalTask<'a>(simd) { sweep: &'a Natural<'a>, range: core::ops::Range<usize> } -> (Vec<Sum>, u64) {
    if fused::<S>() {
        sweep.task::<S, true>(simd, range)
    } else {
        sweep.task::<S, false>(simd, range)
    }
});

simd_op!(ResidueTask<'a>(simd) { sweep: &'a Residue<'a>, rows: core::ops::Range<usize> } -> (Vec<Sum>, u64) {
    if fused::<S>() {
        sweep.task::<S, true>(simd, rows)
    } else {
        sweep.task::<S, false>(simd, rows)
    }
});

/// Whether the instruction set `S` has a hardware fused multiply-add (x86 AVX2 / AVX-512,
/// AArch64 NEON); without one (`pulp`'s scalar fallback on older x86) a software `fma` would be
/// slow, and the loops use a separate multiply and add instead.
#[inline(always)]
fn fused<S: Simd>() -> bool {
    !S::IS_SCALAR && cfg!(any(target_arch = "x86_64", target_arch = "aarch64"))
}

/// The lanes' total in a fixed pairwise order.
#[inline(always)]
fn lane_total(a: [f64; LANES]) -> f64 {
    ((a[0] + a[1]) + (a[2] + a[3])) + ((a[4] + a[5]) + (a[6] + a[7]))
}

/// `Σ (x − x0)` with [`LANES`] lanes.
#[inline(always)]
fn lane_sum(x: &[f64], x0: f64) -> f64 {
    let mut acc = [0.0f64; LANES];
    let mut it = x.chunks_exact(LANES);
    for c in &mut it {
        for l in 0..LANES {
            acc[l] += c[l] - x0;
        }
    }
    it.remainder()
        .iter()
        .fold(lane_total(acc), |s, v| s + (v - x0))
}

/// The mean-free phase in rate-samples, `N + 1` points.
pub(super) enum Phase<'a> {
    /// Stored (phase data, or rate data after [`Phase::materialize`]).
    Stored(&'a [f64]),
    /// Rebuilt on demand from rate samples.
    Rate(&'a RatePhase<'a>),
}

/// The phase of rate data `y`, `z_j = Σ_{i<j} (y_i − ȳ)`, kept as the mean and `z` at every
/// [`ROW`]-th index.
///
/// Precision: the mean and the row starts `z_{g·ROW}` are Neumaier-compensated sums of the
/// 512-sample row totals of `y − y₀` (`y₀` the first sample, so that a large bias stays out of
/// the rounding; each total centred with one rounding, `T − (ȳ − y₀)·len`); inside a row,
/// `z_{g·ROW+k} = z_{g·ROW} + (y − ȳ)` summed left to right over `k < 512` samples, so rounding
/// never accumulates over more than 512 samples.
pub(super) struct RatePhase<'a> {
    y: &'a [f64],
    /// `ȳ` (not finite when a sample is not finite).
    pub(super) mean: f64,
    /// What `mean` lacks of the exact mean (its rounding, up to half an ulp of `ȳ`): `z` is
    /// mean-free to within the ramp `k·mean_residual`, to which the variances are blind and
    /// which TIE and MTIE take back out.
    pub(super) mean_residual: f64,
    /// `z` at `g·ROW`, `g = 0 ..= N / ROW`.
    starts: Vec<f64>,
}

impl<'a> RatePhase<'a> {
    /// One pass over `y` (parallel, vectorized).
    pub(super) fn new(y: &'a [f64]) -> Self {
        // Totals of `y − y₀`: a large bias does not enter the sums' rounding.
        let y0 = y.first().copied().unwrap_or(0.0);
        let totals: Vec<f64> = y
            .par_chunks(ROW * 64)
            .flat_map_iter(|y| vectorized(RowTotals { y, y0 }))
            .collect();
        let mut sum = Sum::default();
        totals.iter().for_each(|t| sum.add(*t));
        let mean = y0 + sum.value() / y.len() as f64;
        // Row totals of `y − ȳ`, with the offset exactly as the rows will subtract it.
        let offset = mean - y0;
        let mut starts = Vec::with_capacity(totals.len() + 1);
        let mut acc = Sum::default();
        starts.push(0.0);
        for (t, c) in totals.iter().zip(y.chunks(ROW)) {
            acc.add((-offset).mul_add(c.len() as f64, *t));
            starts.push(acc.value());
        }
        // The total over every row is `z_N`, zero for the exact mean: `N` times the mean's
        // rounding.
        let mean_residual = acc.value() / y.len().max(1) as f64;
        // `z` has N + 1 points: no start beyond the last one.
        starts.truncate(y.len() / ROW + 1);
        Self {
            y,
            mean,
            mean_residual,
            starts,
        }
    }

    /// Eight whole rows `g[c]` into `out[c]`, side by side (independent dependency chains).
    #[inline(always)]
    fn rows8(&self, g: [usize; 8], out: [&mut [f64]; 8]) {
        let mean = self.mean;
        let y: [&[f64]; 8] = core::array::from_fn(|c| &self.y[g[c] * ROW..g[c] * ROW + ROW - 1]);
        let mut s: [f64; 8] = core::array::from_fn(|c| self.starts[g[c]]);
        for c in 0..8 {
            out[c][0] = s[c];
        }
        for k in 1..ROW {
            for c in 0..8 {
                s[c] += y[c][k - 1] - mean;
                out[c][k] = s[c];
            }
        }
    }
}

/// Sequential reads of the phase, one point at a time (for the modified variance).
pub(crate) trait Reader {
    /// `z[i]`.
    fn at(&mut self, i: usize) -> f64;
}

impl Reader for &[f64] {
    #[inline(always)]
    fn at(&mut self, i: usize) -> f64 {
        self[i]
    }
}

/// A [`Reader`] over a rebuilt phase: rebuilds [`CURSOR`] points at a time from where it is
/// read, so that increasing reads cost about one addition each.
pub(crate) struct Cursor<'p> {
    z: &'p Phase<'p>,
    from: usize,
    buf: Vec<f64>,
}

/// Points a [`Cursor`] rebuilds at once.
const CURSOR: usize = 8 * ROW;

impl<'p> Cursor<'p> {
    pub(crate) fn new(z: &'p Phase<'p>) -> Self {
        Self {
            z,
            from: 0,
            buf: Vec::new(),
        }
    }
}

impl Reader for Cursor<'_> {
    #[inline]
    fn at(&mut self, i: usize) -> f64 {
        if i < self.from || i >= self.from + self.buf.len() {
            // Start the stretch at a row boundary, so the rebuild runs eight rows side by side.
            self.from = i - i % ROW;
            let n = CURSOR.min(self.z.len() - self.from);
            self.buf.resize(n, 0.0);
            self.z.fill(self.from, &mut self.buf);
        }
        self.buf[i - self.from]
    }
}

impl Phase<'_> {
    /// Phase points (`N + 1` for `N` rate samples).
    pub(super) fn len(&self) -> usize {
        match self {
            Phase::Stored(z) => z.len(),
            Phase::Rate(r) => r.y.len() + 1,
        }
    }

    /// `z[from .. from + out.len()]` into `out`.
    #[inline(always)]
    fn fill(&self, from: usize, out: &mut [f64]) {
        let r = match self {
            Phase::Stored(z) => return out.copy_from_slice(&z[from..from + out.len()]),
            Phase::Rate(r) => r,
        };
        let (end, mut j) = (from + out.len(), from);
        while j < end {
            let (g, o) = (j / ROW, j - from);
            if j % ROW == 0 && end - j >= 8 * ROW && (g + 8) * ROW <= r.y.len() {
                let mut parts = out[o..o + 8 * ROW].chunks_exact_mut(ROW);
                let out8 = core::array::from_fn(|_| parts.next().expect("eight rows"));
                r.rows8(core::array::from_fn(|c| g + c), out8);
                j += 8 * ROW;
            } else {
                // A partial row: rebuild it from its start, keep the part asked for.
                let row_end = ((g + 1) * ROW).min(end);
                let mut s = r.starts[g];
                for i in g * ROW..j {
                    s += r.y[i] - r.mean;
                }
                out[o] = s;
                for i in j + 1..row_end {
                    s += r.y[i - 1] - r.mean;
                    out[i - from] = s;
                }
                j = row_end;
            }
        }
    }

    /// `z[k·m]` for `k < count` (`(count − 1)·m < N + 1`), bit-identical to the stored phase:
    /// a stored phase is read in place; rebuilt, small factors rebuild the stretch and keep
    /// every `m`-th point, larger ones rebuild each point from its row start.
    pub(super) fn every(&self, m: usize, count: usize) -> Vec<f64> {
        if count == 0 {
            return Vec::new();
        }
        match self {
            Phase::Stored(z) => z.iter().step_by(m).take(count).copied().collect(),
            Phase::Rate(r) if m >= ROW => (0..count)
                .map(|k| {
                    let j = k * m;
                    let g = j / ROW;
                    let mut s = r.starts[g];
                    for v in &r.y[g * ROW..j] {
                        s += v - r.mean;
                    }
                    s
                })
                .collect(),
            Phase::Rate(_) => {
                let span = (count - 1) * m + 1;
                let mut out = Vec::with_capacity(count);
                let mut buf = vec![0.0; (64 * ROW).min(span)];
                for from in (0..span).step_by(buf.len()) {
                    let n = buf.len().min(span - from);
                    vectorized(Fill {
                        phase: self,
                        from,
                        out: &mut buf[..n],
                    });
                    let first = from.next_multiple_of(m) - from;
                    out.extend(buf[..n].iter().skip(first).step_by(m));
                }
                out
            }
        }
    }

    /// The whole phase in `z` (a buffer of the right length is overwritten, any other replaced
    /// by a fresh allocation first touched by the parallel fill).
    pub(super) fn materialize(&self, z: &mut Vec<f64>) {
        let n = self.len();
        if z.len() != n {
            *z = vec![0.0; n];
        }
        z.par_chunks_mut(64 * ROW).enumerate().for_each(|(c, out)| {
            vectorized(Fill {
                phase: self,
                from: c * 64 * ROW,
                out,
            })
        });
    }
}

/// `acc + d²` lane-wise, fused (one rounding) or not.
#[inline(always)]
fn add_sq<S: Simd, const F: bool>(simd: S, acc: S::f64s, d: S::f64s) -> S::f64s {
    if F {
        simd.mul_add_f64s(d, d, acc)
    } else {
        simd.add_f64s(acc, simd.mul_f64s(d, d))
    }
}

/// Scalar [`add_sq`].
#[inline(always)]
fn add_sq1<const F: bool>(acc: f64, d: f64) -> f64 {
    if F { d.mul_add(d, acc) } else { acc + d * d }
}

/// Second difference `hi − 2·mid + lo` as `(hi + lo) − 2·mid`: `2·mid` is exact, so fused or
/// not it is rounded the same way.
#[inline(always)]
fn d2<S: Simd, const F: bool>(simd: S, hi: S::f64s, mid: S::f64s, lo: S::f64s) -> S::f64s {
    let t = simd.add_f64s(hi, lo);
    if F {
        simd.mul_add_f64s(simd.splat_f64s(-2.0), mid, t)
    } else {
        simd.sub_f64s(t, simd.add_f64s(mid, mid))
    }
}

/// Scalar [`d2`].
#[inline(always)]
fn d2_1<const F: bool>(hi: f64, mid: f64, lo: f64) -> f64 {
    if F {
        (-2.0f64).mul_add(mid, hi + lo)
    } else {
        (hi + lo) - (mid + mid)
    }
}

/// Third difference `z₃ − 3z₂ + 3z₁ − z₀` as `(z₃ − z₀) − 3(z₂ − z₁)`.
#[inline(always)]
fn d3<S: Simd, const F: bool>(simd: S, z: [S::f64s; 4]) -> S::f64s {
    let (outer, inner) = (simd.sub_f64s(z[3], z[0]), simd.sub_f64s(z[2], z[1]));
    if F {
        simd.mul_add_f64s(simd.splat_f64s(-3.0), inner, outer)
    } else {
        simd.sub_f64s(outer, simd.mul_f64s(simd.splat_f64s(3.0), inner))
    }
}

/// Scalar [`d3`].
#[inline(always)]
fn d3_1<const F: bool>(z: [f64; 4]) -> f64 {
    let (outer, inner) = (z[3] - z[0], z[2] - z[1]);
    if F {
        (-3.0f64).mul_add(inner, outer)
    } else {
        outer - 3.0 * inner
    }
}

/// Vectors per group of [`LANES`] samples on `S` (1 for AVX-512, 2 for AVX2, 8 scalar): lane
/// `l` of the accumulators always sums the indices `i ≡ l (mod 8)`, whatever the vector width.
#[inline(always)]
const fn per_group<S: Simd>() -> usize {
    LANES / S::F64_LANES
}

/// The [`LANES`] accumulator lanes' total in a fixed order.
#[inline(always)]
fn acc_total<S: Simd>(acc: &[S::f64s; LANES]) -> f64 {
    let lanes: &[f64] = pulp::bytemuck::cast_slice(&acc[..per_group::<S>()]);
    lane_total(core::array::from_fn(|l| lanes[l]))
}

/// The samples of `x` as whole vectors (the tail of fewer than [`LANES`] left out).
#[inline(always)]
fn vectors<S: Simd>(x: &[f64]) -> &[S::f64s] {
    S::as_simd_f64s(&x[..x.len() - x.len() % LANES]).0
}

/// `Σ_i d2(hi[i], mid[i], lo[i])²` over `lo.len()` indices (at most a block or a row).
#[inline(always)]
fn sq2<S: Simd, const F: bool>(simd: S, lo: &[f64], mid: &[f64], hi: &[f64]) -> f64 {
    let n = lo.len();
    let (mid, hi) = (&mid[..n], &hi[..n]);
    let (vl, vm, vh) = (vectors::<S>(lo), vectors::<S>(mid), vectors::<S>(hi));
    let g = per_group::<S>();
    let mut acc = [simd.splat_f64s(0.0); LANES];
    for ((l, m), h) in vl
        .chunks_exact(g)
        .zip(vm.chunks_exact(g))
        .zip(vh.chunks_exact(g))
    {
        for j in 0..g {
            acc[j] = add_sq::<S, F>(simd, acc[j], d2::<S, F>(simd, h[j], m[j], l[j]));
        }
    }
    (n - n % LANES..n).fold(acc_total::<S>(&acc), |s, i| {
        add_sq1::<F>(s, d2_1::<F>(hi[i], mid[i], lo[i]))
    })
}

/// [`sq2`] for four octave-spaced factors sharing their loads: `v[0] = z[i..]` and
/// `v[k] = z[i + 2^(k−1)·m..]`, `k = 1..=5`, give the factors `m, 2m, 4m, 8m` (6 loads per index
/// instead of 12); each factor's value equals [`sq2`]'s bit for bit.
#[inline(always)]
fn sq2_octave4<S: Simd, const F: bool>(simd: S, v: [&[f64]; 6]) -> [f64; 4] {
    let n = v[0].len();
    let v: [&[f64]; 6] = core::array::from_fn(|k| &v[k][..n]);
    let (r, w1, w2, w4, w8, w16) = (
        vectors::<S>(v[0]),
        vectors::<S>(v[1]),
        vectors::<S>(v[2]),
        vectors::<S>(v[3]),
        vectors::<S>(v[4]),
        vectors::<S>(v[5]),
    );
    let zero = simd.splat_f64s(0.0);
    let (mut a1, mut a2, mut a4, mut a8) =
        ([zero; LANES], [zero; LANES], [zero; LANES], [zero; LANES]);
    for k in 0..r.len() {
        let j = k % per_group::<S>();
        let (r, v1, v2, v4, v8, v16) = (r[k], w1[k], w2[k], w4[k], w8[k], w16[k]);
        a1[j] = add_sq::<S, F>(simd, a1[j], d2::<S, F>(simd, v2, v1, r));
        a2[j] = add_sq::<S, F>(simd, a2[j], d2::<S, F>(simd, v4, v2, r));
        a4[j] = add_sq::<S, F>(simd, a4[j], d2::<S, F>(simd, v8, v4, r));
        a8[j] = add_sq::<S, F>(simd, a8[j], d2::<S, F>(simd, v16, v8, r));
    }
    let mut out = [&a1, &a2, &a4, &a8].map(acc_total::<S>);
    for i in n - n % LANES..n {
        for k in 0..4 {
            out[k] = add_sq1::<F>(out[k], d2_1::<F>(v[k + 2][i], v[k + 1][i], v[0][i]));
        }
    }
    out
}

/// `Σ_i d3(z3[i], z2[i], z1[i], z0[i])²` over `z0.len()` indices.
#[inline(always)]
fn sq3<S: Simd, const F: bool>(simd: S, z: [&[f64]; 4]) -> f64 {
    let n = z[0].len();
    let z: [&[f64]; 4] = core::array::from_fn(|k| &z[k][..n]);
    let v: [&[S::f64s]; 4] = core::array::from_fn(|k| vectors::<S>(z[k]));
    let mut acc = [simd.splat_f64s(0.0); LANES];
    for k in 0..v[0].len() {
        let j = k % per_group::<S>();
        let d = d3::<S, F>(simd, [v[0][k], v[1][k], v[2][k], v[3][k]]);
        acc[j] = add_sq::<S, F>(simd, acc[j], d);
    }
    (n - n % LANES..n).fold(acc_total::<S>(&acc), |s, i| {
        add_sq1::<F>(s, d3_1::<F>([z[0][i], z[1][i], z[2][i], z[3][i]]))
    })
}

/// The squared difference of `kind` over `rows[0].len()` indices; `rows[k]` starts `k` lags on.
#[inline(always)]
fn sq_kind<S: Simd, const F: bool>(simd: S, kind: AllanKind, rows: [&[f64]; 4]) -> f64 {
    if kind == AllanKind::Overlapping {
        sq2::<S, F>(simd, rows[0], rows[1], rows[2])
    } else {
        sq3::<S, F>(simd, rows)
    }
}

/// Factors from which the sweep switches from index order to the residue order of
/// [`Residue`]: below, every region a block reads (offsets up to `order·m`) stays in L2.
const RESIDUE_FROM_M: usize = 1 << 13;
/// Largest `m / base` in one residue group: its ring of `order·128 + 9` rows of [`ROW`]
/// samples (about 1 MB for Allan) stays in L2.
const RESIDUE_MAX_RATIO: usize = 128;
/// Samples per row of the residue order.
const ROW: usize = 512;

/// Sums of squared differences of every overlapping-estimator factor in `ms` (Allan or
/// Hadamard); `ms` ascending and distinct (as [`super::averaging_factors`] gives them). Factors
/// below [`RESIDUE_FROM_M`] share one sweep in index order ([`Natural`]);
/// larger ones are grouped by a base factor they are multiples of and swept in residue order
/// ([`Residue`]). Each factor's sum is a compensated sum of 8-lane partial sums in an order
/// fixed by `ms` and the record length, so results do not depend on the thread count.
pub(super) fn blocked_sums(
    z: &Phase<'_>,
    kind: AllanKind,
    ms: &[usize],
    progress: &dyn Progress,
) -> Vec<f64> {
    debug_assert!(
        ms.windows(2).all(|w| w[0] < w[1]),
        "factors ascending, distinct"
    );
    let n_phase = z.len();
    let mut sums = vec![0.0; ms.len()];
    let mut store = |members: &[usize], values: Vec<f64>| {
        for (t, v) in members.iter().zip(values) {
            sums[*t] = v;
        }
    };
    let (small, mut large): (Vec<usize>, Vec<usize>) =
        (0..ms.len()).partition(|&t| ms[t] < RESIDUE_FROM_M);
    if !small.is_empty() {
        let members = Members::new(kind, n_phase, small.iter().map(|&t| ms[t]));
        store(&small, Natural { z, members }.run(progress));
    }
    while let Some(&first) = large.first() {
        let base = ms[first];
        let (group, rest): (Vec<usize>, Vec<usize>) = large
            .iter()
            .partition(|&&t| ms[t] % base == 0 && ms[t] / base <= RESIDUE_MAX_RATIO);
        let members = Members::new(kind, n_phase, group.iter().map(|&t| ms[t]));
        store(&group, Residue { z, members, base }.run(progress));
        large = rest;
    }
    sums
}

/// Runs `task` on `0..len` cut into pieces of `step`, in parallel, reports the terms each
/// summed, and combines their `members` partial sums in piece order (so the result does not
/// depend on the thread count).
fn in_tasks(
    len: usize,
    step: usize,
    members: usize,
    progress: &dyn Progress,
    task: impl Fn(core::ops::Range<usize>) -> (Vec<Sum>, u64) + Sync,
) -> Vec<f64> {
    let partials: Vec<Vec<Sum>> = (0..len.div_ceil(step))
        .into_par_iter()
        .map(|k| {
            let (sums, done) = task(k * step..((k + 1) * step).min(len));
            progress.advance(done);
            sums
        })
        .collect();
    (0..members)
        .map(|t| {
            let mut s = Sum::default();
            partials.iter().for_each(|p| s.add(p[t].value()));
            s.value()
        })
        .collect()
}

/// How a sweep visits its factors: four octave-spaced Allan factors together, or one.
#[derive(Clone, Copy)]
enum Step {
    Octave4(usize),
    Single(usize),
}

/// The stretches of `z` a sweep reads at one position: `at(off, n)` is
/// `z[start + off .. start + off + n]`.
trait Lagged {
    fn at(&self, off: usize, n: usize) -> &[f64];
}

/// A contiguous copy of `z` from `z[first]` on, read at `start`.
struct Window<'b> {
    buf: &'b [f64],
    first: usize,
    start: usize,
}

impl Lagged for Window<'_> {
    #[inline(always)]
    fn at(&self, off: usize, n: usize) -> &[f64] {
        let s = self.start + off - self.first;
        &self.buf[s..s + n]
    }
}

/// The rows of the residue order: `z[p·b + r₀ ..]` for row `p` in slot `p mod cap`, read at
/// row `q` (offsets are multiples of `b`).
struct Ring<'b> {
    buf: &'b [f64],
    q: usize,
    base: usize,
    cap: usize,
}

impl Lagged for Ring<'_> {
    #[inline(always)]
    fn at(&self, off: usize, n: usize) -> &[f64] {
        let slot = (self.q + off / self.base) % self.cap;
        &self.buf[slot * ROW..slot * ROW + n]
    }
}

/// The factors one sweep handles, with their term counts and the visiting plan.
struct Members {
    kind: AllanKind,
    /// `(m, terms)`, ascending `m`.
    ms: Vec<(usize, usize)>,
    steps: Vec<Step>,
}

impl Members {
    fn new(kind: AllanKind, n_phase: usize, ms: impl Iterator<Item = usize>) -> Self {
        let ms: Vec<(usize, usize)> = ms.map(|m| (m, kind.terms(n_phase, m))).collect();
        let mut steps = Vec::new();
        let mut t = 0;
        while t < ms.len() {
            let quad = kind == AllanKind::Overlapping
                && t + 3 < ms.len()
                && (0..3).all(|k| ms[t + k + 1].0 == 2 * ms[t + k].0);
            steps.push(if quad {
                Step::Octave4(t)
            } else {
                Step::Single(t)
            });
            t += if quad { 4 } else { 1 };
        }
        Self { kind, ms, steps }
    }

    /// Most terms of any member.
    fn most_terms(&self) -> usize {
        self.ms.iter().map(|p| p.1).max().unwrap_or(0)
    }

    /// Largest offset any member reads from its first index (`order·m_max`).
    fn reach(&self) -> usize {
        self.kind.order() as usize * self.ms.last().map_or(0, |p| p.0)
    }

    /// Adds every member's terms `i = start .. start + width` (those it has) to `sums`, reading
    /// `z` through `z`; returns how many terms that was.
    #[inline(always)]
    fn visit<S: Simd, const F: bool>(
        &self,
        simd: S,
        z: &impl Lagged,
        start: usize,
        width: usize,
        sums: &mut [Sum],
    ) -> u64 {
        let order = self.kind.order() as usize;
        let len = |t: usize| self.ms[t].1.saturating_sub(start).min(width);
        let lags = |m: usize, n: usize| -> [&[f64]; 4] {
            core::array::from_fn(|k| if k <= order { z.at(k * m, n) } else { &[] })
        };
        let mut done = 0u64;
        for step in &self.steps {
            match *step {
                Step::Octave4(t) => {
                    // The largest factor has the fewest terms: all four share its count.
                    let (m, common) = (self.ms[t].0, len(t + 3));
                    if common > 0 {
                        let v = [0, 1, 2, 4, 8, 16].map(|k| z.at(k * m, common));
                        let s4 = sq2_octave4::<S, F>(simd, v);
                        for k in 0..4 {
                            sums[t + k].add(s4[k]);
                        }
                    }
                    for k in 0..4 {
                        let n = len(t + k);
                        if n > common {
                            let m = self.ms[t + k].0;
                            let rows: [&[f64]; 4] = core::array::from_fn(|j| {
                                if j <= 2 {
                                    &z.at(j * m, n)[common..]
                                } else {
                                    &[]
                                }
                            });
                            sums[t + k].add(sq_kind::<S, F>(simd, self.kind, rows));
                        }
                        done += n as u64;
                    }
                }
                Step::Single(t) => {
                    let n = len(t);
                    if n > 0 {
                        let rows = lags(self.ms[t].0, n);
                        sums[t].add(sq_kind::<S, F>(simd, self.kind, rows));
                        done += n as u64;
                    }
                }
            }
        }
        done
    }
}

/// The index-order sweep: blocks of [`BLOCK`] indices; within a block every factor reads `z` at
/// offsets `0, m, 2m (, 3m)`, regions that neighbouring factors share. A task takes
/// [`BLOCKS_PER_TASK`] blocks and first rebuilds the stretch of `z` they read (about 1.2 MB,
/// in L2); a factor's sum is the compensated sum of its block sums in index order.
struct Natural<'a> {
    z: &'a Phase<'a>,
    members: Members,
}

impl Natural<'_> {
    fn run(&self, progress: &dyn Progress) -> Vec<f64> {
        let blocks = self.members.most_terms().div_ceil(BLOCK);
        in_tasks(
            blocks,
            BLOCKS_PER_TASK,
            self.members.ms.len(),
            progress,
            |range| vectorized(NaturalTask { sweep: self, range }),
        )
    }

    #[inline(always)]
    fn task<S: Simd, const F: bool>(
        &self,
        simd: S,
        blocks: core::ops::Range<usize>,
    ) -> (Vec<Sum>, u64) {
        // A stored phase is read in place; rate data rebuild the stretch the blocks read.
        let mut rebuilt = Vec::new();
        let (buf, first) = match self.z {
            Phase::Stored(z) => (*z, 0),
            Phase::Rate(_) => {
                let first = blocks.start * BLOCK;
                let end = (blocks.end * BLOCK + self.members.reach()).min(self.z.len());
                rebuilt.resize(end - first, 0.0);
                self.z.fill(first, &mut rebuilt);
                (&rebuilt[..], first)
            }
        };
        let mut sums = vec![Sum::default(); self.members.ms.len()];
        let done = blocks
            .map(|b| {
                let start = b * BLOCK;
                let window = Window { buf, first, start };
                self.members
                    .visit::<S, F>(simd, &window, start, BLOCK, &mut sums)
            })
            .sum();
        (sums, done)
    }
}

/// The residue-order sweep for large factors that are multiples `c·b` of a base `b`: the
/// indices `i = q·b + r` are visited column block by column block (`r` in [`ROW`]-sample
/// blocks of `0..b`), and within one, row by row (`q = 0, 1, …`). The factor `c·b` at row `q`
/// reads rows `q, q + c, q + 2c (, q + 3c)`, all within a ring of the last `order·c_max + 9`
/// rows (about 1 MB, in L2), each rebuilt once (eight at a time): each row of `z` comes from
/// memory once per group instead of once per factor. A factor's sum is the compensated sum of
/// its row sums, column block by column block; tasks are column blocks.
struct Residue<'a> {
    z: &'a Phase<'a>,
    members: Members,
    base: usize,
}

impl Residue<'_> {
    fn run(&self, progress: &dyn Progress) -> Vec<f64> {
        in_tasks(self.base, ROW, self.members.ms.len(), progress, |rows| {
            vectorized(ResidueTask { sweep: self, rows })
        })
    }

    /// The column block `cols` (residues `r`) of every member, row by row.
    #[inline(always)]
    fn task<S: Simd, const F: bool>(
        &self,
        simd: S,
        cols: core::ops::Range<usize>,
    ) -> (Vec<Sum>, u64) {
        let (b, n_phase, width) = (self.base, self.z.len(), cols.len());
        let reach_rows = self.members.reach() / b;
        let most = self.members.most_terms();
        if let Phase::Stored(z) = self.z {
            // Read in place, row by row.
            let mut sums = vec![Sum::default(); self.members.ms.len()];
            let done = (cols.start..most)
                .step_by(b)
                .map(|start| {
                    let window = Window {
                        buf: z,
                        first: 0,
                        start,
                    };
                    self.members
                        .visit::<S, F>(simd, &window, start, width, &mut sums)
                })
                .sum();
            return (sums, done);
        }
        // Rows p with p·b + r₀ inside z.
        let rows_total = (n_phase - cols.start).div_ceil(b);
        // A step reads rows q ..= q + reach_rows; rows are rebuilt 8 at a time, so up to 7 more
        // may be ahead: reach_rows + 8 slots suffice, one spare.
        let cap = (reach_rows + 9).min(rows_total);
        let mut ring = vec![0.0; cap * ROW];
        let mut filled = 0;
        let mut sums = vec![Sum::default(); self.members.ms.len()];
        let mut done = 0;
        let mut q = 0;
        while q * b + cols.start < most {
            let need = (q + reach_rows + 1).min(rows_total);
            while filled < need {
                let batch = (rows_total - filled).min(8);
                self.fill_rows(&mut ring, cap, filled, batch, cols.start, width);
                filled += batch;
            }
            let ring = Ring {
                buf: &ring,
                q,
                base: b,
                cap,
            };
            done += self
                .members
                .visit::<S, F>(simd, &ring, q * b + cols.start, width, &mut sums);
            q += 1;
        }
        (sums, done)
    }

    /// Rebuilds rows `p .. p + count` (at most 8) of the column block starting at `r0` into
    /// their ring slots; eight aligned whole rows side by side.
    #[inline(always)]
    fn fill_rows(
        &self,
        ring: &mut [f64],
        cap: usize,
        p: usize,
        count: usize,
        r0: usize,
        width: usize,
    ) {
        let n_phase = self.z.len();
        let from = |k: usize| (p + k) * self.base + r0;
        let aligned = |k: usize| {
            let f = from(k);
            f % ROW == 0 && f + ROW < n_phase && width == ROW
        };
        if let (8, Phase::Rate(r)) = (count, self.z) {
            if (0..8).all(aligned) {
                let mut slots: Vec<Option<&mut [f64]>> =
                    ring.chunks_exact_mut(ROW).map(Some).collect();
                let out =
                    core::array::from_fn(|k| slots[(p + k) % cap].take().expect("distinct slots"));
                return r.rows8(core::array::from_fn(|k| from(k) / ROW), out);
            }
        }
        for k in 0..count {
            let (f, slot) = (from(k), (p + k) % cap);
            let n = width.min(n_phase.saturating_sub(f));
            self.z.fill(f, &mut ring[slot * ROW..slot * ROW + n]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::progress::NoProgress;
    use rand::{Rng, SeedableRng};
    use std::sync::atomic::{AtomicU8, Ordering};

    /// 0: detect; 1: scalar; 2: AVX2 (V3); 3: AVX-512 (V4).
    static FORCE: AtomicU8 = AtomicU8::new(0);
    /// Held by the tests that compare bits, so that none runs while another forces a width.
    static BITS: std::sync::Mutex<()> = std::sync::Mutex::new(());

    #[cfg(target_arch = "x86_64")]
    pub(super) fn forced<Op: WithSimd>(op: Op) -> Result<Op::Output, Op> {
        use pulp::x86::{V3, V4};
        match FORCE.load(Ordering::SeqCst) {
            1 => Ok(Simd::vectorize(pulp::Scalar::new(), op)),
            2 => Ok(Simd::vectorize(
                V3::try_new().expect("checked by the test"),
                op,
            )),
            3 => Ok(Simd::vectorize(
                V4::try_new().expect("checked by the test"),
                op,
            )),
            _ => Err(op),
        }
    }

    /// A random-walk phase (white rate noise plus a little random-walk rate and a bias).
    fn phase(n: usize) -> Vec<f64> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(952);
        let (mut z, mut drift) = (vec![0.0; n], 0.0);
        for k in 1..n {
            drift += 1e-3 * (rng.random::<f64>() - 0.5);
            z[k] = z[k - 1] + 0.25 + drift + (rng.random::<f64>() - 0.5);
        }
        z
    }

    /// The definition, term by term, with a compensated sum.
    fn reference(z: &[f64], kind: AllanKind, m: usize) -> f64 {
        let mut s = Sum::default();
        for i in 0..kind.terms(z.len(), m) {
            let d = match kind {
                AllanKind::Overlapping => z[i + 2 * m] - 2.0 * z[i + m] + z[i],
                _ => z[i + 3 * m] - 3.0 * z[i + 2 * m] + 3.0 * z[i + m] - z[i],
            };
            s.add(d * d);
        }
        s.value()
    }

    // Small and large factors: octave runs (four-at-once steps), odd factors, residue groups
    // with non-octave multiples (3·8192), a large factor no base divides (10000), partial rows.
    const MS: [usize; 19] = [
        1, 2, 3, 4, 8, 16, 32, 64, 100, 1000, 4096, 8191, 8192, 10000, 16384, 24576, 32768, 65536,
        131072,
    ];

    /// The factors of [`MS`] that have terms in `n_phase` points.
    fn factors(kind: AllanKind, n_phase: usize) -> Vec<usize> {
        MS.iter()
            .copied()
            .filter(|&m| kind.terms(n_phase, m) > 0)
            .collect()
    }

    fn same_bits(a: &[f64], b: &[f64]) -> bool {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
    }

    #[test]
    fn sums_match_the_definition() {
        let z = phase(300_001);
        for kind in [AllanKind::Overlapping, AllanKind::OverlappingHadamard] {
            let ms = factors(kind, z.len());
            let got = blocked_sums(&Phase::Stored(&z), kind, &ms, &NoProgress);
            for (m, g) in ms.iter().zip(&got) {
                let want = reference(&z, kind, *m);
                // Rounding of the differences of ~1e5-sized phases: ~1e-16 relative per term,
                // averaging out; 1e-12 leaves room for the different summation orders.
                assert!(
                    (g / want - 1.0).abs() < 1e-12,
                    "{kind:?} m={m}: {g} vs {want}"
                );
                let alone = blocked_sums(&Phase::Stored(&z), kind, &[*m], &NoProgress)[0];
                assert!(
                    (alone / want - 1.0).abs() < 1e-12,
                    "{kind:?} m={m} alone: {alone}"
                );
            }
        }
    }

    #[test]
    fn rebuilt_phase_is_the_stored_phase() {
        // Rate samples with a large bias; a length that is no multiple of a row.
        let z0 = phase(300_002);
        let y: Vec<f64> = z0.windows(2).map(|w| 1e3 + (w[1] - w[0])).collect();
        let rate = RatePhase::new(&y);
        let mut z = Vec::new();
        Phase::Rate(&rate).materialize(&mut z);
        // Against the definition, a compensated running sum of y − ȳ (ȳ compensated too).
        let mut mean = Sum::default();
        y.iter().for_each(|v| mean.add(*v));
        let mean = mean.value() / y.len() as f64;
        let (mut acc, mut worst) = (Sum::default(), 0.0f64);
        for (j, zj) in z.iter().enumerate() {
            worst = worst.max((zj - acc.value()).abs());
            if j < y.len() {
                acc.add(y[j] - mean);
            }
        }
        // Each 512-sample row total carries the 1e3 bias and is rounded at ~1e-10 (partial sums
        // up to 6e4 in 8 lanes); 586 rows add up like a random walk to a few 1e-9. A wrong
        // start or sum would be off by the samples' size (~1).
        assert!(worst < 1e-8, "rebuilt phase off by {worst}");
        assert_eq!(z.len(), y.len() + 1);
        // Any stretch rebuilt on its own is the stored one, bit for bit.
        for (from, len) in [
            (0, 10),
            (511, 3),
            (512, 8 * ROW),
            (1000, 9000),
            (299_999, 3),
        ] {
            let mut out = vec![0.0; len];
            Phase::Rate(&rate).fill(from, &mut out);
            assert!(same_bits(&out, &z[from..from + len]), "fill {from}");
        }
        // So is every m-th point.
        for m in [1, 3, 64, 511, 512, 1000, 4096, 100_000] {
            let count = (z.len() - 1) / m + 1;
            let rebuilt = Phase::Rate(&rate).every(m, count);
            assert!(
                same_bits(&rebuilt, &Phase::Stored(&z).every(m, count)),
                "every {m}"
            );
        }
        // The modified variance read through cursors over the rebuilt phase: the same sum.
        let rebuilt_phase = Phase::Rate(&rate);
        for m in [1, 100, 5000, 70_000] {
            let n = AllanKind::Modified.terms(z.len(), m);
            let stored = crate::allan::modified_sum(|| &z[..], m, n);
            let rebuilt = crate::allan::modified_sum(|| Cursor::new(&rebuilt_phase), m, n);
            assert_eq!(stored.to_bits(), rebuilt.to_bits(), "modified m={m}");
        }
        let _one_at_a_time = BITS.lock();
        for kind in [AllanKind::Overlapping, AllanKind::OverlappingHadamard] {
            let ms = factors(kind, z.len());
            let rebuilt = blocked_sums(&Phase::Rate(&rate), kind, &ms, &NoProgress);
            let stored = blocked_sums(&Phase::Stored(&z), kind, &ms, &NoProgress);
            assert!(same_bits(&rebuilt, &stored), "{kind:?}");
        }
    }

    #[test]
    fn same_bits_for_any_thread_count() {
        let _one_at_a_time = BITS.lock();
        let z = phase(200_000);
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("pool");
            pool.install(|| {
                blocked_sums(
                    &Phase::Stored(&z),
                    AllanKind::Overlapping,
                    &MS[..18],
                    &NoProgress,
                )
            })
        };
        let one = run(1);
        for threads in [2, 3, 5] {
            let other = run(threads);
            assert!(same_bits(&one, &other), "{threads} threads");
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn same_bits_on_every_vector_width() {
        let _one_at_a_time = BITS.lock();
        use pulp::x86::{V3, V4};
        let z = phase(200_000);
        let run = |isa: u8| {
            FORCE.store(isa, Ordering::SeqCst);
            let out = (
                blocked_sums(
                    &Phase::Stored(&z),
                    AllanKind::Overlapping,
                    &MS[..18],
                    &NoProgress,
                ),
                blocked_sums(
                    &Phase::Stored(&z),
                    AllanKind::OverlappingHadamard,
                    &MS[..15],
                    &NoProgress,
                ),
            );
            FORCE.store(0, Ordering::SeqCst);
            out
        };
        let scalar = run(1);
        if let (Some(_), Some(_)) = (V3::try_new(), V4::try_new()) {
            let (avx2, avx512) = (run(2), run(3));
            assert!(same_bits(&avx2.0, &avx512.0) && same_bits(&avx2.1, &avx512.1));
            // The scalar path rounds `acc + d²` twice where the others fuse it.
            for (s, v) in scalar
                .0
                .iter()
                .chain(&scalar.1)
                .zip(avx2.0.iter().chain(&avx2.1))
            {
                assert!((s / v - 1.0).abs() < 1e-13, "{s} vs {v}");
            }
        } else {
            eprintln!("skipped: this CPU lacks AVX2 or AVX-512");
        }
    }
}
