//! The HTML report of `aeroid run --out`: one self-contained file (`report.html`) with the
//! run's report, a linked list of the cases and, per case, its reports and its SVG figures
//! inline. No scripts, no external resources: it opens from a disk or a mail attachment.

use std::fmt::Write as _;

/// One case of the page.
#[derive(Debug, Clone, Default)]
pub struct HtmlCase {
    /// The anchor (the case's directory name: id and seed).
    pub anchor: String,
    /// The heading (id, name, seed).
    pub title: String,
    /// Text reports, `(heading, text)`, shown preformatted.
    pub texts: Vec<(String, String)>,
    /// SVG figures, `(file name, SVG document)`, inlined.
    pub svgs: Vec<(String, String)>,
}

/// `&`, `<`, `>`, `"` escaped.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            c => out.push(c),
        }
    }
    out
}

/// An SVG document without its XML declaration or doctype, for inlining.
fn inline_svg(svg: &str) -> &str {
    match svg.find("<svg") {
        Some(k) => &svg[k..],
        None => "",
    }
}

/// The page: `title`, the run's text report `summary`, the case list linked to the cases.
///
/// ```
/// use report::html::{run_page, HtmlCase};
///
/// let case = HtmlCase {
///     anchor: "row01".into(),
///     title: "row01: a <sweep>".into(),
///     texts: vec![("identification".into(), "M_q -0.37".into())],
///     svgs: vec![("a.svg".into(), "<?xml version=\"1.0\"?><svg width=\"1\"></svg>".into())],
/// };
/// let page = run_page("table1", "summary", &[case]);
/// assert!(page.starts_with("<!DOCTYPE html>"));
/// assert!(page.contains("<a href=\"#row01\">row01: a &lt;sweep&gt;</a>"));
/// assert!(page.contains("<svg width=\"1\"></svg>") && !page.contains("<?xml"));
/// ```
pub fn run_page(title: &str, summary: &str, cases: &[HtmlCase]) -> String {
    let mut s = String::new();
    let t = escape(title);
    let _ = writeln!(
        s,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">"
    );
    let _ = writeln!(s, "<title>aeroid run: {t}</title>");
    let _ = writeln!(
        s,
        "<style>body{{font-family:sans-serif;margin:2em;max-width:1400px}}pre{{background:#f6f6f6;padding:0.8em;overflow-x:auto;font-size:13px}}section{{border-top:1px solid #ccc;margin-top:2em}}svg{{max-width:100%;height:auto;display:block;margin:1em 0}}</style>"
    );
    let _ = writeln!(s, "</head>\n<body>");
    let _ = writeln!(s, "<h1>aeroid run: {t}</h1>");
    let _ = writeln!(s, "<pre>{}</pre>", escape(summary));
    let _ = writeln!(s, "<h2>Cases</h2>\n<ul>");
    for c in cases {
        let _ = writeln!(
            s,
            "<li><a href=\"#{}\">{}</a></li>",
            escape(&c.anchor),
            escape(&c.title)
        );
    }
    let _ = writeln!(s, "</ul>");
    for c in cases {
        let _ = writeln!(
            s,
            "<section id=\"{}\">\n<h2>{}</h2>",
            escape(&c.anchor),
            escape(&c.title)
        );
        for (h, text) in &c.texts {
            let _ = writeln!(s, "<h3>{}</h3>\n<pre>{}</pre>", escape(h), escape(text));
        }
        for (name, svg) in &c.svgs {
            let _ = writeln!(
                s,
                "<figure>\n{}\n<figcaption>{}</figcaption>\n</figure>",
                inline_svg(svg),
                escape(name)
            );
        }
        let _ = writeln!(s, "<p><a href=\"#\">top</a></p>\n</section>");
    }
    let _ = writeln!(s, "</body>\n</html>");
    s
}
