//! The time base of a log: time stamps checked and repaired, or a stated sample rate.
//!
//! A log's time comes from a time column (`t[s]`, `timestamp[us]`, ...) or from `--rate`.
//! Stamps are checked in one pass, in this order of severity:
//!
//! 1. **Non-finite or decreasing stamps** are always an error (nothing sensible can be made of
//!    them).
//! 2. **Repeated stamps** (step = 0): when the whole row repeats the previous one in every
//!    column that was read, it is a *duplicated row* and [`DuplicatePolicy::Drop`] drops it (the
//!    x-io NGIMU logs have hundreds); a repeated stamp with other values is an error.
//! 3. The **nominal step** T is `1/rate` when a rate is given, otherwise the median of the
//!    positive steps (of at most 100 000 evenly spread steps, which is exact for every log we
//!    have and bounds the cost). The sample rate reported is `1/mean` of the regular steps (or
//!    the given rate), which is less noisy than the median when the clock jitters.
//! 4. A step longer than 1.5 T is a **gap** of `round(step/T) − 1` missing samples:
//!    [`GapPolicy::Refuse`] stops with an error naming the line, [`GapPolicy::Fill`] inserts
//!    that many rows of NaN with evenly spaced stamps, [`GapPolicy::Keep`] leaves them.
//! 5. A step in (0, 1.5 T] that differs from T by more than the tolerance (relative, default
//!    10 %) is **irregular**: refused, or accepted and counted ([`IrregularPolicy`]).
//!
//! Everything found is counted in a [`TimeReport`], which the commands put in their results.

use serde::Serialize;

/// What to do with duplicated rows (same stamp, same values).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "snake_case")]
pub enum DuplicatePolicy {
    /// Drop them and count them in the report.
    #[default]
    Drop,
    /// Stop with an error at the first one.
    Refuse,
}

/// What to do with gaps (steps longer than 1.5 × the nominal step).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "snake_case")]
pub enum GapPolicy {
    /// Stop with an error at the first gap.
    #[default]
    Refuse,
    /// Insert the missing samples as NaN rows with evenly spaced stamps.
    Fill,
    /// Keep the stamps as they are (the data are then not uniformly sampled).
    Keep,
}

/// What to do with steps that differ from the nominal step by more than the tolerance.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "snake_case")]
pub enum IrregularPolicy {
    /// Stop with an error at the first irregular step.
    #[default]
    Refuse,
    /// Accept them; the report counts them and gives the largest deviation.
    Accept,
}

/// How the time stamps are checked and repaired.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TimePolicy {
    /// Duplicated rows.
    pub duplicates: DuplicatePolicy,
    /// Gaps.
    pub gaps: GapPolicy,
    /// Irregular steps.
    pub irregular: IrregularPolicy,
    /// Largest accepted |step/T − 1| for a regular step (0.1 = 10 %).
    pub rate_tolerance: f64,
}

impl Default for TimePolicy {
    fn default() -> Self {
        TimePolicy {
            duplicates: DuplicatePolicy::Drop,
            gaps: GapPolicy::Refuse,
            irregular: IrregularPolicy::Refuse,
            rate_tolerance: 0.1,
        }
    }
}

/// Largest step, as a multiple of the nominal step, that is not a gap.
pub const GAP_THRESHOLD: f64 = 1.5;

/// How many examples of each defect the report lists (counts are always complete).
pub const REPORT_EXAMPLES: usize = 10;

/// Samples used for the median step.
const MEDIAN_SAMPLE: usize = 100_000;

/// One gap, as listed in the report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GapInfo {
    /// Line of the first row after the gap (1-based).
    pub line: u64,
    /// Time before the gap, s.
    pub previous_s: f64,
    /// The step, s.
    pub dt_s: f64,
    /// Samples missing.
    pub missing: u64,
}

