//! report.html in a real browser: a sample report with every figure type, built from synthetic
//! data, is opened in headless Chromium (Debian's `chromium`, installed by
//! `.ci/install-chromium`). The checks:
//!
//! - every `<figure>` holds an `<svg>` whose rendered box is wider and taller than zero, and
//!   every figure that has data draws something (its clipped data group has a non-empty box);
//! - every SVG's source text is well-formed XML (Blink's strict `image/svg+xml` parser, which is
//!   independent of our writer, reads it without a `parsererror`);
//! - the page logs nothing to the console: no SVG attribute error, no Content-Security-Policy
//!   violation (which is what any attempt to fetch a network resource would produce), no script
//!   error. The report itself has no script, so any message at all is a failure.
//!
//! A control page with a NaN in a path, a zero-size figure and a malformed SVG proves that the
//! checker sees each kind of failure.
//!
//! Without /usr/bin/chromium the tests print a skip notice and pass, unless `CI` is set.
//! With `GYROAID_REPORT_OUT=<dir>` the sample report and a full-page screenshot are kept there.

use std::path::{Path, PathBuf};
use std::process::Command;

use gyroaid::report::{
    Anchor, Axis, CONTENT_SECURITY_POLICY, Cell, Color, Dash, Density, Figure, Marker, Report,
    Scale, Series, Table,
};

const CHROMIUM: &str = "/usr/bin/chromium";

/// Deterministic Gaussian noise (64-bit LCG + Box–Muller), to keep the test free of dev-deps.
struct Noise(u64);

impl Noise {
    fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn gauss(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    }
}

fn logspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| lo * (hi / lo).powf(i as f64 / (n - 1) as f64))
        .collect()
}

