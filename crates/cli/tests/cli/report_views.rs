//! The report's heat maps (issue 15's views): the cells' colours and places against the values
//! they show, the log colour bar's ticks and unit, display merging by the mean, the spectrogram
//! figure against the analysis numbers (which `crates/analysis/tests/analysis/filter_views.rs`
//! checks against scipy), and `filter --report --throttle-column` end to end.

use gyroaid::report::{Axis, Figure, HeatMap};
use gyroaid_analysis::progress::NoProgress;
use gyroaid_analysis::views::{SpectrogramConfig, spectrogram};
use gyroaid_testkit::cmd::gyroaid;
use gyroaid_testkit::golden::{float, floats, json};

/// A drawn cell: x, y, width, height (px) and fill.
#[derive(Debug)]
struct Cell {
    x: f64,
    y: f64,
    w: f64,
    h: f64,
    fill: String,
}

/// The cells of the first heat map of `svg` (`M x y h w v h h -w z` runs per colour).
fn cells(svg: &str) -> Vec<Cell> {
    let start = svg.find("<g class=\"heat\"").expect("a heat group");
    let body = &svg[start..start + svg[start..].find("</g>").unwrap()];
    let mut out = Vec::new();
    for part in body.split("<path fill=\"").skip(1) {
        let fill = part[..7].to_string();
        let d = &part[part.find("d=\"").unwrap() + 3..];
        let d = &d[..d.find('"').unwrap()];
        for sub in d.split('M').filter(|s| !s.is_empty()) {
            let nums: Vec<f64> = sub
                .split(['h', 'v', ' ', 'z'])
                .filter(|s| !s.is_empty())
                .map(|s| s.parse().unwrap())
                .collect();
            assert_eq!(nums.len(), 5, "{sub}");
            assert_eq!(nums[2], -nums[4], "{sub}");
            out.push(Cell {
                x: nums[0],
                y: nums[1],
                w: nums[2],
                h: nums[3],
                fill: fill.clone(),
            });
        }
    }
    out
}

/// The plot frame: x, y, width, height of the first frame rect.
fn frame(svg: &str) -> (f64, f64, f64, f64) {
    let i = svg.find("fill=\"none\" stroke=\"#8a8a8a\"").unwrap();
    let start = svg[..i].rfind("<rect").unwrap();
    let attr = |name: &str| -> f64 {
        let s = &svg[start..i];
        let k = s.find(&format!(" {name}=\"")).unwrap() + name.len() + 3;
        s[k..k + s[k..].find('"').unwrap()].parse().unwrap()
    };
    (attr("x"), attr("y"), attr("width"), attr("height"))
}

/// Checks that every finite cell of `h` is drawn once, at its place, in its colour, on a
/// figure whose axes are fitted to the edges (the grid must be small enough not to merge).
fn assert_cells_show(h: &HeatMap, svg: &str, x_edges: &[f64], y_edges: &[f64]) {
    let (fx, fy, fw, fh) = frame(svg);
    let (x0, x1) = (x_edges[0], *x_edges.last().unwrap());
    let (y0, y1) = (y_edges[0], *y_edges.last().unwrap());
    let px = |x: f64| fx + (x - x0) / (x1 - x0) * fw;
    let py = |y: f64| fy + fh - (y - y0) / (y1 - y0) * fh;
    let range = h.color_range();
    let mut drawn = vec![false; h.n_x() * h.n_y()];
    for c in cells(svg) {
        // The row: its top edge; the columns: every cell the run spans.
        let j = (0..h.n_y())
            .find(|&j| (py(y_edges[j + 1]) - c.y).abs() < 0.02)
            .unwrap_or_else(|| panic!("no row at y {}", c.y));
        assert!(
            (py(y_edges[j]) - py(y_edges[j + 1]) - c.h).abs() < 0.02,
            "{c:?}"
        );
        let first = (0..h.n_x())
            .find(|&i| (px(x_edges[i]) - c.x).abs() < 0.02)
            .unwrap_or_else(|| panic!("no column at x {}", c.x));
        let last = (first..h.n_x())
            .find(|&i| (px(x_edges[i + 1]) - (c.x + c.w)).abs() < 0.03)
            .unwrap_or_else(|| panic!("no column ends at x {}", c.x + c.w));
        for i in first..=last {
            let v = h.value(i, j);
            let level = h.level(v, range).expect("a drawn cell has a value");
            assert_eq!(
                c.fill,
                HeatMap::level_color(level).hex(),
                "cell ({i}, {j}) = {v}"
            );
            assert!(!drawn[i * h.n_y() + j], "cell ({i}, {j}) drawn twice");
            drawn[i * h.n_y() + j] = true;
        }
    }
    for i in 0..h.n_x() {
        for j in 0..h.n_y() {
            assert_eq!(
                drawn[i * h.n_y() + j],
                h.level(h.value(i, j), range).is_some(),
                "cell ({i}, {j}) = {}",
                h.value(i, j)
            );
        }
    }
}