/// What the time check found and what it did. Keys carry their units (for `--json`).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct TimeReport {
    /// Where the time came from: the time column's header, or `"rate"`.
    pub source: String,
    /// The sample rate used, Hz: the given rate, or 1/mean of the regular steps.
    pub sample_rate_hz: f64,
    /// The nominal step used to classify steps, s.
    pub nominal_dt_s: f64,
    /// Data rows read from the file.
    pub rows_read: usize,
    /// Rows in the table after dropping duplicates and filling gaps.
    pub rows_out: usize,
    /// Duplicated rows found (and dropped, unless refused).
    pub duplicates: usize,
    /// Line of the first duplicated row.
    pub first_duplicate_line: Option<u64>,
    /// Gaps found.
    pub gaps: usize,
    /// Samples missing in all gaps.
    pub missing_samples: u64,
    /// NaN samples inserted ([`GapPolicy::Fill`]).
    pub filled_samples: u64,
    /// The longest step, s.
    pub max_dt_s: f64,
    /// The first gaps (at most [`REPORT_EXAMPLES`]).
    pub first_gaps: Vec<GapInfo>,
    /// Irregular steps found.
    pub irregular_steps: usize,
    /// Line of the first irregular step.
    pub first_irregular_line: Option<u64>,
    /// Largest |step/T − 1| among the steps that are not gaps.
    pub max_step_deviation: f64,
    /// Records of a flight-controller log (blackbox frames, ULog messages) that were corrupt
    /// and skipped (always 0 for CSV).
    pub corrupt_records: usize,
    /// Blackbox frames that decoded but were dropped (predicted from a lost frame, or with
    /// an implausible time).
    pub rejected_frames: usize,
    /// What the flight-log reader skipped, in words, when anything was.
    pub damage: Option<String>,
}

impl TimeReport {
    /// Whether any defect was found.
    pub fn has_defects(&self) -> bool {
        self.duplicates > 0 || self.gaps > 0 || self.irregular_steps > 0 || self.damage.is_some()
    }

    /// A one-line summary for humans ("3 duplicated rows dropped; 2 gaps (5 missing samples)
    /// filled with NaN"), empty when there was nothing to report.
    pub fn summary(&self, policy: &TimePolicy) -> String {
        let mut parts = Vec::new();
        if self.duplicates > 0 {
            parts.push(format!("{} duplicated rows dropped", self.duplicates));
        }
        if self.gaps > 0 {
            let what = match policy.gaps {
                GapPolicy::Fill => "filled with NaN",
                _ => "kept",
            };
            parts.push(format!(
                "{} gaps ({} missing samples, longest step {:.6} s) {what}",
                self.gaps, self.missing_samples, self.max_dt_s
            ));
        }
        if self.irregular_steps > 0 {
            parts.push(format!(
                "{} irregular steps (up to {:.1}% off the nominal step)",
                self.irregular_steps,
                100.0 * self.max_step_deviation
            ));
        }
        if let Some(damage) = &self.damage {
            parts.push(damage.clone());
        }
        parts.join("; ")
    }
}

/// A defect that the policy refuses, with the row (0-based, as read) where it is.
#[derive(Clone, Debug, PartialEq)]
pub enum TimeDefect {
    /// A NaN or infinite stamp.
    NonFinite {
        /// Row index.
        row: usize,
    },
    /// A stamp smaller than the previous one.
    Decreasing {
        /// Row index.
        row: usize,
        /// Previous stamp, s.
        previous_s: f64,
        /// This stamp, s.
        time_s: f64,
    },
    /// A repeated stamp: refused by the policy, or with different values.
    DuplicateStamp {
        /// Row index.
        row: usize,
        /// The stamp, s.
        time_s: f64,
        /// Whether the row's values equal the previous row's.
        same_values: bool,
    },
    /// A gap, refused by the policy.
    Gap {
        /// Row index of the row after the gap.
        row: usize,
        /// Stamp before the gap, s.
        previous_s: f64,
        /// The step, s.
        dt_s: f64,
        /// The nominal step, s.
        nominal_dt_s: f64,
        /// Samples missing in this gap.
        missing: u64,
        /// Gaps in the whole log.
        count: usize,
    },
    /// An irregular step, refused by the policy.
    Irregular {
        /// Row index of the row after the step.
        row: usize,
        /// The step, s.
        dt_s: f64,
        /// The nominal step, s.
        nominal_dt_s: f64,
        /// Irregular steps in the whole log.
        count: usize,
    },
    /// Fewer than two distinct stamps: no step to learn a rate from.
    TooShort,
}