/// A report with every figure type the commands need, plus the hard cases: a 10⁶-point
/// trace with one-sample spikes and a NaN gap, an empty figure, markup in labels.
fn sample_report() -> Report {
    use std::f64::consts::PI;
    let mut noise = Noise(20260101);
    let mut r = Report::new("Sample report: every figure type");
    r.subtitle("Synthetic data on the default platform (800 Hz), exercising the report toolkit")
        .command_line(["gyroaid", "reproduce", "--out", "out dir/reproduce"])
        .condition_with_source("Sample rate", "800 Hz (T = 1.25 ms)", "paper")
        .condition_with_source("Gyro white noise", "0.005 °/s/√Hz", "paper")
        .condition_with_source("Gyro bandwidth", "first-order, 50 Hz", "assumed")
        .condition_with_source("Accelerometer baseline L", "0.10 m on both axes", "assumed")
        .condition_with_source("R and Q", "physical units, R = N²·fs/2", "gyroaid")
        .condition("Labels with markup", "<b>not bold</b> & \"quoted\"");

    // 1. Time series: 10 s at 800 Hz, raw and two filtered traces, acceleration below.
    let fs = 800.0;
    let n = 8000;
    let t: Vec<f64> = (0..n).map(|i| i as f64 / fs).collect();
    let truth: Vec<f64> = t.iter().map(|t| 0.5 * (2.0 * PI * 2.0 * t).sin()).collect();
    let raw: Vec<f64> = truth.iter().map(|x| x + 0.1 * noise.gauss()).collect();
    let lowpass = |x: &[f64], fc: f64| {
        let a = 1.0 - (-2.0 * PI * fc / fs).exp();
        let mut y = x[0];
        x.iter()
            .map(|&v| {
                y += a * (v - y);
                y
            })
            .collect::<Vec<f64>>()
    };
    let bw = lowpass(&lowpass(&raw, 50.0), 50.0);
    let kf = lowpass(&raw, 11.0);
    let acc: Vec<f64> = t
        .iter()
        .map(|t| -0.5 * (2.0 * PI * 2.0).powi(2) * (2.0 * PI * 2.0 * t).sin() + 3.0 * noise.gauss())
        .collect();
    let mut ts = Figure::time_series("Open-loop test at 2 Hz", Axis::linear("Rate", "°/s"));
    ts.plot()
        .add(
            Series::line("raw gyro", &t, &raw)
                .color(Color::GREY)
                .width(1.0),
        )
        .line("Butterworth 50 Hz", &t, &bw)
        .line("Kalman", &t, &kf)
        .add(
            Series::line("true rate", &t, &truth)
                .color(Color::INK)
                .dash(Dash::Dashed)
                .width(1.2),
        );
    ts.panel(Axis::linear("Angular acceleration", "°/s²"))
        .height(140.0)
        .add(Series::line("from accelerometers", &t, &acc).width(1.0));
    ts.caption("Rate from the gyro, the 50 Hz Butterworth output and the Kalman output; the \
                Kalman trace leads the Butterworth trace. Below: the measured angular acceleration.");

    let mut levels = Table::new("Noise levels beside the paper's");
    levels
        .column("Signal", "")
        .column("Noise level", "°/s/√Hz")
        .column("Paper", "°/s/√Hz")
        .column("Difference", "%")
        .column("Within tolerance", "");
    for (name, got, paper, tol) in [
        ("raw gyro", 0.004987f64, 0.005f64, 10.0f64),
        ("Butterworth 50 Hz", 0.001894, 0.002, 10.0),
        ("Kalman", 0.001571, 0.00125, 20.0),
    ] {
        let diff = 100.0 * (got - paper) / paper;
        let ok = diff.abs() <= tol;
        levels.row([
            Cell::text(name),
            Cell::num(got, 3),
            Cell::num(paper, 3),
            Cell::fixed(diff, 1).pass(ok),
            Cell::text(if ok { "yes" } else { "no" }).pass(ok),
        ]);
    }
    levels.footnote("Noise level: sqrt of the mean one-sided PSD over 0…fs/2 (docs/design.md §1).");

    let s = r.section("Zero-position and open-loop tests");
    s.paragraph(
        "The paper's figures compare the raw gyro, a 50 Hz Butterworth low-pass filter and \
         the Kalman filter. These traces are synthetic stand-ins with the same structure.",
    )
    .figure(ts)
    .table(levels)
    .warning(
        "The Kalman level is 26 % above the paper's 0.00125 °/s/√Hz: the synthetic \
              filter here is a plain low-pass, not the fused estimate.",
    );

    // 2. PSD (power) and ASD (amplitude) on log–log axes.
    let f = logspace(0.05, 400.0, 600);
    let white = 0.005f64.powi(2);
    let psd_raw: Vec<f64> = f
        .iter()
        .map(|f| {
            white * (1.0 + 0.2 / f) / (1.0 + (f / 50.0).powi(2))
                * (1.0 + 0.25 * noise.gauss()).abs()
        })
        .collect();
    let psd_bw: Vec<f64> = f
        .iter()
        .zip(&psd_raw)
        .map(|(f, p)| p / (1.0 + (f / 50.0).powi(4)))
        .collect();
    let psd_kf: Vec<f64> = f
        .iter()
        .zip(&psd_raw)
        .map(|(f, p)| p * 0.06 / (1.0 + (f / 11.0).powi(2)) + 1e-7 / (1.0 + (f / 120.0).powi(2)))
        .collect();
    let mut psd = Figure::psd(
        "Power spectral density, zero-position test",
        "°/s",
        Density::Power,
    );
    psd.plot()
        .line("raw gyro", &f, &psd_raw)
        .line("Butterworth 50 Hz", &f, &psd_bw)
        .line("Kalman", &f, &psd_kf)
        .vline(50.0, "50 Hz cut-off")
        .hline(white, "0.005 °/s/√Hz white level");
    psd.caption("Welch estimate, periodic Hann window, 8192-point segments, 50 % overlap.");
    let asd_raw: Vec<f64> = psd_raw.iter().map(|p| p.sqrt()).collect();
    let asd_kf: Vec<f64> = psd_kf.iter().map(|p| p.sqrt()).collect();
    let mut asd = Figure::psd("Amplitude spectral density", "°/s", Density::Amplitude);
    asd.plot()
        .line("raw gyro", &f, &asd_raw)
        .line("Kalman", &f, &asd_kf);
    r.section("Noise spectra")
        .paragraph("Spectral densities are one-sided, in the input's units squared per hertz.")
        .figure(psd)
        .figure(asd);

    // 3. Allan deviation with confidence intervals, fitted terms and IEEE 952 slope lines.
    let (qn, nn, bb, kk): (f64, f64, f64, f64) = (2e-4, 3.5e-3, 1.2e-4, 2.0e-6);
    let model = move |tau: f64| {
        (3.0 * qn * qn / (tau * tau) + nn * nn / tau + (0.664 * bb).powi(2) + kk * kk * tau / 3.0)
            .sqrt()
    };
    let taus = logspace(0.01, 4000.0, 19);
    let adev: Vec<f64> = taus
        .iter()
        .map(|&t| model(t) * (1.0 + 0.03 * noise.gauss()))
        .collect();
    let rel: Vec<f64> = taus
        .iter()
        .map(|t| 1.0 / (2.0 * 9000.0 / t).sqrt())
        .collect();
    let lo: Vec<f64> = adev.iter().zip(&rel).map(|(a, e)| a * (1.0 - e)).collect();
    let hi: Vec<f64> = adev.iter().zip(&rel).map(|(a, e)| a * (1.0 + e)).collect();
    let mut al = Figure::allan("Allan deviation, gyro x", "°/s");
    al.plot()
        .add(Series::points("OADEV, 95 % CI", &taus, &adev).errors(&lo, &hi))
        .add(
            Series::function("five-term fit", 0.01, 4000.0, Scale::Log, model)
                .color(Color::INK)
                .no_autoscale(),
        )
        .add(
            Series::function("N/√τ", 0.01, 4000.0, Scale::Log, move |t| nn / t.sqrt())
                .dash(Dash::Dashed)
                .width(1.2)
                .no_autoscale(),
        )
        .add(
            Series::function("0.664·B", 0.01, 4000.0, Scale::Log, move |_| 0.664 * bb)
                .dash(Dash::Dashed)
                .width(1.2)
                .no_autoscale(),
        )
        .add(
            Series::function("K·√(τ/3)", 0.01, 4000.0, Scale::Log, move |t| {
                kk * (t / 3.0).sqrt()
            })
            .dash(Dash::Dashed)
            .width(1.2)
            .no_autoscale(),
        )
        .slope_line(1.0, nn, -0.5, "N = 3.5×10⁻³ °/s·√s at τ = 1 s")
        .slope_line(3.0, kk, 0.5, "K at τ = 3 s")
        .slope_line(300.0, 0.664 * bb, 0.0, "B = min / 0.664");
    al.caption(
        "Overlapping Allan deviation with chi-square 95 % intervals; dashed: the fitted \
                IEEE 952 terms; dotted: the slope lines where N, K and B are read.",
    );
    let mut terms = Table::new("IEEE 952 noise terms");
    terms
        .column("Term", "")
        .column("Symbol", "")
        .column("Value", "")
        .column("Unit", "")
        .column("τ range", "s");
    terms
        .row(["Angle random walk", "N", "0.210", "°/√h", "0.1 – 30"])
        .row(["Bias instability", "B", "0.432", "°/h", "100 – 1000"])
        .row(["Rate random walk", "K", "0.43", "°/h/√h", "1000 – 4000"]);
    r.section("Allan deviation")
        .figure(al)
        .table(terms)
        .facts([("Record length", "9 000 s"), ("Taus", "19, log-spaced")]);

    // 4. Bode plot.
    let fb = logspace(0.1, 400.0, 400);
    let pt1 = |f: f64, fc: f64| {
        let u = f / fc;
        (-10.0 * (1.0 + u * u).log10(), -u.atan().to_degrees())
    };
    let butter = |f: f64, fc: f64| {
        let u = f / fc;
        (
            -10.0 * (1.0 + u.powi(4)).log10(),
            -(2f64.sqrt() * u).atan2(1.0 - u * u).to_degrees(),
        )
    };
    let mut bode = Figure::bode("Frequency response of the filters");
    for (name, resp) in [
        (
            "PT1 50 Hz",
            fb.iter().map(|&f| pt1(f, 50.0)).collect::<Vec<_>>(),
        ),
        (
            "Butterworth 50 Hz",
            fb.iter().map(|&f| butter(f, 50.0)).collect(),
        ),
        (
            "Kalman (rate path)",
            fb.iter().map(|&f| pt1(f, 300.0)).collect(),
        ),
    ] {
        let g: Vec<f64> = resp.iter().map(|r| r.0).collect();
        let p: Vec<f64> = resp.iter().map(|r| r.1).collect();
        bode.bode_line(name, &fb, &g, &p);
    }
    if let Some(gain) = bode.panel_mut(0) {
        gain.hline(-3.0, "−3 dB");
    }
    r.section("Filter response").figure(bode);

    // 5. Delay against frequency, measured with uncertainty, and the paper's points.
    let fd = [1.0, 2.0, 5.0, 10.0, 15.0, 20.0, 30.0];
    let d_bw: Vec<f64> = fd
        .iter()
        .map(|&f| -butter(f, 50.0).1.to_radians() / (2.0 * PI * f) * 1e3)
        .collect();
    let d_kf: Vec<f64> = fd
        .iter()
        .map(|&f| -pt1(f, 300.0).1.to_radians() / (2.0 * PI * f) * 1e3)
        .collect();
    let e_bw: Vec<f64> = fd.iter().map(|f| 0.15 + 0.02 * f).collect();
    let mut delay = Figure::xy(
        "Delay behind the true rate",
        Axis::log("Frequency", "Hz"),
        Axis::linear("Delay", "ms").include_zero(),
    );
    delay
        .plot()
        .add(Series::line_points("Butterworth 50 Hz", &fd, &d_bw).errors_sym(&e_bw))
        .add(Series::line_points("Kalman", &fd, &d_kf).errors_sym(&e_bw))
        .add(
            Series::points("paper: Kalman lead", &[2.0, 15.0], &[3.0, 8.0])
                .color(Color::INK)
                .marker(Marker::Diamond),
        )
        .text(15.0, 8.0, "8 ms at 15 Hz", Anchor::End);
    delay.caption("Measured by cross-correlation over 20 periods; bars: ±2σ.");
    r.section("Delay").figure(delay);

    // 6. Grouped bars: jitter per filter.
    let filters = [
        "raw gyro",
        "Butterworth 50 Hz",
        "Kalman CF-1",
        "Kalman, better acc.",
        "bias-aware",
    ];
    let mut bars = Figure::bars(
        "Line-of-sight jitter per filter",
        &filters,
        Axis::linear("Jitter RMS", "µrad"),
    );
    bars.plot()
        .bar_group("noise-driven", &[41.2, 18.9, 12.4, 7.9, 12.6])
        .bar_group_with_errors(
            "disturbance-driven",
            &[22.0, 35.5, 19.1, 18.7, 19.0],
            &[20.0, 33.0, 17.5, 17.0, 17.4],
            &[24.0, 38.0, 20.7, 20.4, 20.6],
        );
    r.section("Stabilization").figure(bars);

    // 7. Sweeps: log x and linear x.
    let ls = logspace(0.02, 0.5, 9);
    let lvl: Vec<f64> = ls.iter().map(|l| 0.00125 * (0.1 / l).powf(0.35)).collect();
    let mut sweep_l = Figure::xy(
        "Kalman noise level against baseline",
        Axis::log("Accelerometer baseline L", "m"),
        Axis::linear("Noise level", "°/s/√Hz"),
    );
    sweep_l
        .plot()
        .line_points("Kalman", &ls, &lvl)
        .hline(0.00125, "paper: 0.00125")
        .vline(0.1, "default platform");
    let rates = [200.0, 400.0, 800.0, 1000.0, 2000.0, 4000.0, 8000.0];
    let lr: Vec<f64> = rates
        .iter()
        .map(|fs: &f64| 0.00125 * (800.0 / fs).powf(0.1))
        .collect();
    let lb: Vec<f64> = rates
        .iter()
        .map(|fs: &f64| 0.0019 * (800.0 / fs).powf(0.02))
        .collect();
    let mut sweep_fs = Figure::xy(
        "Noise level against sample rate",
        Axis::linear("Sample rate", "Hz"),
        Axis::linear("Noise level", "°/s/√Hz").include_zero(),
    );
    sweep_fs
        .plot()
        .line_points("Kalman", &rates, &lr)
        .line_points("Butterworth 50 Hz", &rates, &lb);
    r.section("Sweeps").figure(sweep_l).figure(sweep_fs);

    // 8. Hard cases.
    let big_n = 1_000_000;
    let tb: Vec<f64> = (0..big_n).map(|i| i as f64 / 100.0).collect();
    let mut yb: Vec<f64> = (0..big_n).map(|_| 0.01 * noise.gauss()).collect();
    yb[250_000] = 0.2;
    yb[750_001] = -0.2;
    for v in &mut yb[500_000..510_000] {
        *v = f64::NAN;
    }
    yb[600_000] = f64::INFINITY;
    let mut big = Figure::time_series(
        "10⁶ samples <with markup & a gap>",
        Axis::linear("Rate", "°/s"),
    );
    big.plot()
        .line("2.8 h static record \"x\" & 'y'", &tb, &yb)
        .text(2500.0, 0.2, "one-sample spike", Anchor::Start);
    big.caption(
        "Decimated per pixel column (min/max): the two one-sample spikes survive; the \
                 NaN stretch at 5000–5100 s is a gap.",
    );
    let mut empty = Figure::xy(
        "An empty figure",
        Axis::log("Frequency", "Hz"),
        Axis::log("PSD", "g²/Hz"),
    );
    empty
        .plot()
        .line("nothing", &[], &[])
        .line("only invalid", &[1.0, 2.0], &[f64::NAN, -1.0]);
    r.section("Hard cases <script>alert(1)</script>")
        .paragraph("Text with markup stays text: <b>bold?</b> & </p> are escaped.")
        .figure(big)
        .figure(empty)
        .note("An empty panel says so instead of failing.");
    r
}