fn small_map() -> (HeatMap, Vec<f64>, Vec<f64>) {
    let (xe, ye) = (vec![0.0, 1.0, 2.0, 4.0], vec![0.0, 10.0, 20.0]);
    // Column-major over y: 10⁻⁴ … 1, a gap, and a value ≤ 0 (a gap on a log scale).
    let values = [1e-4, 1e-3, 1e-2, f64::NAN, 1.0, 0.0];
    let color = Axis::log("Power spectral density", "(°/s)²/Hz").range(1e-4, 1.0);
    (HeatMap::new(&xe, &ye, &values, color), xe, ye)
}

#[test]
fn a_heat_map_draws_each_cell_in_its_colour_and_place() {
    let (h, xe, ye) = small_map();
    // Levels on the log scale: 10⁻⁴ is the first step, 1 the last, 10⁻² the middle.
    let range = h.color_range();
    assert_eq!(range, (1e-4, 1.0));
    assert_eq!(h.level(1e-4, range), Some(0));
    assert_eq!(h.level(1.0, range), Some(HeatMap::LEVELS - 1));
    assert_eq!(h.level(1e-2, range), Some(32)); // round(0.5 · 63)
    assert_eq!(h.level(1e-9, range), Some(0)); // below the range: the end colour
    assert_eq!(h.level(0.0, range), None);
    assert_eq!(HeatMap::level_color(0).hex(), "#440154"); // viridis' ends
    assert_eq!(HeatMap::level_color(63).hex(), "#fde725");
    let fig = Figure::heat_map(
        "map",
        Axis::linear("Time", "s"),
        Axis::linear("Frequency", "Hz"),
        h.clone(),
    );
    let svg = fig.to_svg("m");
    assert_eq!(cells(&svg).len(), 4, "four finite positive cells");
    assert_cells_show(&h, &svg, &xe, &ye);
    // The cells lie inside the panel's clip path.
    let clip = svg.find("<g clip-path=\"url(#m-c0)\"><g class=\"heat\"");
    assert!(clip.is_some(), "heat cells in the clip group");
}

#[test]
fn the_log_colour_bar_reads_decades_and_carries_the_unit() {
    let (h, _, _) = small_map();
    let fig = Figure::heat_map("map", Axis::time_s(), Axis::linear("Frequency", "Hz"), h);
    let svg = fig.to_svg("m");
    assert!(svg.contains("class=\"cbtitle\""));
    assert!(svg.contains(">Power spectral density [(°/s)²/Hz]</text>"));
    // 64 steps from viridis' dark end at the bottom to its light end at the top.
    let bar = &svg[svg.find("<g class=\"colorbar\"").unwrap()..];
    let bar = &bar[..bar.find("</g>").unwrap()];
    let ys: Vec<f64> = bar
        .split(" y=\"")
        .skip(1)
        .map(|s| s[..s.find('"').unwrap()].parse().unwrap())
        .collect();
    assert_eq!(ys.len(), HeatMap::LEVELS);
    assert!(ys.windows(2).all(|w| w[1] < w[0]), "steps go up");
    assert!(bar.find("#440154").unwrap() < bar.find("#fde725").unwrap());
    // The ticks: every decade from 10⁻⁴ to 1, each at its place on the log scale.
    let (_, fy, _, fh) = frame(&svg);
    let ticks: Vec<(f64, String)> = svg
        .split("<text class=\"cbtick\"")
        .skip(1)
        .map(|s| {
            let y = s[s.find(" y=\"").unwrap() + 4..].split('"').next().unwrap();
            let text = &s[s.find('>').unwrap() + 1..s.find("</text>").unwrap()];
            (y.parse().unwrap(), text.replace("<tspan", "").to_string())
        })
        .collect();
    assert_eq!(ticks.len(), 5, "{ticks:?}");
    for (k, (y, label)) in ticks.iter().enumerate() {
        let decade = -4 + k as i32;
        let expected = fy + fh - (decade + 4) as f64 / 4.0 * fh;
        assert!(
            (y - expected).abs() < 0.1,
            "10^{decade} at {y}, not {expected}"
        );
        assert!(!label.is_empty());
    }
}

