//! Colours of the recording: one per method in every view, lighter shades for
//! per-seed curves, scene colours converted for display, rank colours for the most
//! salient memory dimensions.

use super::Rgb;
use crate::method::Method;

/// Colour of each method in every view (the paper's figure 4: PG orange, AMR-PG blue).
pub fn method_color(m: Method) -> Rgb {
    match m {
        Method::Pg => [235, 130, 30],
        Method::Amr => [40, 110, 230],
    }
}

/// Colour of a pruned policy (purple, apart from both methods' colours).
pub const PRUNED_COLOR: Rgb = [150, 80, 200];

/// Colour of a pruned policy after fine-tuning (teal).
pub const TUNED_COLOR: Rgb = [0, 160, 140];

/// A lighter shade of a colour, for the per-seed curves behind the mean.
pub fn faded(c: Rgb) -> Rgb {
    c.map(|v| ((v as u16 + 2 * 255) / 3) as u8)
}

/// A scene colour (components in 0..1, as the sensor sees it) for display.
pub fn display(c: [f32; 3]) -> Rgb {
    c.map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8)
}

/// Line colours of the most salient memory dimensions, by rank.
pub const SALIENT_COLORS: [Rgb; 4] = [
    [230, 80, 80],
    [80, 200, 120],
    [90, 150, 250],
    [230, 190, 60],
];
