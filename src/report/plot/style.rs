//! The pictures' visual vocabulary, shared by both pictures so a filter and a sensor model
//! look the same everywhere: **one hue per sensor model, one line style per filter**.
//!
//! Hues are from the Okabe-Ito palette (distinguishable with the common colour-vision
//! deficiencies): ship-mounted sensor blue, wake-following orange, cable model green; other
//! sensor models get the remaining Okabe-Ito hues. Filters: EKF solid, UKF dashed, then
//! dotted, dash-dot and long-dash. Names are matched case-insensitively; an unknown name gets
//! a style chosen by a fixed hash of the name, so it is the same in every picture.

use plotters::style::RGBColor;

/// Hue of the ship-mounted sensor model (Okabe-Ito blue).
pub const SHIP_BLUE: RGBColor = RGBColor(0x00, 0x72, 0xb2);
/// Hue of the wake-following sensor model (Okabe-Ito orange).
pub const WAKE_ORANGE: RGBColor = RGBColor(0xe6, 0x9f, 0x00);
/// Hue of the cable-model sensor (Okabe-Ito bluish green).
pub const CABLE_GREEN: RGBColor = RGBColor(0x00, 0x9e, 0x73);
/// Truth (target track, PCRLB): near black.
pub const TRUTH: RGBColor = RGBColor(0x20, 0x20, 0x20);
/// The towed cable in snapshots: mid grey.
pub const CABLE_GREY: RGBColor = RGBColor(0x8c, 0x8c, 0x8c);
/// Grid and frame lines.
pub const GRID: RGBColor = RGBColor(0xe4, 0xe4, 0xe4);
/// Axis lines and text.
pub const INK: RGBColor = RGBColor(0x30, 0x30, 0x30);

/// Hues for sensor models other than the three named ones (Okabe-Ito, without yellow).
const OTHER_HUES: [RGBColor; 4] = [
    RGBColor(0xcc, 0x79, 0xa7),
    RGBColor(0xd5, 0x5e, 0x00),
    RGBColor(0x56, 0xb4, 0xe9),
    RGBColor(0x7f, 0x5f, 0x3f),
];

/// Dash patterns (SVG `stroke-dasharray`) for filters after EKF (solid).
const DASHES: [&str; 4] = ["9 5", "2 4", "9 4 2 4", "16 6"];

/// FNV-1a of a lower-cased name: a fixed, platform-independent hash.
fn name_hash(name: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in name.to_ascii_lowercase().bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// The hue of a sensor model (`ship`, `wake`, `cable`, or any other name).
pub fn sensor_color(sensor: &str) -> RGBColor {
    match sensor.to_ascii_lowercase().as_str() {
        "ship" | "hull" => SHIP_BLUE,
        "wake" | "track" => WAKE_ORANGE,
        "cable" => CABLE_GREEN,
        other => OTHER_HUES[(name_hash(other) % OTHER_HUES.len() as u64) as usize],
    }
}

/// The dash pattern of a filter: `None` (solid) for EKF, dashed for UKF, and so on.
pub fn filter_dash(filter: &str) -> Option<&'static str> {
    match filter.to_ascii_lowercase().as_str() {
        "ekf" => None,
        "ukf" => Some(DASHES[0]),
        "ckf" => Some(DASHES[1]),
        "pf" => Some(DASHES[2]),
        "mpekf" => Some(DASHES[3]),
        other => Some(DASHES[(name_hash(other) % DASHES.len() as u64) as usize]),
    }
}

/// A name as a CSS class token: lower case, `[a-z0-9-]` only.
pub fn class_token(name: &str) -> String {
    let t: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '-'
            }
        })
        .collect();
    if t.is_empty() { "-".to_string() } else { t }
}

/// The class tokens naming one filter x sensor model series: `f-<filter> s-<sensor>`.
pub fn pair_class(filter: &str, sensor: &str) -> String {
    format!("f-{} s-{}", class_token(filter), class_token(sensor))
}

/// A filter or sensor name as written in labels: EKF, UKF, ... upper case when short.
pub fn display_filter(filter: &str) -> String {
    // Closed-loop rows of `mc --plan` come as "<filter>+plan".
    if let Some(base) = filter.strip_suffix("+plan") {
        return format!("{} planned", display_filter(base));
    }
    if filter.len() <= 5 && filter.chars().all(|c| c.is_ascii_alphanumeric()) {
        filter.to_ascii_uppercase()
    } else {
        filter.to_string()
    }
}

/// A sensor-position model as written in labels.
pub fn display_sensor(sensor: &str) -> String {
    match sensor.to_ascii_lowercase().as_str() {
        "ship" | "hull" => "ship-mounted".to_string(),
        "wake" | "track" => "wake-following".to_string(),
        "cable" => "cable model".to_string(),
        _ => sensor.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn named_styles_are_distinct_and_case_insensitive() {
        let hues = [
            sensor_color("ship"),
            sensor_color("wake"),
            sensor_color("cable"),
        ];
        assert_ne!(hues[0], hues[1]);
        assert_ne!(hues[1], hues[2]);
        assert_ne!(hues[0], hues[2]);
        assert_eq!(sensor_color("Cable"), CABLE_GREEN);
        assert_eq!(filter_dash("EKF"), None);
        assert!(filter_dash("ukf").is_some());
        assert_ne!(filter_dash("ukf"), filter_dash("ckf"));
        // Unknown names: a fixed choice.
        assert_eq!(
            sensor_color("cable-mismatch"),
            sensor_color("cable-mismatch")
        );
        assert_eq!(filter_dash("rpekf"), filter_dash("RPEKF"));
        assert_eq!(pair_class("UKF", "cable <x>"), "f-ukf s-cable--x-");
    }
}
