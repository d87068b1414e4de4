//! The HTML reports: `aeroid run --out`'s `report.html` ([`run_page`]: the run's summary, a
//! linked list of the cases and, per case, its reports and its SVG figures inline) and
//! `aeroid validate --plots`'s ([`validate_page`]: the validation's tables and figures). Each
//! is one self-contained file: the Markdown reports rendered as HTML ([`crate::markdown`]:
//! headings, tables as `<table>`), the SVGs inline, no scripts and no external resources, so
//! it opens from a disk or a mail attachment.

use std::fmt::Write as _;

/// One case of the page.
#[derive(Debug, Clone, Default)]
pub struct HtmlCase {
    /// The anchor (the case's directory name: id and seed).
    pub anchor: String,
    /// The heading (id, name, seed).
    pub title: String,
    /// Markdown reports, `(heading, Markdown)`, rendered as HTML ([`crate::markdown::to_html`]).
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

/// The page's opening: doctype, `<head>` with `title` and the style sheet, `<body>`, `<h1>`.
fn open_page(s: &mut String, title: &str) {
    let t = escape(title);
    let _ = writeln!(
        s,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">"
    );
    let _ = writeln!(s, "<title>{t}</title>");
    let _ = writeln!(s, "<style>{STYLE}</style>");
    let _ = writeln!(s, "</head>\n<body>");
    let _ = writeln!(s, "<h1>{t}</h1>");
}

/// The style sheet of every page (inline: the page needs no other file).
const STYLE: &str = "body{font-family:sans-serif;margin:2em;max-width:1400px}pre{background:#f6f6f6;padding:0.8em;overflow-x:auto;font-size:13px}section{border-top:1px solid #ccc;margin-top:2em}svg{max-width:100%;height:auto;display:block;margin:1em 0}table{border-collapse:collapse;margin:0.8em 0;font-size:14px}th,td{border:1px solid #bbb;padding:0.25em 0.6em}th{background:#eee}tbody tr:nth-child(even){background:#f8f8f8}blockquote{border-left:4px solid #d55e00;margin:0.6em 0;padding:0 0.8em;background:#fff6ee}code{font-size:90%}";

/// The figures, each a `<figure>` with the SVG inline and its file name as caption, its id
/// `fig-` and the file name (letters, digits, `-` and `_` kept, others `-`); more than one
/// figure is preceded by an index (`<ul class="figures">`) linking to each.
fn figures(s: &mut String, svgs: &[(String, String)]) {
    let id = |name: &str| -> String {
        let mut out = String::from("fig-");
        out.extend(name.chars().map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '-'
            }
        }));
        out
    };
    if svgs.len() > 1 {
        let _ = writeln!(s, "<ul class=\"figures\">");
        for (name, _) in svgs {
            let _ = writeln!(
                s,
                "<li><a href=\"#{}\">{}</a></li>",
                escape(&id(name)),
                escape(name)
            );
        }
        let _ = writeln!(s, "</ul>");
    }
    for (name, svg) in svgs {
        let _ = writeln!(
            s,
            "<figure id=\"{}\">\n{}\n<figcaption>{}</figcaption>\n</figure>",
            escape(&id(name)),
            inline_svg(svg),
            escape(name)
        );
    }
}

/// The page of `aeroid run --out` (`report.html`): title `aeroid run: TITLE`, the run's
/// Markdown summary `summary` rendered, the case list linked to the cases, and each case's
/// Markdown reports rendered and its figures inline.
///
/// ```
/// use report::html::{run_page, HtmlCase};
///
/// let case = HtmlCase {
///     anchor: "row01".into(),
///     title: "row01: a <sweep>".into(),
///     texts: vec![("identification".into(), "| p | v |\n|---|---|\n| M_q | -0.37 |\n".into())],
///     svgs: vec![("a.svg".into(), "<?xml version=\"1.0\"?><svg width=\"1\"></svg>".into())],
/// };
/// let page = run_page("table1", "# summary", &[case]);
/// assert!(page.starts_with("<!DOCTYPE html>"));
/// assert!(page.contains("<a href=\"#row01\">row01: a &lt;sweep&gt;</a>"));
/// assert!(page.contains("<td>M_q</td>") && !page.contains("<pre>"));
/// assert!(page.contains("<svg width=\"1\"></svg>") && !page.contains("<?xml"));
/// ```
pub fn run_page(title: &str, summary: &str, cases: &[HtmlCase]) -> String {
    let mut s = String::new();
    open_page(&mut s, &format!("aeroid run: {title}"));
    s.push_str(&crate::markdown::to_html(summary));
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
            let _ = writeln!(
                s,
                "<h3>{}</h3>\n{}",
                escape(h),
                crate::markdown::to_html(text)
            );
        }
        figures(&mut s, &c.svgs);
        let _ = writeln!(s, "<p><a href=\"#\">top</a></p>\n</section>");
    }
    let _ = writeln!(s, "</body>\n</html>");
    s
}

/// The page of `aeroid validate --plots DIR` (`DIR/report.html`): title
/// `aeroid validate: TITLE`, the validation's Markdown report rendered (its tables as
/// `<table>`) and the figures inline.
///
/// ```
/// let page = report::html::validate_page(
///     "row01",
///     "**PASSED**\n\n| Subject | Result |\n|---|---|\n| phugoid | PASS |\n",
///     &[("validation.svg".into(), "<svg width=\"2\"></svg>".into())],
/// );
/// assert!(page.contains("<title>aeroid validate: row01</title>"));
/// assert!(page.contains("<td>PASS</td>") && page.contains("<svg width=\"2\"></svg>"));
/// ```
pub fn validate_page(title: &str, report: &str, svgs: &[(String, String)]) -> String {
    let mut s = String::new();
    open_page(&mut s, &format!("aeroid validate: {title}"));
    s.push_str(&crate::markdown::to_html(report));
    figures(&mut s, svgs);
    let _ = writeln!(s, "</body>\n</html>");
    s
}