/// What the browser saw.
#[derive(Debug)]
struct Check {
    /// (id, width, height, data box width, data box height, clip groups) of each figure's svg.
    figures: Vec<(String, f64, f64, f64, f64, usize)>,
    /// Number of `<figure>` elements.
    figure_elements: usize,
    /// SVG sources that the strict XML parser rejected, with its message.
    xml_errors: Vec<String>,
    /// Console messages.
    console: Vec<String>,
    /// Page height in CSS px.
    page_height: f64,
}

/// The script injected into a copy of the page: measures every figure, parses every SVG source
/// as XML, and writes the result as JSON into a `<pre id="gyroaid-check">`.
fn check_script(svg_sources: &[String]) -> String {
    let sources = serde_json::to_string(svg_sources).unwrap();
    format!(
        r#"<script>
(function () {{
  var out = {{ figures: [], figure_elements: 0, xml_errors: [], page_height: 0 }};
  var figs = document.querySelectorAll('figure');
  out.figure_elements = figs.length;
  for (var i = 0; i < figs.length; i++) {{
    var svg = figs[i].querySelector('svg');
    if (!svg) {{ out.figures.push(['(none)', 0, 0, 0, 0, 0]); continue; }}
    var r = svg.getBoundingClientRect();
    var dw = 0, dh = 0;
    var groups = svg.querySelectorAll('g[clip-path]');
    for (var g = 0; g < groups.length; g++) {{
      var b = groups[g].getBBox();
      dw = Math.max(dw, b.width); dh = Math.max(dh, b.height);
    }}
    out.figures.push([svg.id || '', r.width, r.height, dw, dh, groups.length]);
  }}
  var sources = {sources};
  for (var k = 0; k < sources.length; k++) {{
    var doc = new DOMParser().parseFromString(sources[k], 'image/svg+xml');
    var err = doc.getElementsByTagName('parsererror');
    if (err.length > 0) out.xml_errors.push('svg ' + k + ': ' + err[0].textContent.slice(0, 300));
  }}
  out.page_height = Math.ceil(document.documentElement.scrollHeight);
  var pre = document.createElement('pre');
  pre.id = 'gyroaid-check';
  pre.textContent = JSON.stringify(out);
  document.body.appendChild(pre);
}})();
</script>"#
    )
}