/// A defect the policy refuses, with the 1-based line (or sample number) of its row, taken
/// when the row was seen (a streamed read no longer has the row when it reports the defect).
#[derive(Clone, Debug, PartialEq)]
pub struct Refused {
    /// The defect.
    pub defect: TimeDefect,
    /// `line_of_row` of its row (0 for [`TimeDefect::TooShort`]).
    pub line: u64,
}

/// The checks and repairs of the module docs, run over the rows in buffers, one after the
/// other, so that a log need not be in memory to be checked: [`TimeCheck::check_rows`] (pass
/// 1: finite, non-decreasing, duplicates), [`TimeCheck::fix_nominal`] once (the nominal step:
/// the median of the first buffer's steps when no rate is given), [`TimeCheck::repair`] per
/// buffer (pass 2: gaps and irregular steps counted; pass 3: duplicates dropped, gaps
/// filled), [`TimeCheck::finish`] at the end (the refusals, which wait for the end so that
/// their counts cover the whole log). [`regularize`] is the whole log as one buffer.
///
/// Every step sees the last row of the previous buffer, so a duplicate, a gap or an irregular
/// step across a buffer boundary is found as inside one.
#[derive(Clone, Debug)]
pub struct TimeCheck {
    rate_hz: Option<f64>,
    policy: TimePolicy,
    report: TimeReport,
    /// The stamp and values of the last row of the previous buffer.
    last: Option<(f64, Vec<f64>)>,
    nominal_dt_s: Option<f64>,
    positive_steps: usize,
    regular_sum_s: f64,
    regular_count: usize,
    first_gap: Option<Refused>,
    first_irregular: Option<Refused>,
}

impl TimeCheck {
    /// A check against `rate_hz` (the nominal step `1/rate`) or, without it, the median step.
    pub fn new(rate_hz: Option<f64>, policy: &TimePolicy) -> Self {
        TimeCheck {
            rate_hz,
            policy: *policy,
            report: TimeReport::default(),
            last: None,
            nominal_dt_s: rate_hz.map(|r| 1.0 / r),
            positive_steps: 0,
            regular_sum_s: 0.0,
            regular_count: 0,
            first_gap: None,
            first_irregular: None,
        }
    }

    /// Rows of all earlier buffers (the index of this buffer's first row in the log).
    fn rows_before(&self) -> usize {
        self.report.rows_read
    }

    /// Pass 1 over rows `from..` of a buffer: finite, non-decreasing stamps; repeated
    /// stamps are duplicated rows (dropped by [`TimeCheck::repair`]) or errors. `columns`
    /// are the other columns read, same length as `times_s`; `line_of_row` takes a row
    /// index of the log. Rows before `from` must have been checked by an earlier call on the
    /// same buffer.
    pub fn check_rows(
        &mut self,
        times_s: &[f64],
        columns: &[Vec<f64>],
        from: usize,
        line_of_row: &dyn Fn(usize) -> u64,
    ) -> Result<(), Refused> {
        let base = self.rows_before();
        let refuse = |defect: TimeDefect, i: usize| Refused {
            defect,
            line: line_of_row(base + i),
        };
        for i in from..times_s.len() {
            let t = times_s[i];
            if !t.is_finite() {
                return Err(refuse(TimeDefect::NonFinite { row: base + i }, i));
            }
            let previous_s = if i > 0 {
                times_s[i - 1]
            } else if let Some((t, _)) = &self.last {
                *t
            } else {
                continue;
            };
            if t < previous_s {
                let defect = TimeDefect::Decreasing {
                    row: base + i,
                    previous_s,
                    time_s: t,
                };
                return Err(refuse(defect, i));
            }
            if t == previous_s {
                let same =
                    |now: f64, before: f64| now.to_bits() == before.to_bits() || now == before;
                let same_values = if i > 0 {
                    columns.iter().all(|c| same(c[i], c[i - 1]))
                } else {
                    let before = &self.last.as_ref().expect("a previous row").1;
                    columns.iter().zip(before).all(|(c, &b)| same(c[0], b))
                };
                if !same_values || self.policy.duplicates == DuplicatePolicy::Refuse {
                    let defect = TimeDefect::DuplicateStamp {
                        row: base + i,
                        time_s: t,
                        same_values,
                    };
                    return Err(refuse(defect, i));
                }
                self.report.duplicates += 1;
                if self.report.first_duplicate_line.is_none() {
                    self.report.first_duplicate_line = Some(line_of_row(base + i));
                }
            } else {
                self.positive_steps += 1;
            }
        }
        Ok(())
    }

