//! Markdown to HTML for the subset aeroid's reports are written in (the HTML pages of
//! [`crate::html`]): ATX headings (`#` to `######`), pipe tables (a header row, a delimiter
//! row of `---`, `:---`, `---:` or `:---:` cells giving each column's alignment, then body
//! rows; a `|` inside a cell is written `\|`), bulleted (`-`, `*`) and numbered (`1.`) lists,
//! block quotes (`>`), fenced code blocks (```` ``` ````), horizontal rules (`---` alone, not
//! under a table), and paragraphs (consecutive lines). Inline: `` `code` ``, `**strong**`,
//! `*emphasis*` (asterisks only: the underscores of parameter names like `M_alpha` stay as
//! they are) and `[text](url)` links. Everything else is text, HTML-escaped: the output never
//! carries markup the input did not ask for in this syntax.

use crate::html::escape;
use std::fmt::Write as _;

/// A table cell's alignment, from its delimiter cell.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Align {
    None,
    Left,
    Right,
    Center,
}

/// The cells of a table row (`| a | b |`, the outer pipes optional; `\|` is a literal pipe).
fn cells(line: &str) -> Vec<String> {
    let t = line.trim();
    let t = t.strip_prefix('|').unwrap_or(t);
    let t = if t.ends_with('|') && !t.ends_with("\\|") {
        &t[..t.len() - 1]
    } else {
        t
    };
    let mut out = vec![String::new()];
    let mut chars = t.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '\\' if chars.peek() == Some(&'|') => {
                chars.next();
                out.last_mut().unwrap().push('|');
            }
            '|' => out.push(String::new()),
            c => out.last_mut().unwrap().push(c),
        }
    }
    out.iter().map(|c| c.trim().to_string()).collect()
}

/// The alignments of a delimiter row, or `None` when `line` is not one.
fn delimiter(line: &str) -> Option<Vec<Align>> {
    if !line.contains('-') || !line.trim().starts_with('|') && !line.contains('|') {
        return None;
    }
    cells(line)
        .iter()
        .map(|c| {
            let left = c.starts_with(':');
            let right = c.ends_with(':');
            let dashes = c.trim_matches(':');
            if dashes.is_empty() || !dashes.chars().all(|ch| ch == '-') {
                return None;
            }
            Some(match (left, right) {
                (true, true) => Align::Center,
                (true, false) => Align::Left,
                (false, true) => Align::Right,
                (false, false) => Align::None,
            })
        })
        .collect()
}

/// The inline markup of one line or cell: code spans, strong, emphasis, links; the rest
/// escaped.
pub fn inline(text: &str) -> String {
    let mut out = String::new();
    let chars: Vec<char> = text.chars().collect();
    let mut i = 0;
    let mut strong = false;
    let mut em = false;
    let find = |from: usize, pat: &[char]| -> Option<usize> {
        (from..chars.len().saturating_sub(pat.len() - 1)).find(|&k| chars[k..].starts_with(pat))
    };
    while i < chars.len() {
        let c = chars[i];
        match c {
            '`' => {
                if let Some(end) = find(i + 1, &['`']) {
                    let code: String = chars[i + 1..end].iter().collect();
                    let _ = write!(out, "<code>{}</code>", escape(&code));
                    i = end + 1;
                    continue;
                }
                out.push('`');
            }
            '*' if chars.get(i + 1) == Some(&'*') => {
                let closing_exists = strong || find(i + 2, &['*', '*']).is_some();
                if closing_exists {
                    out.push_str(if strong { "</strong>" } else { "<strong>" });
                    strong = !strong;
                } else {
                    out.push_str("**");
                }
                i += 2;
                continue;
            }
            '*' => {
                let next_is_text = chars.get(i + 1).is_some_and(|n| !n.is_whitespace());
                if em {
                    out.push_str("</em>");
                    em = false;
                } else if next_is_text && find(i + 1, &['*']).is_some() {
                    out.push_str("<em>");
                    em = true;
                } else {
                    out.push('*');
                }
            }
            '[' => {
                let link = find(i + 1, &[']', '(']).and_then(|mid| {
                    let end = find(mid + 2, &[')'])?;
                    let label: String = chars[i + 1..mid].iter().collect();
                    let url: String = chars[mid + 2..end].iter().collect();
                    (!label.contains('[') && !url.contains(' ')).then_some((label, url, end))
                });
                if let Some((label, url, end)) = link {
                    let _ = write!(out, "<a href=\"{}\">{}</a>", escape(&url), inline(&label));
                    i = end + 1;
                    continue;
                }
                out.push('[');
            }
            c => out.push_str(&escape(&c.to_string())),
        }
        i += 1;
    }
    if em {
        out.push_str("</em>");
    }
    if strong {
        out.push_str("</strong>");
    }
    out
}

