//! Rendered-image checks of the figures the commands write: every `<text>` of an SVG inside
//! its canvas (from the SVG's own coordinates, in its `viewBox`, the text's width measured
//! with the font the figures are laid out with, DejaVu Sans, `report::plot::text_width`),
//! and, when the machine has a browser (`/usr/bin/chromium`, Debian's package), a screenshot
//! of the SVG or page decoded (PNG, by miniz_oxide) and counted: it must have coloured pixels
//! (the data lines: axes, grid and text are grey), not only a white canvas.

use std::path::Path;

/// The value of attribute `name` in the tag text `tag` (`name="value"`).
fn attr<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let pat = format!(" {name}=\"");
    let k = tag.find(&pat)? + pat.len();
    let end = tag[k..].find('"')? + k;
    Some(&tag[k..end])
}

/// The `<svg>` element's tag text.
fn svg_tag(svg: &str) -> &str {
    let k = svg.find("<svg").expect("no <svg element");
    &svg[k..k + svg[k..].find('>').unwrap()]
}

/// The displayed size of an SVG document (`width`, `height` of its `<svg>` element).
pub fn svg_size(svg: &str) -> (f64, f64) {
    let tag = svg_tag(svg);
    let w = attr(tag, "width").unwrap().parse().unwrap();
    let h = attr(tag, "height").unwrap().parse().unwrap();
    (w, h)
}

/// The drawing coordinates' extent of an SVG document: its `viewBox` (origin 0, 0), else its
/// displayed size.
pub fn svg_view_box(svg: &str) -> (f64, f64) {
    match attr(svg_tag(svg), "viewBox") {
        Some(vb) => {
            let v: Vec<f64> = vb.split_whitespace().map(|x| x.parse().unwrap()).collect();
            assert_eq!(v.len(), 4, "viewBox {vb:?}");
            assert_eq!((v[0], v[1]), (0.0, 0.0), "viewBox {vb:?} not at the origin");
            (v[2], v[3])
        }
        None => svg_size(svg),
    }
}

/// One `<text>` element: its baseline point (moved by `dy`; `em`: font sizes, `ex`: half of
/// one; a label turned by 270 degrees: along x), font size, anchor, rotation, weight and
/// content (entities as written).
struct SvgText {
    x: f64,
    y: f64,
    font_size: f64,
    anchor: String,
    rotated: bool,
    bold: bool,
    content: String,
}

/// Every `<text>` element of `svg`.
fn texts(svg: &str) -> Vec<SvgText> {
    let mut out = Vec::new();
    let mut rest = svg;
    while let Some(k) = rest.find("<text") {
        let open_end = k + rest[k..].find('>').unwrap();
        let tag = &rest[k..open_end];
        let close = open_end + rest[open_end..].find("</text>").unwrap();
        let content = rest[open_end + 1..close].trim().to_string();
        let num = |n: &str| attr(tag, n).and_then(|v| v.parse::<f64>().ok());
        let fs = num("font-size").unwrap_or(16.0);
        let dy = attr(tag, "dy").map_or(0.0, |d| {
            if let Some(v) = d.strip_suffix("em") {
                v.parse::<f64>().unwrap() * fs
            } else if let Some(v) = d.strip_suffix("ex") {
                v.parse::<f64>().unwrap() * 0.5 * fs
            } else {
                d.parse::<f64>().unwrap()
            }
        });
        let rotated = attr(tag, "transform").is_some_and(|t| t.contains("rotate"));
        // Turned by 270 degrees, the text's "down" (its dy) is the canvas's +x.
        let (dx, dy) = if rotated { (dy, 0.0) } else { (0.0, dy) };
        out.push(SvgText {
            x: num("x").unwrap_or(0.0) + dx,
            y: num("y").unwrap_or(0.0) + dy,
            font_size: fs,
            anchor: attr(tag, "text-anchor").unwrap_or("start").to_string(),
            rotated,
            bold: attr(tag, "font-weight") == Some("bold"),
            content,
        });
        rest = &rest[close..];
    }
    out
}

/// The text an SVG text's content shows: the XML entities replaced by their characters.
pub fn unescape(s: &str) -> String {
    let mut out = String::new();
    let mut rest = s;
    while let Some(k) = rest.find('&') {
        out.push_str(&rest[..k]);
        let Some(end) = rest[k..].find(';') else {
            out.push_str(&rest[k..]);
            return out;
        };
        let entity = &rest[k + 1..k + end];
        let c = match entity {
            "amp" => Some('&'),
            "lt" => Some('<'),
            "gt" => Some('>'),
            "quot" => Some('"'),
            "apos" => Some('\''),
            e if e.starts_with("#x") => u32::from_str_radix(&e[2..], 16)
                .ok()
                .and_then(char::from_u32),
            e if e.starts_with('#') => e[1..].parse().ok().and_then(char::from_u32),
            _ => None,
        };
        out.push(c.unwrap_or('\u{fffd}'));
        rest = &rest[k + end + 1..];
    }
    out.push_str(rest);
    out
}

