//! Rendering a [`Report`] to one HTML page.

use std::fmt::Write as _;

use super::svg::escape;
use super::{Block, CONTENT_SECURITY_POLICY, NoteKind, Report, Table, Tone};
use crate::io::OutputError;

impl Report {
    /// The complete HTML page: `<!DOCTYPE html>`, inline CSS, inline SVG, no script, no
    /// external resource (see [`CONTENT_SECURITY_POLICY`]).
    pub fn render(&self) -> String {
        page(self)
    }

    /// Renders and writes the page to `path` atomically (temporary file, then rename; see
    /// [`crate::io::atomic`]): a failed write leaves no file behind. Returns the final path.
    pub fn write_atomic(
        &self,
        path: impl AsRef<std::path::Path>,
    ) -> Result<std::path::PathBuf, OutputError> {
        crate::io::atomic::write_bytes_atomic(path, self.render().as_bytes())
    }
}

/// The report's style sheet, inlined into every page.
const STYLE: &str = include_str!("style.css");

/// The page for `r`.
fn page(r: &Report) -> String {
    let mut o = String::with_capacity(64 * 1024);
    let title = escape(&r.title);
    let _ = write!(
        o,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta http-equiv=\"Content-Security-Policy\" content=\"{csp}\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <meta name=\"generator\" content=\"gyroaid {ver}\">\n\
         <title>{title}</title>\n<style>\n{STYLE}</style>\n</head>\n<body>\n<main class=\"report\">\n",
        csp = CONTENT_SECURITY_POLICY,
        ver = escape(&r.version),
    );

    o.push_str("<header class=\"title\">\n");
    let _ = writeln!(o, "<h1>{title}</h1>");
    if !r.subtitle.is_empty() {
        let _ = writeln!(o, "<p class=\"subtitle\">{}</p>", escape(&r.subtitle));
    }
    let mut meta = format!("gyroaid {}", escape(&r.version));
    if !r.generated.is_empty() {
        let _ = write!(meta, " · {}", escape(&r.generated));
    }
    let _ = writeln!(o, "<p class=\"meta\">{meta}</p>\n</header>");

    if !r.conditions.is_empty() {
        let sources = r.conditions.iter().any(|c| !c.source.is_empty());
        o.push_str("<aside class=\"conditions\">\n<h2>Conditions and assumptions</h2>\n<table>\n");
        o.push_str(if sources {
            "<colgroup><col class=\"k\"><col class=\"v\"><col class=\"src\"></colgroup>\n"
        } else {
            "<colgroup><col class=\"k\"><col class=\"v\"></colgroup>\n"
        });
        o.push_str("<tbody>\n");
        for c in &r.conditions {
            let src = if !sources {
                String::new()
            } else if c.source.is_empty() {
                "<td class=\"src\"></td>".to_string()
            } else {
                format!("<td class=\"src\"><span>{}</span></td>", escape(&c.source))
            };
            let _ = writeln!(
                o,
                "<tr><td class=\"k\">{}</td><td>{}</td>{src}</tr>",
                escape(&c.name),
                escape(&c.value)
            );
        }
        o.push_str("</tbody>\n</table>\n</aside>\n");
    }

    if r.sections.len() >= 3 {
        o.push_str("<nav class=\"toc\"><span class=\"label\">Contents</span>\n<ol>\n");
        for (i, s) in r.sections.iter().enumerate() {
            let _ = writeln!(
                o,
                "<li><a href=\"#sec-{}\">{}</a></li>",
                i + 1,
                escape(&s.heading)
            );
        }
        o.push_str("</ol>\n</nav>\n");
    }

    let figures = r
        .sections
        .iter()
        .flat_map(|s| &s.blocks)
        .filter_map(|b| match b {
            Block::Figure(f) => Some(&**f),
            _ => None,
        });
    let styles = super::render::report_styles(figures);
    let (mut fig_no, mut tab_no) = (0usize, 0usize);
    for (i, s) in r.sections.iter().enumerate() {
        let _ = writeln!(
            o,
            "<section id=\"sec-{n}\">\n<h2><span class=\"num\">{n}</span>{}</h2>",
            escape(&s.heading),
            n = i + 1
        );
        for b in &s.blocks {
            match b {
                Block::Paragraph(t) => {
                    let _ = writeln!(o, "<p>{}</p>", escape(t));
                }
                Block::Subheading(t) => {
                    let _ = writeln!(o, "<h3>{}</h3>", escape(t));
                }
                Block::Note(kind, t) => {
                    let (class, tag) = match kind {
                        NoteKind::Info => ("callout", "Note."),
                        NoteKind::Warning => ("callout warning", "Caution."),
                    };
                    let _ = writeln!(
                        o,
                        "<div class=\"{class}\"><span class=\"tag\">{tag}</span>{}</div>",
                        escape(t)
                    );
                }
                Block::Facts(pairs) => {
                    o.push_str("<dl class=\"facts\">\n");
                    for (k, v) in pairs {
                        let _ = writeln!(o, "<dt>{}</dt><dd>{}</dd>", escape(k), escape(v));
                    }
                    o.push_str("</dl>\n");
                }
                Block::Table(t) => {
                    tab_no += 1;
                    render_table(&mut o, t, tab_no);
                }
                Block::Figure(f) => {
                    fig_no += 1;
                    let id = format!("fig-{fig_no}");
                    let _ = writeln!(o, "<figure class=\"fig\" id=\"{id}\">");
                    o.push_str(&super::render::render(f, &id, &styles));
                    let _ = write!(
                        o,
                        "\n<figcaption><span class=\"num\">Figure {fig_no}.</span> "
                    );
                    if f.caption.is_empty() {
                        o.push_str(&escape(&f.title));
                    } else {
                        o.push_str(&escape(&f.caption));
                    }
                    o.push_str("</figcaption>\n</figure>\n");
                }
            }
        }
        o.push_str("</section>\n");
    }

    o.push_str("<footer class=\"footer\">\n");
    let _ = writeln!(
        o,
        "Made by gyroaid {}. Command line:<code class=\"cmd\">{}</code>",
        escape(&r.version),
        escape(&r.command_line)
    );
    o.push_str("</footer>\n</main>\n</body>\n</html>\n");
    o
}