/// Which list a line opens, and the item's text.
fn list_item(line: &str) -> Option<(&'static str, &str)> {
    let t = line.trim_start();
    if let Some(rest) = t.strip_prefix("- ").or_else(|| t.strip_prefix("* ")) {
        return Some(("ul", rest));
    }
    let digits = t.chars().take_while(char::is_ascii_digit).count();
    if digits > 0 {
        if let Some(rest) = t[digits..].strip_prefix(". ") {
            return Some(("ol", rest));
        }
    }
    None
}

/// `# Title` -> `(1, "Title")`.
fn heading(line: &str) -> Option<(usize, &str)> {
    let level = line.chars().take_while(|&c| c == '#').count();
    if (1..=6).contains(&level) {
        let rest = &line[level..];
        if rest.is_empty() || rest.starts_with(' ') {
            return Some((level, rest.trim().trim_end_matches('#').trim_end()));
        }
    }
    None
}

/// The HTML of a Markdown document (the subset of the module's documentation).
///
/// ```
/// let html = report::markdown::to_html(
///     "# Report `a<b>`\n\nText with **bold** and M_alpha.\n\n| p | v |\n|---|---:|\n| M_q | -1.2 |\n",
/// );
/// assert!(html.contains("<h1>Report <code>a&lt;b&gt;</code></h1>"));
/// assert!(html.contains("<p>Text with <strong>bold</strong> and M_alpha.</p>"));
/// assert!(html.contains("<th>p</th>"));
/// assert!(html.contains("<td style=\"text-align:right\">-1.2</td>"));
/// ```
pub fn to_html(md: &str) -> String {
    let lines: Vec<&str> = md.lines().collect();
    let mut out = String::new();
    let mut para: Vec<&str> = Vec::new();
    let flush = |para: &mut Vec<&str>, out: &mut String| {
        if !para.is_empty() {
            let text: Vec<String> = para.iter().map(|l| inline(l.trim())).collect();
            let _ = writeln!(out, "<p>{}</p>", text.join("\n"));
            para.clear();
        }
    };
    let mut i = 0;
    while i < lines.len() {
        let line = lines[i];
        let t = line.trim();
        if t.is_empty() {
            flush(&mut para, &mut out);
            i += 1;
            continue;
        }
        if t.starts_with("```") {
            flush(&mut para, &mut out);
            let mut code = String::new();
            i += 1;
            while i < lines.len() && !lines[i].trim_start().starts_with("```") {
                code.push_str(lines[i]);
                code.push('\n');
                i += 1;
            }
            let _ = writeln!(out, "<pre><code>{}</code></pre>", escape(&code));
            i += 1;
            continue;
        }
        if let Some((level, text)) = heading(t) {
            flush(&mut para, &mut out);
            let _ = writeln!(out, "<h{level}>{}</h{level}>", inline(text));
            i += 1;
            continue;
        }
        // A table: a row with pipes followed by a delimiter row.
        if t.contains('|') && i + 1 < lines.len() {
            if let Some(align) = delimiter(lines[i + 1]) {
                flush(&mut para, &mut out);
                let style = |k: usize| match align.get(k).copied().unwrap_or(Align::None) {
                    Align::None => "",
                    Align::Left => " style=\"text-align:left\"",
                    Align::Right => " style=\"text-align:right\"",
                    Align::Center => " style=\"text-align:center\"",
                };
                let _ = writeln!(out, "<table>\n<thead>\n<tr>");
                for (k, c) in cells(t).iter().enumerate() {
                    let _ = writeln!(out, "<th{}>{}</th>", style(k), inline(c));
                }
                let _ = writeln!(out, "</tr>\n</thead>\n<tbody>");
                i += 2;
                while i < lines.len() && lines[i].contains('|') && !lines[i].trim().is_empty() {
                    let _ = writeln!(out, "<tr>");
                    for (k, c) in cells(lines[i]).iter().enumerate() {
                        let _ = writeln!(out, "<td{}>{}</td>", style(k), inline(c));
                    }
                    let _ = writeln!(out, "</tr>");
                    i += 1;
                }
                let _ = writeln!(out, "</tbody>\n</table>");
                continue;
            }
        }
        if t.chars().all(|c| c == '-') && t.len() >= 3 {
            flush(&mut para, &mut out);
            let _ = writeln!(out, "<hr>");
            i += 1;
            continue;
        }
        if let Some(rest) = t.strip_prefix('>') {
            flush(&mut para, &mut out);
            let mut quoted = vec![rest.trim_start()];
            i += 1;
            while i < lines.len() {
                match lines[i].trim().strip_prefix('>') {
                    Some(r) => quoted.push(r.trim_start()),
                    None => break,
                }
                i += 1;
            }
            let _ = writeln!(
                out,
                "<blockquote>\n{}</blockquote>",
                to_html(&quoted.join("\n"))
            );
            continue;
        }
        if let Some((kind, _)) = list_item(t) {
            flush(&mut para, &mut out);
            let _ = writeln!(out, "<{kind}>");
            while i < lines.len() {
                match list_item(lines[i]) {
                    Some((k, text)) if k == kind => {
                        let mut item = inline(text.trim());
                        i += 1;
                        // Continuation lines (indented, not a new item).
                        while i < lines.len()
                            && lines[i].starts_with("  ")
                            && !lines[i].trim().is_empty()
                            && list_item(lines[i]).is_none()
                        {
                            item.push('\n');
                            item.push_str(&inline(lines[i].trim()));
                            i += 1;
                        }
                        let _ = writeln!(out, "<li>{item}</li>");
                    }
                    _ => break,
                }
            }
            let _ = writeln!(out, "</{kind}>");
            continue;
        }
        para.push(line);
        i += 1;
    }
    flush(&mut para, &mut out);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pipe_table_becomes_a_table_with_its_alignments_and_escaped_cells() {
        let h = to_html("| id | value |\n|:---|---:|\n| a<b | 1 \\| 2 |\n| c | **3** |\n");
        assert!(h.starts_with("<table>"), "{h}");
        assert!(h.contains("<th style=\"text-align:left\">id</th>"), "{h}");
        assert!(
            h.contains("<td style=\"text-align:left\">a&lt;b</td>"),
            "{h}"
        );
        assert!(
            h.contains("<td style=\"text-align:right\">1 | 2</td>"),
            "{h}"
        );
        assert!(h.contains("<strong>3</strong>"), "{h}");
        assert_eq!(h.matches("<tr>").count(), 3);
        assert_eq!(
            h.matches('|').count(),
            1,
            "only the escaped pipe is left: {h}"
        );
    }

    #[test]
    fn headings_lists_quotes_code_and_paragraphs() {
        let md = "# Title\n\n## Case `row01`\n\nline one\nline two\n\n- a\n- b *c*\n\n1. x\n2. y\n\n> warning: M_q <0\n\n```\nraw <x> | y\n```\n---\n";
        let h = to_html(md);
        assert!(
            h.contains("<h1>Title</h1>\n<h2>Case <code>row01</code></h2>"),
            "{h}"
        );
        assert!(h.contains("<p>line one\nline two</p>"), "{h}");
        assert!(
            h.contains("<ul>\n<li>a</li>\n<li>b <em>c</em></li>\n</ul>"),
            "{h}"
        );
        assert!(h.contains("<ol>\n<li>x</li>\n<li>y</li>\n</ol>"), "{h}");
        assert!(
            h.contains("<blockquote>\n<p>warning: M_q &lt;0</p>\n</blockquote>"),
            "{h}"
        );
        assert!(
            h.contains("<pre><code>raw &lt;x&gt; | y\n</code></pre>"),
            "{h}"
        );
        assert!(h.contains("<hr>"), "{h}");
        assert!(!h.contains("<table>"), "{h}");
    }

    #[test]
    fn underscores_and_lone_asterisks_stay_text_and_markup_is_never_invented() {
        let h = inline("M_alpha_dot * 2 and a_b_c, <script>, [x](y z)");
        assert_eq!(
            h, "M_alpha_dot * 2 and a_b_c, &lt;script&gt;, [x](y z)",
            "{h}"
        );
        assert_eq!(inline("[doc](a.md)"), "<a href=\"a.md\">doc</a>");
        assert_eq!(inline("**open"), "**open");
    }
}