#[test]
fn large_grids_are_drawn_merged_by_the_mean() {
    let (nx, ny) = (1000, 400);
    let xe: Vec<f64> = (0..=nx).map(|i| i as f64).collect();
    let ye: Vec<f64> = (0..=ny).map(|j| j as f64).collect();
    let values: Vec<f64> = (0..nx * ny).map(|k| 1.0 + (k % 7) as f64).collect();
    let h = HeatMap::new(&xe, &ye, &values, Axis::log("P", "u²/Hz"));
    let (dx, dy, dv) = h.display_grid();
    // ceil(1000/240) = 5 columns and ceil(400/160) = 3 rows per display cell.
    assert_eq!((dx.len(), dy.len()), (201, 135));
    assert_eq!((dx[1], dy[1], *dy.last().unwrap()), (5.0, 3.0, 400.0));
    let mean = |i: usize, j: usize| {
        let mut s = Vec::new();
        for ii in i * 5..(i * 5 + 5).min(nx) {
            for jj in j * 3..(j * 3 + 3).min(ny) {
                s.push(values[ii * ny + jj]);
            }
        }
        s.iter().sum::<f64>() / s.len() as f64
    };
    for (i, j) in [(0, 0), (7, 100), (199, 133)] {
        assert!((dv[i * 134 + j] - mean(i, j)).abs() < 1e-12);
    }
    let svg = Figure::heat_map("big", Axis::time_s(), Axis::linear("f", "Hz"), h).to_svg("b");
    assert!(svg.len() < 1_500_000, "{} bytes", svg.len());
}

#[test]
fn the_spectrogram_figure_shows_the_analysis_numbers() {
    let g = json("views/spectrogram.json");
    let x = floats(&g["input"]);
    let fs = float(&g["sample_rate_hz"]);
    let s = spectrogram(&x, fs, &SpectrogramConfig::default(), &NoProgress).unwrap();
    let fig = Figure::spectrogram("s", &s.time_s, &s.frequency_hz, &s.power, "°/s");
    let svg = fig.to_svg("s");
    // The map holds the analysis values, segment-major, at their centres.
    let h = HeatMap::from_centres(
        &s.time_s,
        &s.frequency_hz,
        &s.power,
        Axis::log("Power spectral density", "(°/s)²/Hz"),
    );
    for k in 0..s.n_time() {
        for j in 0..s.n_freq() {
            assert_eq!(h.value(k, j), s.row(k)[j]);
        }
    }
    // Times of the edges: half-way between the segment centres (step 224 samples).
    let (dx, dy, _) = h.display_grid();
    assert!((dx[1] - (s.time_s[0] + s.time_s[1]) / 2.0).abs() < 1e-12);
    assert!((dy[0] + 0.5 * fs / 256.0).abs() < 1e-12);
    assert_cells_show(&h, &svg, &dx, &dy);
    // Six decades below the loudest cell.
    let (lo, hi) = h.color_range();
    let peak = s.power.iter().fold(0.0f64, |a, &b| a.max(b));
    assert!((hi / peak - 1.0).abs() < 1e-12 && (lo * 1e6 / peak - 1.0).abs() < 1e-9);
}