/// Asserts that every text of `svg` lies inside its canvas (the `viewBox`, to within 1
/// displayed pixel), its width measured with DejaVu Sans at its font size and weight (the
/// font the figures are laid out with); returns how many texts there are.
pub fn assert_text_inside_canvas(svg: &str, name: &str) -> usize {
    let (w, h) = svg_view_box(svg);
    let scale = w / svg_size(svg).0;
    let all = texts(svg);
    for t in &all {
        let (x, y, fs, rotated, content) = (&t.x, &t.y, t.font_size, &t.rotated, &t.content);
        let len = report::plot::text_width(&unescape(content), fs, t.bold);
        let (before, after) = match t.anchor.as_str() {
            "middle" => (len / 2.0, len / 2.0),
            "end" => (len, 0.0),
            _ => (0.0, len),
        };
        // A rotated (vertical) label runs along y.
        let (lo, hi, extent) = if *rotated {
            (y - after, y + before, h)
        } else {
            (x - before, x + after, w)
        };
        let slack = scale;
        assert!(
            lo >= -slack && hi <= extent + slack,
            "{name}: text {content:?} at ({x}, {y}), {len:.0} units long, leaves the {w} x {h} canvas"
        );
        // Across the text: a baseline's glyphs reach 0.8 of the font size above it and 0.2
        // below (a rotated label: its x, the glyphs' top towards -x).
        let (top, bottom, across_extent) = if *rotated {
            (x - 0.8 * fs, x + 0.2 * fs, w)
        } else {
            (y - 0.8 * fs, y + 0.2 * fs, h)
        };
        assert!(
            top >= -slack && bottom <= across_extent + slack,
            "{name}: text {content:?} at ({x}, {y}) outside the {w} x {h} canvas"
        );
    }
    all.len()
}

/// The contents of every `<text>` of `svg`.
pub fn text_contents(svg: &str) -> Vec<String> {
    texts(svg).into_iter().map(|t| t.content).collect()
}

/// A decoded 8-bit RGB or RGBA PNG: width, height, channels, pixels row by row.
pub struct Image {
    pub width: usize,
    pub height: usize,
    pub channels: usize,
    pub pixels: Vec<u8>,
}

impl Image {
    /// Pixels whose channels differ by more than 60 (coloured: not white, grey or black).
    pub fn coloured_pixels(&self) -> usize {
        self.pixels
            .chunks(self.channels)
            .filter(|p| {
                let (r, g, b) = (p[0] as i32, p[1] as i32, p[2] as i32);
                r.max(g).max(b) - r.min(g).min(b) > 60
            })
            .count()
    }

    /// Pixels that are not (nearly) white.
    pub fn non_white_pixels(&self) -> usize {
        self.pixels
            .chunks(self.channels)
            .filter(|p| p[0] < 235 || p[1] < 235 || p[2] < 235)
            .count()
    }
}

/// Decodes a non-interlaced 8-bit RGB/RGBA PNG (what Chromium's screenshots are).
pub fn decode_png(png: &[u8]) -> Image {
    assert!(png.starts_with(b"\x89PNG\r\n\x1a\n"), "not a PNG");
    let mut k = 8;
    let (mut width, mut height, mut channels) = (0, 0, 0);
    let mut idat = Vec::new();
    while k + 8 <= png.len() {
        let len = u32::from_be_bytes(png[k..k + 4].try_into().unwrap()) as usize;
        let kind = &png[k + 4..k + 8];
        let data = &png[k + 8..k + 8 + len];
        match kind {
            b"IHDR" => {
                width = u32::from_be_bytes(data[0..4].try_into().unwrap()) as usize;
                height = u32::from_be_bytes(data[4..8].try_into().unwrap()) as usize;
                assert_eq!(data[8], 8, "bit depth");
                channels = match data[9] {
                    2 => 3,
                    6 => 4,
                    c => panic!("PNG colour type {c}"),
                };
                assert_eq!(data[12], 0, "interlaced PNG");
            }
            b"IDAT" => idat.extend_from_slice(data),
            b"IEND" => break,
            _ => {}
        }
        k += 12 + len;
    }
    let raw = miniz_oxide::inflate::decompress_to_vec_zlib(&idat).expect("PNG data");
    let stride = width * channels;
    assert_eq!(raw.len(), height * (stride + 1), "PNG data length");
    let mut pixels = vec![0u8; height * stride];
    for row in 0..height {
        let filter = raw[row * (stride + 1)];
        let src = &raw[row * (stride + 1) + 1..(row + 1) * (stride + 1)];
        for i in 0..stride {
            let a = if i >= channels {
                pixels[row * stride + i - channels] as i32
            } else {
                0
            };
            let b = if row > 0 {
                pixels[(row - 1) * stride + i] as i32
            } else {
                0
            };
            let c = if row > 0 && i >= channels {
                pixels[(row - 1) * stride + i - channels] as i32
            } else {
                0
            };
            let pred = match filter {
                0 => 0,
                1 => a,
                2 => b,
                3 => (a + b) / 2,
                4 => {
                    let p = a + b - c;
                    let (pa, pb, pc) = ((p - a).abs(), (p - b).abs(), (p - c).abs());
                    if pa <= pb && pa <= pc {
                        a
                    } else if pb <= pc {
                        b
                    } else {
                        c
                    }
                }
                f => panic!("PNG filter {f}"),
            };
            pixels[row * stride + i] = (src[i] as i32 + pred) as u8;
        }
    }
    Image {
        width,
        height,
        channels,
        pixels,
    }
}