    /// Whether the nominal step is known (given, or fixed by [`TimeCheck::fix_nominal`]).
    pub fn has_nominal(&self) -> bool {
        self.nominal_dt_s.is_some()
    }

    /// Positive steps seen by [`TimeCheck::check_rows`] so far.
    pub fn positive_steps(&self) -> usize {
        self.positive_steps
    }

    /// Fixes the nominal step, when no rate was given, as the median of (at most 100 000
    /// evenly spread) positive steps of this first buffer, checked by
    /// [`TimeCheck::check_rows`]; [`TimeDefect::TooShort`] when it has none.
    pub fn fix_nominal(&mut self, times_s: &[f64]) -> Result<(), Refused> {
        if self.nominal_dt_s.is_some() {
            return Ok(());
        }
        let steps = || (1..times_s.len()).filter(|&i| times_s[i] > times_s[i - 1]);
        let positive = steps().count();
        if positive == 0 {
            return Err(Refused {
                defect: TimeDefect::TooShort,
                line: 0,
            });
        }
        let stride = positive.div_ceil(MEDIAN_SAMPLE);
        let mut sample: Vec<f64> = steps()
            .step_by(stride)
            .map(|i| times_s[i] - times_s[i - 1])
            .collect();
        let mid = sample.len() / 2;
        let (_, median, _) = sample.select_nth_unstable_by(mid, f64::total_cmp);
        self.nominal_dt_s = Some(*median);
        Ok(())
    }

    /// The sample rate so far: the given rate, or 1/mean of the regular steps repaired so
    /// far (after [`TimeCheck::finish`], of the whole log).
    pub fn sample_rate_hz(&self) -> Option<f64> {
        let nominal = self.nominal_dt_s?;
        Some(match self.rate_hz {
            Some(rate) => rate,
            None if self.regular_count > 0 => self.regular_count as f64 / self.regular_sum_s,
            None => 1.0 / nominal,
        })
    }

    /// The report so far.
    pub fn report(&self) -> &TimeReport {
        &self.report
    }