/// A log with a motor line at 100 + 2·throttle Hz, slow motion at 1 Hz that grows after 6 s,
/// and a throttle ramp 0 → 100 %.
fn write_log(dir: &std::path::Path) -> std::path::PathBuf {
    let fs = 1000.0;
    let mut text = String::from("t[s],gyro_x[deg/s],gyro_y[deg/s],thr\n");
    let mut phase = 0.0;
    for i in 0..10_000 {
        let t = i as f64 / fs;
        let thr = 10.0 * t;
        phase += std::f64::consts::TAU * (100.0 + 2.0 * thr) / fs;
        let slow = if t > 6.0 { 40.0 } else { 4.0 } * (std::f64::consts::TAU * t).sin();
        let g = slow + 2.0 * phase.sin();
        text.push_str(&format!("{t},{g},{},{thr}\n", 0.5 * g));
    }
    let path = dir.join("log.csv");
    std::fs::write(&path, text).unwrap();
    let platform = "name = \"two-gyros\"\nsample_rate_hz = 1000.0\naxes = [\"x\", \"y\"]\n\n[[gyro]]\naxis = \"x\"\ncolumn = \"gyro_x\"\n\n[[gyro]]\naxis = \"y\"\ncolumn = \"gyro_y\"\n\n[filter]\nkind = \"butterworth\"\nbutterworth_order = 2\nbutterworth_cutoff_hz = 30.0\n";
    std::fs::write(dir.join("p.toml"), platform).unwrap();
    path
}

#[test]
fn filter_reports_spectrograms_throttle_maps_and_delays() {
    let dir = tempfile::tempdir().unwrap();
    let log = write_log(dir.path());
    let out = gyroaid()
        .arg("filter")
        .arg(&log)
        .arg("--platform")
        .arg(dir.path().join("p.toml"))
        .args(["--throttle-column", "thr", "--out"])
        .arg(dir.path().join("out.csv"))
        .arg("--report")
        .arg(dir.path().join("r.html"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let html = std::fs::read_to_string(dir.path().join("r.html")).unwrap();
    for needle in [
        "Spectrograms",
        "Frequency against throttle",
        "Delay of the output behind the input",
        "Throttle thr [as logged]",
        "Power spectral density [(°/s)²/Hz]",
        "Frequency [Hz]",
        "Time [s]",
    ] {
        assert!(html.contains(needle), "{needle}");
    }
    // Two axes: before and after, spectrogram and throttle map.
    assert_eq!(html.matches("<g class=\"heat\"").count(), 8);
    assert_eq!(html.matches("<g class=\"colorbar\"").count(), 8);
    // The excerpt is the busiest two seconds, after 6 s (where the motion grows).
    let at =
        html.find("The busiest 2 s of the log, ").unwrap() + "The busiest 2 s of the log, ".len();
    let start: f64 = html[at..].split('–').next().unwrap().parse().unwrap();
    assert!(start >= 6.0, "{start}");
    // The throttle's range in the log is named.
    assert!(
        html.contains("20 equal bins from 0 to 99.99"),
        "throttle range"
    );
}

#[test]
fn a_throttle_column_needs_a_report_and_must_exist() {
    let dir = tempfile::tempdir().unwrap();
    let log = write_log(dir.path());
    let run = |extra: &[&str]| {
        gyroaid()
            .arg("filter")
            .arg(&log)
            .arg("--platform")
            .arg(dir.path().join("p.toml"))
            .arg("--out")
            .arg(dir.path().join("o.csv"))
            .args(extra)
            .output()
            .unwrap()
    };
    let no_report = run(&["--throttle-column", "thr"]);
    assert_eq!(no_report.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&no_report.stderr).contains("--report"));
    let report = dir.path().join("r.html");
    let missing = run(&[
        "--throttle-column",
        "rcCommand[3]",
        "--report",
        report.to_str().unwrap(),
    ]);
    assert_eq!(missing.status.code(), Some(2), "{missing:?}");
    assert!(String::from_utf8_lossy(&missing.stderr).contains("rcCommand[3]"));
    assert!(!report.exists() && !dir.path().join("o.csv").exists());
}