/// The `<svg …>…</svg>` substrings of a page, as written.
fn svg_sources(html: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = html;
    while let Some(start) = rest.find("<svg") {
        let Some(len) = rest[start..].find("</svg>") else {
            break;
        };
        out.push(rest[start..start + len + 6].to_string());
        rest = &rest[start + len + 6..];
    }
    out
}

fn chromium_args(profile: &Path) -> Vec<String> {
    [
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--hide-scrollbars",
        "--enable-logging=stderr",
        "--v=1",
    ]
    .iter()
    .map(|s| s.to_string())
    .chain([format!("--user-data-dir={}", profile.display())])
    .collect()
}

/// Opens a copy of `html` with the checking script in Chromium and returns what it saw.
fn check_in_chromium(html: &str, dir: &Path) -> Check {
    // The copy allows exactly one inline script, ours; everything else stays forbidden.
    let test_csp = format!("{CONTENT_SECURITY_POLICY}; script-src 'unsafe-inline'");
    let page = html.replace(CONTENT_SECURITY_POLICY, &test_csp);
    assert_ne!(page, html, "the report must carry CONTENT_SECURITY_POLICY");
    let script = check_script(&svg_sources(html));
    let page = page.replacen("</body>", &format!("{script}\n</body>"), 1);
    let path = dir.join("check.html");
    std::fs::write(&path, page).unwrap();
    let profile = tempfile::tempdir().unwrap();
    let out = Command::new(CHROMIUM)
        .args(chromium_args(profile.path()))
        .arg("--window-size=900,1200")
        .arg("--dump-dom")
        .arg(format!("file://{}", path.display()))
        .output()
        .expect("run chromium");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "chromium failed: {}\n{}",
        out.status,
        stderr.lines().rev().take(20).collect::<Vec<_>>().join("\n")
    );
    let start = stdout
        .find("<pre id=\"gyroaid-check\">")
        .unwrap_or_else(|| {
            panic!(
                "no check result in the DOM; stderr tail:\n{}",
                tail(&stderr)
            )
        });
    let json = &stdout[start + "<pre id=\"gyroaid-check\">".len()..];
    let json = &json[..json.find("</pre>").expect("closed pre")];
    let json = json
        .replace("&quot;", "\"")
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&amp;", "&");
    let v: serde_json::Value = serde_json::from_str(&json).expect("check JSON");
    let figures = v["figures"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| {
            (
                f[0].as_str().unwrap_or("").to_string(),
                f[1].as_f64().unwrap_or(0.0),
                f[2].as_f64().unwrap_or(0.0),
                f[3].as_f64().unwrap_or(0.0),
                f[4].as_f64().unwrap_or(0.0),
                f[5].as_u64().unwrap_or(0) as usize,
            )
        })
        .collect();
    let console = stderr
        .lines()
        .filter(|l| l.contains(":CONSOLE"))
        .map(str::to_string)
        .collect();
    Check {
        figures,
        figure_elements: v["figure_elements"].as_u64().unwrap_or(0) as usize,
        xml_errors: v["xml_errors"]
            .as_array()
            .unwrap()
            .iter()
            .map(|e| e.as_str().unwrap_or("").to_string())
            .collect(),
        console,
        page_height: v["page_height"].as_f64().unwrap_or(0.0),
    }
}