    /// Passes 2 and 3 over a buffer checked by [`TimeCheck::check_rows`], after
    /// [`TimeCheck::fix_nominal`]: counts gaps and irregular steps (a refused one is kept for
    /// [`TimeCheck::finish`]), drops duplicated rows and fills gaps in `times_s` and `columns`.
    pub fn repair(
        &mut self,
        times_s: &mut Vec<f64>,
        columns: &mut [Vec<f64>],
        line_of_row: &dyn Fn(usize) -> u64,
    ) {
        let nominal_dt_s = self.nominal_dt_s.expect("the nominal step is fixed first");
        self.report.nominal_dt_s = nominal_dt_s;
        let n = times_s.len();
        let base = self.rows_before();
        let last_s = self.last.as_ref().map(|(t, _)| *t);
        let previous =
            |times_s: &[f64], i: usize| if i > 0 { Some(times_s[i - 1]) } else { last_s };
        let missing_of = |ratio: f64| ((ratio.round() as u64).max(2)) - 1;
        let mut dropped = false;
        let mut filled = false;
        for i in 0..n {
            let Some(previous_s) = previous(times_s, i) else {
                continue;
            };
            let dt_s = times_s[i] - previous_s;
            if dt_s == 0.0 {
                dropped = true;
                continue;
            }
            let ratio = dt_s / nominal_dt_s;
            self.report.max_dt_s = self.report.max_dt_s.max(dt_s);
            if ratio > GAP_THRESHOLD {
                let missing = missing_of(ratio);
                self.report.gaps += 1;
                self.report.missing_samples += missing;
                filled = true;
                if self.report.first_gaps.len() < REPORT_EXAMPLES {
                    self.report.first_gaps.push(GapInfo {
                        line: line_of_row(base + i),
                        previous_s,
                        dt_s,
                        missing,
                    });
                }
                if self.first_gap.is_none() {
                    self.first_gap = Some(Refused {
                        defect: TimeDefect::Gap {
                            row: base + i,
                            previous_s,
                            dt_s,
                            nominal_dt_s,
                            missing,
                            count: 0,
                        },
                        line: line_of_row(base + i),
                    });
                }
                continue;
            }
            let deviation = (ratio - 1.0).abs();
            self.report.max_step_deviation = self.report.max_step_deviation.max(deviation);
            if deviation > self.policy.rate_tolerance {
                self.report.irregular_steps += 1;
                if self.first_irregular.is_none() {
                    self.report.first_irregular_line = Some(line_of_row(base + i));
                    self.first_irregular = Some(Refused {
                        defect: TimeDefect::Irregular {
                            row: base + i,
                            dt_s,
                            nominal_dt_s,
                            count: 0,
                        },
                        line: line_of_row(base + i),
                    });
                }
            } else {
                self.regular_sum_s += dt_s;
                self.regular_count += 1;
            }
        }
        if let Some(&t) = times_s.last() {
            self.last = Some((t, columns.iter().map(|c| c[n - 1]).collect()));
        }
        self.report.rows_read += n;

        // Pass 3: rebuild only when something changes.
        let fill = filled && self.policy.gaps == GapPolicy::Fill;
        if dropped || fill {
            let mut new_times = Vec::with_capacity(n);
            let mut new_columns: Vec<Vec<f64>> =
                columns.iter().map(|_| Vec::with_capacity(n)).collect();
            for i in 0..n {
                if let Some(previous_s) = previous(times_s, i) {
                    let dt_s = times_s[i] - previous_s;
                    if dt_s == 0.0 {
                        continue;
                    }
                    let ratio = dt_s / nominal_dt_s;
                    if fill && ratio > GAP_THRESHOLD {
                        let missing = missing_of(ratio);
                        let step_s = dt_s / (missing + 1) as f64;
                        for k in 1..=missing {
                            new_times.push(previous_s + step_s * k as f64);
                            for c in new_columns.iter_mut() {
                                c.push(f64::NAN);
                            }
                        }
                        self.report.filled_samples += missing;
                    }
                }
                new_times.push(times_s[i]);
                for (new, old) in new_columns.iter_mut().zip(columns.iter()) {
                    new.push(old[i]);
                }
            }
            *times_s = new_times;
            for (old, new) in columns.iter_mut().zip(new_columns) {
                *old = new;
            }
        }
        self.report.rows_out += times_s.len();
    }

