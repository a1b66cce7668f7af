//! The one font every picture uses, embedded so that nothing depends on system fonts.

use plotters::style::{FontStyle, register_font};

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// The family name pictures ask for.
pub const FAMILY: &str = "sans-serif";

/// Makes the embedded font available under [`FAMILY`]; registering again is harmless.
pub fn register() -> bool {
    register_font(FAMILY, FontStyle::Normal, FONT).is_ok()
}
