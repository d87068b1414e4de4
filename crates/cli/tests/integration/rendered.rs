//! Rendered-image checks of the figures the commands write: every `<text>` of an SVG inside
//! its canvas (from the SVG's own coordinates, with a generous estimate of the text's width),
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

/// The canvas size of an SVG document (`width`, `height` of its `<svg>` element).
pub fn svg_size(svg: &str) -> (f64, f64) {
    let k = svg.find("<svg").expect("no <svg element");
    let tag = &svg[k..k + svg[k..].find('>').unwrap()];
    let w = attr(tag, "width").unwrap().parse().unwrap();
    let h = attr(tag, "height").unwrap().parse().unwrap();
    (w, h)
}

/// Every `<text>` element of `svg` as `(x, y, font size, anchor, rotated, content)`, the
/// point moved by `dy` (`em`: font sizes, `ex`: half of one) onto the baseline (a label
/// turned by 270 degrees: along x).
fn texts(svg: &str) -> Vec<(f64, f64, f64, String, bool, String)> {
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
        out.push((
            num("x").unwrap_or(0.0) + dx,
            num("y").unwrap_or(0.0) + dy,
            fs,
            attr(tag, "text-anchor").unwrap_or("start").to_string(),
            rotated,
            content,
        ));
        rest = &rest[close..];
    }
    out
}

/// The number of characters a text shows (entities count as one).
fn shown_chars(s: &str) -> usize {
    let mut n = 0;
    let mut in_entity = false;
    for c in s.chars() {
        match c {
            '&' => in_entity = true,
            ';' if in_entity => {
                in_entity = false;
                n += 1
            }
            _ if in_entity => {}
            _ => n += 1,
        }
    }
    n
}

/// Asserts that every text of `svg` lies inside its canvas, its width taken as 0.55 of the
/// font size per character (sans-serif averages about 0.5); returns how many texts there are.
pub fn assert_text_inside_canvas(svg: &str, name: &str) -> usize {
    let (w, h) = svg_size(svg);
    let all = texts(svg);
    for (x, y, fs, anchor, rotated, content) in &all {
        let len = 0.55 * fs * shown_chars(content) as f64;
        let (before, after) = match anchor.as_str() {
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
        let slack = 2.0;
        assert!(
            lo >= -slack && hi <= extent + slack,
            "{name}: text {content:?} at ({x}, {y}), about {len:.0} px long, leaves the {w} x {h} canvas"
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
    texts(svg).into_iter().map(|t| t.5).collect()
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
