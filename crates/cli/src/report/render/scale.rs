//! Data to screen: the axis mappings, automatic ranges and the ticks of an axis.

use super::style::TICK_FONT;
use crate::report::plot::{Axis, Scale};
use crate::report::svg::label_width;
use crate::report::ticks::{self, MinorLabels, TickSet};

/// A data → screen mapping along one axis.
#[derive(Clone, Copy, Debug)]
pub(super) struct Map {
    pub(super) lo: f64,
    pub(super) hi: f64,
    pub(super) log: bool,
    pub(super) p0: f64,
    pub(super) p1: f64,
}

impl Map {
    pub(super) fn t(&self, v: f64) -> Option<f64> {
        if !v.is_finite() || (self.log && v <= 0.0) {
            return None;
        }
        let (a, b, v) = if self.log {
            (self.lo.log10(), self.hi.log10(), v.log10())
        } else {
            (self.lo, self.hi, v)
        };
        Some(self.p0 + (v - a) / (b - a) * (self.p1 - self.p0))
    }
    /// Like [`Map::t`], but a non-positive value on a log axis maps beyond the low end (for
    /// error bars and bars that start below a log axis).
    pub(super) fn t_floor(&self, v: f64) -> Option<f64> {
        if self.log && v.is_finite() && v <= 0.0 {
            return Some(self.p0 + (self.p0 - self.p1) * 0.05);
        }
        self.t(v)
    }
    pub(super) fn axis_coord(&self, v: f64) -> f64 {
        if self.log { v.log10() } else { v }
    }
    pub(super) fn value_at_axis_coord(&self, c: f64) -> f64 {
        if self.log { 10f64.powf(c) } else { c }
    }
}

/// A rectangle on screen.
#[derive(Clone, Copy, Debug)]
pub(super) struct Rect {
    pub(super) x0: f64,
    pub(super) y0: f64,
    pub(super) x1: f64,
    pub(super) y1: f64,
}

/// Data extent along one axis, for automatic ranges.
#[derive(Default, Clone, Copy)]
pub(super) struct Extent {
    pub(super) lo: f64,
    pub(super) hi: f64,
    pub(super) any: bool,
}

impl Extent {
    pub(super) fn add(&mut self, v: f64, log: bool) {
        if !v.is_finite() || (log && v <= 0.0) {
            return;
        }
        if self.any {
            self.lo = self.lo.min(v);
            self.hi = self.hi.max(v);
        } else {
            *self = Extent {
                lo: v,
                hi: v,
                any: true,
            };
        }
    }
}

/// The final range of an axis from its settings and the data extent.
pub(super) fn resolve_range(axis: &Axis, ext: Extent, pad: f64) -> (f64, f64) {
    let log = axis.scale == Scale::Log;
    if let Some((lo, hi)) = axis.range {
        return ticks::sanitize_range(lo, hi, log);
    }
    if !ext.any {
        return ticks::sanitize_range(f64::NAN, f64::NAN, log);
    }
    let (mut lo, mut hi) = (ext.lo, ext.hi);
    if let (true, Some(d)) = (log, axis.max_decades) {
        lo = lo.max(hi / 10f64.powf(d));
    }
    if axis.include_zero && !log {
        lo = lo.min(0.0);
        hi = hi.max(0.0);
    }
    let (lo, hi) = ticks::sanitize_range(lo, hi, log);
    if axis.tight {
        return (lo, hi);
    }
    let (plo, phi) = ticks::pad_range(lo, hi, pad, log);
    // Padding must not push a zero-based range below zero.
    let plo = if axis.include_zero && !log && lo >= 0.0 {
        lo
    } else {
        plo
    };
    let phi = if axis.include_zero && !log && hi <= 0.0 {
        hi
    } else {
        phi
    };
    (plo, phi)
}

/// Ticks for an axis of `len_px`, thinned until the labels do not overlap. `horizontal`
/// says whether labels sit side by side (x axis) or stacked (y axis).
pub(super) fn axis_ticks(axis: &Axis, lo: f64, hi: f64, len_px: f64, horizontal: bool) -> TickSet {
    let spacing = if horizontal { 85.0 } else { 42.0 };
    let fits = |t: &TickSet| {
        let map = Map {
            lo,
            hi,
            log: axis.scale == Scale::Log,
            p0: 0.0,
            p1: len_px,
        };
        let mut last: Option<(f64, f64)> = None;
        for tk in &t.ticks {
            let (Some(l), Some(p)) = (&tk.label, map.t(tk.value)) else {
                continue;
            };
            let half = if horizontal {
                label_width(l, TICK_FONT) / 2.0
            } else {
                TICK_FONT * 0.6
            };
            if let Some((lp, lh)) = last
                && p - half < lp + lh + 6.0
            {
                return false;
            }
            last = Some((p, half));
        }
        true
    };
    match axis.scale {
        Scale::Linear => {
            let min_target = if horizontal { 3 } else { 4 };
            let mut target = ((len_px / spacing).round() as usize).clamp(min_target, 10);
            loop {
                let t = ticks::linear_ticks(lo, hi, target, axis.angles);
                if target <= 2 || fits(&t) {
                    return t;
                }
                target -= 1;
            }
        }
        Scale::Log => {
            // Label 2 and 5 (or every minor tick) when a decade is long enough on screen.
            let decades = (hi / lo).log10().max(1e-9);
            let px_per_decade = len_px / decades;
            let gap_needed = if horizontal { 60.0 } else { 32.0 };
            let minor = if px_per_decade * (10f64 / 9.0).log10() >= gap_needed * 1.4 {
                MinorLabels::All
            } else if px_per_decade * 2f64.log10() >= gap_needed {
                MinorLabels::TwoFive
            } else {
                MinorLabels::None
            };
            let mut t = ticks::log_ticks(lo, hi, minor);
            if fits(&t) {
                return t;
            }
            for tk in t.ticks.iter_mut().filter(|t| !t.major) {
                tk.label = None;
            }
            let labelled: Vec<usize> = (0..t.ticks.len())
                .filter(|&i| t.ticks[i].label.is_some())
                .collect();
            if labelled.len() < 2 {
                // A log axis narrower than a decade: label its ends.
                let mut t = ticks::log_ticks(lo, hi, MinorLabels::All);
                let n = t.ticks.len();
                for (i, tk) in t.ticks.iter_mut().enumerate() {
                    if i != 0 && i + 1 != n {
                        tk.label = None;
                    }
                }
                return t;
            }
            let mut every = 1;
            while !fits(&t) && every < 64 {
                every *= 2;
                for (j, &i) in labelled.iter().enumerate() {
                    if j % every != 0 {
                        t.ticks[i].label = None;
                    }
                }
            }
            t
        }
    }
}
