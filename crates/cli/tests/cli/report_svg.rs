//! The report's SVG and HTML output, checked without a browser: escaping, gaps, decimation that
//! keeps peaks at their exact height, empty data, self-containment, determinism, tables, and
//! the atomic write. (`report_render.rs` checks the same page in Chromium.)

use gyroaid::report::{Axis, CONTENT_SECURITY_POLICY, Cell, Figure, Report, Series, Table};

/// The `d` attributes of the data paths (those drawn inside a clip group).
fn data_paths(svg: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = svg;
    while let Some(g) = rest.find("<g clip-path=") {
        let body = &rest[g..];
        let end = body.find("</g>").unwrap();
        let mut inner = &body[..end];
        while let Some(p) = inner.find("<path d=\"") {
            let s = &inner[p + 9..];
            let q = s.find('"').unwrap();
            out.push(s[..q].to_string());
            inner = &s[q..];
        }
        rest = &body[end..];
    }
    out
}

/// (x, y) pairs of a path made of M/L commands with space-separated coordinates.
fn path_points(d: &str) -> Vec<(f64, f64)> {
    let nums: Vec<f64> = d
        .split(['M', 'L', ' '])
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().unwrap())
        .collect();
    nums.chunks(2).map(|c| (c[0], c[1])).collect()
}

/// The plot frame: x, y, width, height of the first `fill="none"` rect with the frame stroke.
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

#[test]
fn a_one_sample_peak_survives_decimation_at_its_height() {
    // Oracle: with a fixed range [-1, 1], a value v must sit at y0 + (1 - v)/2 · h.
    let n = 1_000_000;
    let t: Vec<f64> = (0..n).map(|i| i as f64 * 1e-3).collect();
    let mut y: Vec<f64> = (0..n).map(|i| 0.1 * ((i as f64) * 0.37).sin()).collect();
    y[333_333] = 0.8;
    y[666_667] = -0.6;
    let mut fig = Figure::time_series("peaks", Axis::linear("Rate", "°/s").range(-1.0, 1.0));
    fig.plot().line("trace", &t, &y);
    let svg = fig.to_svg("f");
    assert!(
        svg.len() < 200_000,
        "svg is {} bytes for 10⁶ points",
        svg.len()
    );
    let (_, y0, _, h) = frame(&svg);
    let pts: Vec<(f64, f64)> = data_paths(&svg)
        .iter()
        .flat_map(|d| path_points(d))
        .collect();
    assert!(pts.len() < 5_000, "{} points drawn", pts.len());
    let top = pts.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
    let bottom = pts.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
    // Coordinates are written with 0.1 px resolution.
    assert!((top - (y0 + 0.1 * h)).abs() <= 0.06, "peak at {top}");
    assert!(
        (bottom - (y0 + 0.8 * h)).abs() <= 0.06,
        "trough at {bottom}"
    );
}

#[test]
fn non_finite_values_are_gaps_and_never_reach_the_file() {
    let x = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
    let y = [
        1.0,
        2.0,
        f64::NAN,
        3.0,
        f64::INFINITY,
        2.0,
        f64::NEG_INFINITY,
    ];
    let mut fig = Figure::xy("gaps", Axis::linear("x", ""), Axis::log("y", ""));
    fig.plot()
        .line("a", &x, &y)
        .points("b", &x, &[-1.0, 0.0, 1.0, 2.0, 3.0, 4.0, 5.0])
        .add(Series::points("c", &x, &y).errors(&[0.5; 7], &[f64::NAN; 7]));
    let svg = fig.to_svg("g");
    for bad in ["NaN", "inf", "Infinity"] {
        assert!(!svg.contains(bad), "{bad} in the SVG");
    }
    // The line breaks at each gap: three runs (0–1, 3, 5) of which two points are isolated,
    // so only the first segment is drawn.
    let d = data_paths(&svg);
    assert_eq!(d[0].matches('M').count(), 1, "{}", d[0]);
    assert_eq!(path_points(&d[0]).len(), 2);
}

#[test]
fn empty_data_draws_an_honest_empty_panel() {
    let mut fig = Figure::psd("nothing", "g", gyroaid::report::Density::Power);
    fig.plot().line("empty", &[], &[]);
    let svg = fig.to_svg("e");
    assert!(svg.contains(">no data</text>"));
    assert!(svg.starts_with("<svg") && svg.ends_with("</svg>"));
    let mut bars = Figure::bars("no groups", &["a", "b"], Axis::linear("v", "1"));
    bars.plot();
    assert!(bars.to_svg("b").contains(">no data</text>"));
    let mut none = Figure::new("no panels", Axis::linear("x", ""));
    assert!(none.to_svg("n").ends_with("</svg>"));
    none.caption("still fine");
}

