//! The embedded font: DejaVu Sans (regular and bold, crates/report/fonts, Bitstream Vera
//! licence in LICENSE-DejaVu.txt) measures every text of a figure, and plotters lays its
//! labels out with the same metrics (registered under [`FAMILY`] through plotters'
//! `ab_glyph` feature). The SVG names the family (`DejaVu Sans, sans-serif`); it does not
//! embed the font, so a browser without DejaVu Sans draws a sans-serif of its own (DejaVu
//! Sans is among the widest, so text measured with it still fits).

use ab_glyph::{Font, FontRef};
use std::sync::OnceLock;

/// The font family written into the SVG and under which the font is registered.
pub const FAMILY: &str = "DejaVu Sans, sans-serif";

/// DejaVu Sans 2.37, regular.
static REGULAR: &[u8] = include_bytes!("../../fonts/DejaVuSans.ttf");
/// DejaVu Sans 2.37, bold.
static BOLD: &[u8] = include_bytes!("../../fonts/DejaVuSans-Bold.ttf");

/// The parsed fonts (regular, bold); `None` if the bundled files do not parse (they do: a
/// test checks it), in which case widths fall back to 0.62 of the font size per character.
fn fonts() -> Option<&'static (FontRef<'static>, FontRef<'static>)> {
    static FONTS: OnceLock<Option<(FontRef<'static>, FontRef<'static>)>> = OnceLock::new();
    FONTS
        .get_or_init(|| {
            Some((
                FontRef::try_from_slice(REGULAR).ok()?,
                FontRef::try_from_slice(BOLD).ok()?,
            ))
        })
        .as_ref()
}

/// Registers the fonts with plotters once; `false` if plotters refused them.
pub(crate) fn register() -> bool {
    static DONE: OnceLock<bool> = OnceLock::new();
    *DONE.get_or_init(|| {
        use plotters::style::{register_font, FontStyle};
        register_font(FAMILY, FontStyle::Normal, REGULAR).is_ok()
            && register_font(FAMILY, FontStyle::Bold, BOLD).is_ok()
    })
}

/// The advance width, in pixels, of `text` set in DejaVu Sans at a font size (em) of
/// `font_size` pixels (the SVG `font-size`), with the font's kerning; `bold` for the bold
/// face. This is the width a browser gives the text in DejaVu Sans.
pub fn text_width(text: &str, font_size: f64, bold: bool) -> f64 {
    let Some((regular, bold_face)) = fonts() else {
        return 0.62 * font_size * text.chars().count() as f64;
    };
    let font = if bold { bold_face } else { regular };
    let upem = f64::from(font.units_per_em().unwrap_or(2048.0));
    let mut units = 0.0f64;
    let mut prev = None;
    for c in text.chars() {
        let id = font.glyph_id(c);
        if let Some(p) = prev {
            units += f64::from(font.kern_unscaled(p, id));
        }
        units += f64::from(font.h_advance_unscaled(id));
        prev = Some(id);
    }
    units * font_size / upem
}

/// `text`, or its longest prefix followed by `…` whose [`text_width`] is at most `max_px`
/// (at least the ellipsis alone).
pub fn fit_text(text: &str, font_size: f64, bold: bool, max_px: f64) -> String {
    if text_width(text, font_size, bold) <= max_px {
        return text.to_string();
    }
    let chars: Vec<char> = text.chars().collect();
    // Binary search on the prefix length: widths grow with it (advances are positive).
    let (mut lo, mut hi) = (0usize, chars.len());
    while lo < hi {
        let mid = (lo + hi).div_ceil(2);
        let cand: String = chars[..mid].iter().collect::<String>() + "…";
        if text_width(&cand, font_size, bold) <= max_px {
            lo = mid;
        } else {
            hi = mid - 1;
        }
    }
    let kept: String = chars[..lo].iter().collect();
    kept.trim_end().to_string() + "…"
}