    /// Ends the check: the final report (the sample rate of the whole log), or the defect
    /// the policy refuses (a gap before an irregular step; their counts cover the log).
    pub fn finish(mut self) -> Result<TimeReport, Refused> {
        if self.positive_steps == 0 {
            return Err(Refused {
                defect: TimeDefect::TooShort,
                line: 0,
            });
        }
        self.report.sample_rate_hz = self.sample_rate_hz().expect("the nominal step is fixed");
        if self.policy.gaps == GapPolicy::Refuse
            && let Some(mut refused) = self.first_gap.take()
        {
            if let TimeDefect::Gap { count, .. } = &mut refused.defect {
                *count = self.report.gaps;
            }
            return Err(refused);
        }
        if self.policy.irregular == IrregularPolicy::Refuse
            && let Some(mut refused) = self.first_irregular.take()
        {
            if let TimeDefect::Irregular { count, .. } = &mut refused.defect {
                *count = self.report.irregular_steps;
            }
            return Err(refused);
        }
        Ok(self.report)
    }

    /// Whether [`TimeCheck::finish`] will refuse the log whatever the rows still to come (a
    /// refused gap or irregular step was seen): a streamed read stops handing rows out.
    pub fn will_refuse(&self) -> bool {
        (self.policy.gaps == GapPolicy::Refuse && self.first_gap.is_some())
            || (self.policy.irregular == IrregularPolicy::Refuse && self.first_irregular.is_some())
    }
}