#[test]
fn text_is_escaped_everywhere() {
    let evil = "<script>alert('x')</script> & \"q\"";
    let mut r = Report::new(evil);
    r.subtitle(evil)
        .condition(evil, evil)
        .command_line(["gyroaid", evil]);
    let mut fig = Figure::xy(evil, Axis::linear(evil, evil), Axis::linear(evil, evil));
    fig.plot()
        .line(evil, &[0.0, 1.0], &[0.0, 1.0])
        .hline(0.5, evil)
        .vline(0.5, evil)
        .text(0.2, 0.2, evil, gyroaid::report::Anchor::Start);
    fig.caption(evil);
    let mut t = Table::new(evil);
    t.column(evil, evil).row([evil]).footnote(evil);
    r.section(evil)
        .paragraph(evil)
        .note(evil)
        .warning(evil)
        .facts([(evil, evil)])
        .table(t)
        .figure(fig);
    let html = r.render();
    assert!(!html.contains("<script"), "unescaped script tag");
    assert!(!html.contains("alert('x')"), "unescaped quote");
    assert!(html.contains("&lt;script&gt;alert(&#39;x&#39;)&lt;/script&gt; &amp; &quot;q&quot;"));
}

#[test]
fn the_page_is_self_contained_printable_and_deterministic() {
    let mut r = Report::new("t");
    r.command_line(["gyroaid", "noise"]);
    let mut fig = Figure::allan("adev", "°/s");
    fig.plot()
        .line_points("a", &[0.1, 1.0, 10.0], &[1e-2, 3e-3, 1e-3])
        .slope_line(1.0, 3e-3, -0.5, "N");
    r.section("s").figure(fig);
    let a = r.render();
    assert_eq!(a, r.render(), "rendering is deterministic");
    assert!(a.starts_with("<!DOCTYPE html>"));
    assert!(a.contains(&format!(
        "<meta http-equiv=\"Content-Security-Policy\" content=\"{CONTENT_SECURITY_POLICY}\">"
    )));
    assert!(a.contains("@media print") && a.contains("break-inside: avoid"));
    // The only URL is the SVG namespace, which is an identifier, not a fetch.
    let urls = a.matches("http:").count() + a.matches("https:").count();
    assert_eq!(urls, a.matches("http://www.w3.org/2000/svg").count());
    assert!(!a.contains("<link") && !a.contains("<img") && !a.contains("@import"));
    assert!(a.contains(&format!("gyroaid {}", env!("CARGO_PKG_VERSION"))));
    assert!(a.contains("<code class=\"cmd\">gyroaid noise</code>"));
}

#[test]
fn tables_right_align_numbers_and_carry_units() {
    let mut t = Table::new("levels");
    t.column("Signal", "")
        .column("Level", "°/s/√Hz")
        .row([Cell::text("raw"), Cell::num(0.0049871, 3).good()])
        .row([Cell::text("short row")]);
    let mut r = Report::new("t");
    r.section("s").table(t);
    let html = r.render();
    assert!(
        html.contains(
            "<th scope=\"col\" class=\"n\">Level<span class=\"unit\">°/s/√Hz</span></th>"
        )
    );
    assert!(html.contains("<td class=\"n good\">0.00499</td>"));
    assert!(html.contains("<tr><td>short row</td><td class=\"n\"></td></tr>"));
}

#[test]
fn figures_share_label_colours_across_the_report() {
    let mut r = Report::new("t");
    let x = [1.0, 2.0, 3.0];
    let mut a = Figure::xy("a", Axis::linear("x", ""), Axis::linear("y", ""));
    a.plot().line("raw", &x, &x).line("Kalman", &x, &x);
    let mut b = Figure::xy("b", Axis::linear("x", ""), Axis::linear("y", ""));
    b.plot().line("other", &x, &x).line("Kalman", &x, &x);
    r.section("s").figure(a).figure(b);
    let html = r.render();
    let stroke_of = |fig: &str, label_pos: usize| -> String {
        let s = &html[html.find(fig).unwrap()..];
        let g = s.find("<g clip-path=").unwrap();
        let mut k = g;
        for _ in 0..=label_pos {
            k += s[k..].find("stroke=\"#").unwrap() + 8;
        }
        s[k..k + 7].to_string()
    };
    let kalman_a = stroke_of("id=\"fig-1\"", 1);
    let kalman_b = stroke_of("id=\"fig-2\"", 1);
    assert_eq!(kalman_a, kalman_b, "Kalman keeps its colour");
    assert_ne!(
        stroke_of("id=\"fig-2\"", 0),
        kalman_b,
        "distinct within a figure"
    );
}

#[test]
fn write_atomic_leaves_exactly_the_rendered_page() {
    let dir = tempfile::tempdir().unwrap();
    let mut r = Report::new("t");
    r.section("s").paragraph("p");
    let path = r.write_atomic(dir.path().join("report.html")).unwrap();
    assert_eq!(std::fs::read_to_string(&path).unwrap(), r.render());
    let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    assert_eq!(names.len(), 1, "no temporary file left");
    // Into a folder that does not exist: an error, and nothing written.
    assert!(
        r.write_atomic(dir.path().join("missing/report.html"))
            .is_err()
    );
}