fn render_table(o: &mut String, t: &Table, n: usize) {
    // A column is numeric (right-aligned) when every non-empty cell in it is a number.
    let numeric: Vec<bool> = (0..t.columns.len())
        .map(|c| {
            let mut any = false;
            for row in &t.rows {
                match row.get(c) {
                    Some(cell) if cell.is_numeric() => any = true,
                    Some(cell) if matches!(cell.value, super::CellValue::Empty) => {}
                    Some(_) => return false,
                    None => {}
                }
            }
            any
        })
        .collect();
    // Many columns: a tighter setting, so the table fits the page width.
    let class = if t.columns.len() > 6 {
        "data wide"
    } else {
        "data"
    };
    let _ = writeln!(o, "<div class=\"table-wrap\">\n<table class=\"{class}\">");
    let _ = write!(o, "<caption><span class=\"num\">Table {n}.</span> ");
    o.push_str(&escape(&t.caption));
    o.push_str("</caption>\n<thead><tr>");
    for (c, col) in t.columns.iter().enumerate() {
        let class = if numeric[c] { " class=\"n\"" } else { "" };
        let unit = if col.unit.is_empty() {
            String::new()
        } else {
            format!("<span class=\"unit\">{}</span>", escape(&col.unit))
        };
        let _ = write!(
            o,
            "<th scope=\"col\"{class}>{}{unit}</th>",
            escape(&col.name)
        );
    }
    o.push_str("</tr></thead>\n<tbody>\n");
    for row in &t.rows {
        o.push_str("<tr>");
        for (c, cell) in row.iter().enumerate() {
            let mut classes = Vec::new();
            if numeric.get(c).copied().unwrap_or(false) {
                classes.push("n");
            }
            match cell.tone {
                Tone::Normal => {}
                Tone::Good => classes.push("good"),
                Tone::Bad => classes.push("bad"),
                Tone::Dim => classes.push("dim"),
            }
            let class = if classes.is_empty() {
                String::new()
            } else {
                format!(" class=\"{}\"", classes.join(" "))
            };
            let _ = write!(o, "<td{class}>{}</td>", escape(&cell.display()));
        }
        o.push_str("</tr>\n");
    }
    o.push_str("</tbody>\n</table>\n");
    if !t.footnote.is_empty() {
        let _ = writeln!(o, "<p class=\"table-note\">{}</p>", escape(&t.footnote));
    }
    o.push_str("</div>\n");
}