fn tail(s: &str) -> String {
    let lines: Vec<&str> = s.lines().collect();
    lines[lines.len().saturating_sub(15)..].join("\n")
}

/// Whether Chromium is there; without it, skip (or fail under CI).
fn have_chromium() -> bool {
    if Path::new(CHROMIUM).exists() {
        return true;
    }
    if std::env::var_os("CI").is_some() {
        panic!(
            "{CHROMIUM} is missing but CI is set: .ci/install-chromium should have installed it"
        );
    }
    eprintln!("SKIP: {CHROMIUM} not found; install it with .ci/install-chromium to run this test");
    false
}

#[test]
fn sample_report_renders_in_chromium() {
    let report = sample_report();
    let html = report.render();
    // Size budget: the 10⁶-point trace is decimated to a few thousand points.
    assert!(html.len() < 1_000_000, "report is {} bytes", html.len());
    if !have_chromium() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let report_path = dir.path().join("report.html");
    std::fs::write(&report_path, &html).unwrap();
    let check = check_in_chromium(&html, dir.path());

    assert!(
        check.console.is_empty(),
        "console messages:\n{}",
        check.console.join("\n")
    );
    assert!(
        check.xml_errors.is_empty(),
        "XML errors: {:?}",
        check.xml_errors
    );
    assert_eq!(check.figure_elements, report.figure_count());
    assert_eq!(check.figures.len(), report.figure_count());
    for (i, (id, w, h, dw, dh, groups)) in check.figures.iter().enumerate() {
        assert_eq!(id, &format!("fig-{}", i + 1));
        assert!(*w > 100.0 && *h > 100.0, "{id} rendered {w}×{h}");
        assert!(*groups >= 1, "{id} has no data group");
        // The empty figure (the last one) draws nothing; every other one draws data.
        if i + 1 < check.figures.len() {
            assert!(*dw > 10.0 && *dh > 10.0, "{id} data box {dw}×{dh}");
        }
    }
    assert!(
        check.page_height > 2000.0,
        "page height {}",
        check.page_height
    );

    if let Some(out) = std::env::var_os("GYROAID_REPORT_OUT") {
        let out = PathBuf::from(out);
        std::fs::create_dir_all(&out).unwrap();
        std::fs::write(out.join("report.html"), &html).unwrap();
        let profile = tempfile::tempdir().unwrap();
        let shot = out.join("report.png");
        let status = Command::new(CHROMIUM)
            .args(chromium_args(profile.path()))
            .arg(format!("--screenshot={}", shot.display()))
            .arg(format!(
                "--window-size=900,{}",
                check.page_height as u64 + 40
            ))
            .arg(format!("file://{}", report_path.display()))
            .output()
            .expect("screenshot")
            .status;
        assert!(status.success());
        eprintln!(
            "kept {} and {}",
            out.join("report.html").display(),
            shot.display()
        );
    }
}

