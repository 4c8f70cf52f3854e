//! The tests of the `gyroaid` command: end to end through the real binary (assert_cmd), the
//! reader and writers through the library, and the docs' examples. One module per feature in
//! one test binary (one link instead of one per file); shared helpers come from
//! `gyroaid-testkit`.

mod analysis; // `noise`, `response`, `delay` against closed forms and R avar
mod array; // `calibrate`, `array-eval` and the example platform files on real arrays
mod bad_input; // the bad-input corpus and usage errors through the binary
#[cfg(feature = "columnar")]
mod columnar; // issue 18: Parquet, Feather and .npy logs in and out, read back equal to the CSV
mod commands; // `simulate` → `filter` → `tune` → `reproduce` on the default platform
mod docs; // the docs: every module named, nothing outside the repository, examples valid and run
mod fleet; // issue 18 item 4: several logs, folders and globs; the summary against the single runs
mod flight_inputs; // issue 15: gzip and piped flight logs, standard input sniffed, bare array names
mod flight_logs; // issue 15: ULog and blackbox logs through the commands, against their CSV exports
mod hostile; // issue 17: outputs that destroy nothing, no panics, bounded messages
mod io_corpus; // the reader on the bad- and good-input corpus
mod io_float; // correctly rounded number decoding
mod io_real_data; // the reader on the real recordings
mod io_roundtrip; // CSV written and read back; failed transactions leave nothing
mod noise_references;
mod notch_filters; // issue 15: rpm and dyn-notch specs with --motor-column, skip counts in the summaries // `noise --data phase|frequency` against Stable32 and allantools
mod optimal; // issue 13's targets for the model filter and smoother through filter, stabilize, response
mod optimal_tools; // issue 13: `identify`, `tune` for the model filter, `optimal-model`
mod report_render; // the report in headless Chromium
mod report_svg; // the report's SVG and HTML without a browser
mod report_views; // heat maps, the log colour bar, the filter report's spectrograms, throttle maps and delays
mod streaming; // issue 18 item 1: `filter` and `simulate` in blocks give the in-memory files
