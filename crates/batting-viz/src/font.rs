//! The bundled font: DejaVu Sans (Bitstream Vera licence, `assets/DejaVuSans-LICENSE.txt`).
//!
//! Plotters draws PNG text with `ab_glyph` from fonts registered here, never from the system,
//! so a PNG is the same on every machine. SVG text stays `<text>` (searchable, selectable);
//! [`svg_font_style`] embeds the same font in the SVG so that viewers render it identically.

use std::sync::OnceLock;

/// The family name every text style of this crate uses.
pub const FONT_FAMILY: &str = "DejaVu Sans";

/// The TrueType file, compiled into the binary.
pub static FONT_BYTES: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

static REGISTERED: OnceLock<bool> = OnceLock::new();

/// Register the bundled font with plotters (once per process) under [`FONT_FAMILY`] and the
/// generic names plotters falls back to. Returns whether the font could be read.
pub fn register() -> bool {
    *REGISTERED.get_or_init(|| {
        use plotters::style::{register_font, FontStyle};
        let mut ok = true;
        for name in [FONT_FAMILY, "sans-serif", "serif", "monospace"] {
            for style in [FontStyle::Normal, FontStyle::Bold, FontStyle::Italic] {
                ok &= register_font(name, style, FONT_BYTES).is_ok();
            }
        }
        ok
    })
}

/// A `<style>` element embedding the bundled font as a data URI and making every `<text>` use it.
pub fn svg_font_style() -> String {
    format!(
        "<style>@font-face{{font-family:'{FONT_FAMILY}';src:url(data:font/ttf;base64,{})format('truetype');}}text{{font-family:'{FONT_FAMILY}';}}</style>",
        base64(FONT_BYTES)
    )
}

/// Standard base64 (RFC 4648) with padding.
pub fn base64(bytes: &[u8]) -> String {
    const TABLE: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            chunk.get(1).copied().unwrap_or(0),
            chunk.get(2).copied().unwrap_or(0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(TABLE[((n >> (18 - 6 * k)) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_rfc4648_vectors() {
        for (input, expected) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(input.as_bytes()), expected);
        }
    }

    #[test]
    fn bundled_font_registers() {
        assert!(register());
    }
}