/// The negative control: each failure the checker exists to catch is caught.
#[test]
fn checker_detects_broken_pages() {
    if !have_chromium() {
        return;
    }
    let mut report = Report::new("Control");
    let mut fig = Figure::xy("fine", Axis::linear("x", ""), Axis::linear("y", ""));
    fig.plot().line("a", &[0.0, 1.0], &[0.0, 1.0]);
    report.section("s").figure(fig);
    let good = report.render();
    let bad = good.replacen(
        "</section>",
        "<figure><svg xmlns=\"http://www.w3.org/2000/svg\" width=\"0\" height=\"0\" \
             style=\"width:0;height:0\"><path d=\"M0 0LNaN 1\"/></svg></figure>\
             <figure><svg xmlns=\"http://www.w3.org/2000/svg\" width=\"50\" height=\"50\">\
             <text>R & D</text></svg></figure></section>",
        1,
    );
    let dir = tempfile::tempdir().unwrap();
    let ok = check_in_chromium(&good, dir.path());
    assert!(ok.console.is_empty() && ok.xml_errors.is_empty(), "{ok:?}");
    assert!(ok.figures[0].1 > 0.0 && ok.figures[0].3 > 0.0);

    let check = check_in_chromium(&bad, dir.path());
    assert_eq!(check.figure_elements, 3);
    assert_eq!(
        (check.figures[1].1, check.figures[1].2),
        (0.0, 0.0),
        "{check:?}"
    );
    assert!(
        check.console.iter().any(|l| l.contains("Expected number")),
        "NaN path not reported: {:?}",
        check.console
    );
    assert_eq!(check.xml_errors.len(), 1, "{:?}", check.xml_errors);
    assert!(check.xml_errors[0].starts_with("svg 2"));
}