/// Checks and repairs time stamps and the columns read with them, per the module docs: the
/// whole log as one buffer of a [`TimeCheck`].
///
/// `times_s` are the stamps in seconds; `columns` the other columns read (same length), whose
/// rows are dropped or filled together with the stamps. `line_of_row` maps a row index to its
/// 1-based line in the file, for the report. Returns the new stamps and the report.
pub fn regularize(
    mut times_s: Vec<f64>,
    columns: &mut [Vec<f64>],
    rate_hz: Option<f64>,
    policy: &TimePolicy,
    line_of_row: &dyn Fn(usize) -> u64,
) -> Result<(Vec<f64>, TimeReport), TimeDefect> {
    let mut check = TimeCheck::new(rate_hz, policy);
    let defect = |r: Refused| r.defect;
    check
        .check_rows(&times_s, columns, 0, line_of_row)
        .map_err(defect)?;
    check.fix_nominal(&times_s).map_err(defect)?;
    check.repair(&mut times_s, columns, line_of_row);
    let report = check.finish().map_err(defect)?;
    Ok((times_s, report))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(row: usize) -> u64 {
        row as u64 + 2
    }

    fn keep_all() -> TimePolicy {
        TimePolicy {
            gaps: GapPolicy::Keep,
            irregular: IrregularPolicy::Accept,
            ..TimePolicy::default()
        }
    }

    #[test]
    fn regular_stamps_pass_unchanged_with_the_exact_rate() {
        let t: Vec<f64> = (0..1000).map(|i| i as f64 * 0.004).collect();
        let mut cols = vec![(0..1000).map(|i| i as f64).collect::<Vec<_>>()];
        let (out, report) =
            regularize(t.clone(), &mut cols, None, &TimePolicy::default(), &line).unwrap();
        assert_eq!(out, t);
        assert!(!report.has_defects());
        // Mean of the steps of a 250 Hz grid; the stamps carry rounding of ~1e-16 s.
        assert!(
            (report.sample_rate_hz - 250.0).abs() < 1e-9,
            "{}",
            report.sample_rate_hz
        );
        assert_eq!(report.rows_out, 1000);
    }

    #[test]
    fn duplicated_rows_are_dropped_and_counted() {
        let t = vec![0.0, 0.01, 0.01, 0.02, 0.03, 0.03, 0.03, 0.04];
        let v = vec![1.0, 2.0, 2.0, 3.0, 4.0, 4.0, 4.0, 5.0];
        let mut cols = vec![v];
        let (out, report) = regularize(t, &mut cols, None, &keep_all(), &line).unwrap();
        assert_eq!(out, vec![0.0, 0.01, 0.02, 0.03, 0.04]);
        assert_eq!(cols[0], vec![1.0, 2.0, 3.0, 4.0, 5.0]);
        assert_eq!(report.duplicates, 3);
        assert_eq!(report.first_duplicate_line, Some(line(2)));
    }

    #[test]
    fn repeated_stamp_with_other_values_is_an_error() {
        let mut cols = vec![vec![1.0, 2.0, 9.0, 3.0]];
        let err = regularize(
            vec![0.0, 1.0, 1.0, 2.0],
            &mut cols,
            None,
            &keep_all(),
            &line,
        );
        assert_eq!(
            err.unwrap_err(),
            TimeDefect::DuplicateStamp {
                row: 2,
                time_s: 1.0,
                same_values: false
            }
        );
    }

    #[test]
    fn decreasing_and_non_finite_stamps_are_errors() {
        let err = regularize(vec![0.0, 1.0, 0.5], &mut [], None, &keep_all(), &line);
        assert!(matches!(err, Err(TimeDefect::Decreasing { row: 2, .. })));
        let err = regularize(vec![0.0, f64::NAN], &mut [], None, &keep_all(), &line);
        assert_eq!(err.unwrap_err(), TimeDefect::NonFinite { row: 1 });
        let err = regularize(
            vec![3.0, 3.0],
            &mut [vec![1.0, 1.0]],
            None,
            &keep_all(),
            &line,
        );
        assert_eq!(err.unwrap_err(), TimeDefect::TooShort);
    }

    #[test]
    fn gaps_are_refused_kept_or_filled() {
        // 100 Hz with samples 3, 4 (one gap of 2) and 8 (gap of 1) missing.
        let rows: Vec<usize> = (0..12).filter(|i| ![3, 4, 8].contains(i)).collect();
        let t: Vec<f64> = rows.iter().map(|&i| i as f64 * 0.01).collect();
        let v: Vec<f64> = rows.iter().map(|&i| i as f64).collect();

        let err = regularize(
            t.clone(),
            &mut [v.clone()],
            None,
            &TimePolicy::default(),
            &line,
        );
        match err.unwrap_err() {
            TimeDefect::Gap {
                row,
                missing,
                count,
                ..
            } => assert_eq!((row, missing, count), (3, 2, 2)),
            other => panic!("{other:?}"),
        }

        let (_, report) =
            regularize(t.clone(), &mut [v.clone()], None, &keep_all(), &line).unwrap();
        assert_eq!((report.gaps, report.missing_samples), (2, 3));
        assert_eq!(report.first_gaps[0].line, line(3));

        let policy = TimePolicy {
            gaps: GapPolicy::Fill,
            ..TimePolicy::default()
        };
        let mut cols = vec![v];
        let (out, report) = regularize(t, &mut cols, None, &policy, &line).unwrap();
        assert_eq!(report.filled_samples, 3);
        assert_eq!(out.len(), 12);
        for (i, (&t, &v)) in out.iter().zip(&cols[0]).enumerate() {
            assert!((t - i as f64 * 0.01).abs() < 1e-15, "{i}: {t}");
            if [3, 4, 8].contains(&i) {
                assert!(v.is_nan());
            } else {
                assert_eq!(v, i as f64);
            }
        }
    }

    #[test]
    fn irregular_steps_follow_the_tolerance() {
        // Steps of 10 ms with one of 8 ms (20 % short) and one of 10.5 ms (5 %).
        let steps = [0.01, 0.01, 0.008, 0.01, 0.0105, 0.01, 0.01];
        let mut t = vec![0.0];
        for s in steps {
            t.push(t.last().unwrap() + s);
        }
        let err = regularize(
            t.clone(),
            &mut [],
            Some(100.0),
            &TimePolicy::default(),
            &line,
        );
        assert!(
            matches!(
                err,
                Err(TimeDefect::Irregular {
                    row: 3,
                    count: 1,
                    ..
                })
            ),
            "{err:?}"
        );
        let (_, report) = regularize(t, &mut [], Some(100.0), &keep_all(), &line).unwrap();
        assert_eq!(report.irregular_steps, 1);
        assert!((report.max_step_deviation - 0.2).abs() < 1e-9);
        assert_eq!(report.sample_rate_hz, 100.0);
    }
}