/// The browser the screenshot checks use, when the machine has it.
pub fn chromium() -> Option<&'static Path> {
    let p = Path::new("/usr/bin/chromium");
    if p.is_file() {
        Some(p)
    } else {
        eprintln!("no /usr/bin/chromium: the browser check is skipped (apt-get install chromium)");
        None
    }
}

/// A headless-Chromium screenshot of `file` (an SVG or an HTML page) in a window of
/// `width` x `height` pixels, decoded; `None` without a browser.
pub fn screenshot(file: &Path, width: u32, height: u32) -> Option<Image> {
    let chromium = chromium()?;
    let dir = tempfile::tempdir().unwrap();
    let shot = dir.path().join("shot.png");
    let profile = dir.path().join("profile");
    let out = std::process::Command::new(chromium)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--hide-scrollbars",
        ])
        .arg(format!("--window-size={width},{height}"))
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(format!("--screenshot={}", shot.display()))
        .arg(format!("file://{}", file.canonicalize().unwrap().display()))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    Some(decode_png(&std::fs::read(&shot).unwrap()))
}

/// The rendered-image check of one SVG figure: its texts inside the canvas, at least
/// `min_texts` of them, and (with a browser) a screenshot with coloured data lines of at
/// least `min_coloured` pixels.
pub fn check_svg_figure(path: &Path, min_texts: usize, min_coloured: usize) {
    let svg = std::fs::read_to_string(path).unwrap();
    let name = path.display().to_string();
    let n = assert_text_inside_canvas(&svg, &name);
    assert!(n >= min_texts, "{name}: {n} texts, expected {min_texts}");
    let (w, h) = svg_size(&svg);
    if let Some(img) = screenshot(path, w as u32, h as u32) {
        let coloured = img.coloured_pixels();
        assert!(
            coloured >= min_coloured,
            "{name}: {coloured} coloured pixels in the {} x {} screenshot: no data drawn?",
            img.width,
            img.height
        );
        assert!(
            img.non_white_pixels() > coloured,
            "{name}: no axes or text?"
        );
    }
}

#[test]
fn design_plots_render_every_figure_with_its_text_inside_the_canvas() {
    let dir = tempfile::tempdir().unwrap();
    let out = std::process::Command::new(crate::support::BIN)
        .current_dir(crate::support::repo())
        .args(["design", "configs/campaigns/table1.toml", "--plots"])
        .arg(dir.path())
        .output()
        .unwrap();
    crate::support::assert_success(&out);
    let mut n = 0;
    for e in std::fs::read_dir(dir.path()).unwrap() {
        let p = e.unwrap().path();
        if p.extension().and_then(|x| x.to_str()) == Some("svg") {
            check_svg_figure(&p, 5, 100);
            n += 1;
        }
    }
    assert!(n >= 5, "{n} figures");
}

#[test]
fn a_text_past_the_canvas_edge_fails_the_check_by_its_measured_width() {
    // 100 units wide at 4 units per pixel; "MMMM" at font-size 20 is 69 units long.
    let svg = |x: f64| {
        format!(
            "<svg width=\"25\" height=\"25\" viewBox=\"0 0 100 100\"><text x=\"{x}\" y=\"50\" font-size=\"20\">MMMM</text></svg>"
        )
    };
    assert_eq!(assert_text_inside_canvas(&svg(30.0), "fits"), 1);
    let past = std::panic::catch_unwind(|| assert_text_inside_canvas(&svg(40.0), "past"));
    assert!(past.is_err(), "69 units from x = 40 end at 109 > 100 + 4");
}
