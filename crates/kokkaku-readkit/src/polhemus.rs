//! What the Polhemus dialects share: the FASTRAK output list (`O station,item,item,…`: which
//! items a record carries, in order), the guess of the length unit when none is said, the
//! device's source frame and the `rate` reader option.

use std::collections::BTreeMap;

use glam::DQuat;
use kokkaku_model::{AxisConvention, LengthUnit, SourceFrame};

/// One item of an output list.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Item {
    /// Items 0 / 50: one space.
    Space,
    /// Items 1 / 51: CR LF (ends a record).
    Crlf,
    /// Item 2 / 52: x, y, z position.
    Position,
    /// Item 3 / 53: relative movement x, y, z (read and not kept).
    Relative,
    /// Item 4 / 54: azimuth, elevation, roll in degrees.
    Euler,
    /// Items 5–7 / 55–57: one row of the attitude matrix (the X, Y or Z components of the
    /// sensor's x, y and z axes).
    Cosines(u8),
    /// Item 11 / 61: quaternion q0 (scalar) … q3.
    Quaternion,
    /// Item 16 / 66: stylus switch, one character.
    Stylus,
}

/// An item with its precision: `extended` for the 50+ codes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ListItem {
    /// What the item carries.
    pub item: Item,
    /// `true` for the extended-precision codes (50 and up).
    pub extended: bool,
}

impl Item {
    /// How many numbers the item carries.
    pub fn values(self) -> usize {
        match self {
            Item::Space | Item::Crlf | Item::Stylus => 0,
            Item::Position | Item::Relative | Item::Euler | Item::Cosines(_) => 3,
            Item::Quaternion => 4,
        }
    }

    /// The item code in original precision.
    pub fn code(self) -> u32 {
        match self {
            Item::Space => 0,
            Item::Crlf => 1,
            Item::Position => 2,
            Item::Relative => 3,
            Item::Euler => 4,
            Item::Cosines(r) => 5 + u32::from(r),
            Item::Quaternion => 11,
            Item::Stylus => 16,
        }
    }
}

impl ListItem {
    /// The item of a FASTRAK item code.
    pub fn from_code(code: u32) -> Option<ListItem> {
        let (base, extended) = if code >= 50 {
            (code - 50, true)
        } else {
            (code, false)
        };
        let item = match base {
            0 => Item::Space,
            1 => Item::Crlf,
            2 => Item::Position,
            3 => Item::Relative,
            4 => Item::Euler,
            5..=7 => Item::Cosines((base - 5) as u8),
            11 => Item::Quaternion,
            16 => Item::Stylus,
            _ => return None,
        };
        Some(ListItem { item, extended })
    }

    /// The code of this item.
    pub fn code(self) -> u32 {
        self.item.code() + if self.extended { 50 } else { 0 }
    }
}

/// Parses `2,4,1` (commas, blanks or semicolons between codes).
pub fn parse_list(text: &str) -> Result<Vec<ListItem>, String> {
    let mut out = Vec::new();
    for word in text.split([',', ' ', ';', '\t']).filter(|w| !w.is_empty()) {
        let code: u32 = word
            .parse()
            .map_err(|_| format!("output list item `{word}` is not a number"))?;
        let item = ListItem::from_code(code)
            .ok_or_else(|| format!("output list item {code} is not one this reader knows"))?;
        out.push(item);
    }
    if out.is_empty() {
        return Err("the output list is empty".into());
    }
    Ok(out)
}

/// The list as the device command writes it: `2,4,1`.
pub fn list_text(list: &[ListItem]) -> String {
    list.iter()
        .map(|i| i.code().to_string())
        .collect::<Vec<_>>()
        .join(",")
}

/// The lists a record of `n` numbers most likely carries, in the order the reader tries them;
/// position first, then Euler angles, quaternion or the attitude matrix.
pub fn lists_for_count(n: usize) -> &'static [&'static [Item]] {
    use Item::{Cosines, Euler, Position, Quaternion};
    match n {
        3 => &[&[Position]],
        4 => &[&[Quaternion]],
        6 => &[&[Position, Euler]],
        7 => &[&[Position, Quaternion]],
        10 => &[
            &[Position, Euler, Quaternion],
            &[Position, Quaternion, Euler],
        ],
        12 => &[&[Position, Cosines(0), Cosines(1), Cosines(2)]],
        15 => &[&[Position, Euler, Cosines(0), Cosines(1), Cosines(2)]],
        _ => &[],
    }
}

/// The length unit a `units` reader option names (`in`, `inch`, `cm`, `centimetres`, …, any
/// case), or `None`.
///
/// ```
/// use kokkaku_model::LengthUnit;
/// use kokkaku_readkit::polhemus::units_option;
///
/// assert_eq!(units_option(" CM "), Some(LengthUnit::Centimetres));
/// assert_eq!(units_option("mm"), None);
/// ```
pub fn units_option(value: &str) -> Option<LengthUnit> {
    match value.trim().to_ascii_lowercase().as_str() {
        "in" | "inch" | "inches" => Some(LengthUnit::Inches),
        "cm" | "centimetre" | "centimetres" | "centimeter" | "centimeters" => {
            Some(LengthUnit::Centimetres)
        }
        _ => None,
    }
}

/// The Polhemus source frame (x forward, y right, z down) in `unit`; `declared` when the file
/// said the unit.
pub fn source_frame(unit: LengthUnit, declared: bool) -> SourceFrame {
    SourceFrame {
        unit,
        axes: AxisConvention::TRACKER_Z_DOWN,
        declared,
        description: "x forward, y right, z down (Polhemus source frame)".into(),
    }
}

/// The `rate` reader option (hertz) among a read's `params`: `Ok(None)` when not given, the
/// message for the reader's diagnostic when it is not a positive finite number. The streams
/// themselves carry no rate.
///
/// ```
/// use std::collections::BTreeMap;
/// use kokkaku_readkit::polhemus::rate_option;
///
/// let mut p = BTreeMap::new();
/// assert_eq!(rate_option(&p), Ok(None));
/// p.insert("rate".to_owned(), " 120 ".to_owned());
/// assert_eq!(rate_option(&p), Ok(Some(120.0)));
/// p.insert("rate".to_owned(), "-3".to_owned());
/// assert!(rate_option(&p).is_err());
/// ```
pub fn rate_option(params: &BTreeMap<String, String>) -> Result<Option<f64>, String> {
    params
        .get("rate")
        .map(|r| {
            r.trim()
                .parse::<f64>()
                .ok()
                .filter(|r| r.is_finite() && *r > 0.0)
                .ok_or_else(|| format!("reader option rate={r}: expected hertz"))
        })
        .transpose()
}

/// The length unit of a take whose positions reach `reach` (the largest coordinate magnitude,
/// in file units) when neither the file nor an option says it, and the note saying why:
/// inches, the Polhemus default, unless the take then spans more than 3 m and fits in
/// centimetres. `default_name` names the default in the note (`the FASTRAK default`).
///
/// ```
/// use kokkaku_model::LengthUnit;
/// use kokkaku_readkit::polhemus::plausible_unit;
///
/// assert_eq!(plausible_unit(40.0, "the FASTRAK default").0, LengthUnit::Inches);
/// assert_eq!(plausible_unit(250.0, "the FASTRAK default").0, LengthUnit::Centimetres);
/// ```
pub fn plausible_unit(reach: f64, default_name: &str) -> (LengthUnit, String) {
    if reach > 118.0 && reach <= 600.0 {
        (
            LengthUnit::Centimetres,
            format!(
                "no units said: positions reach {reach:.1}, beyond 3 m in inches, so centimetres were assumed (`--reader-opt units=in` to override)"
            ),
        )
    } else {
        (
            LengthUnit::Inches,
            format!(
                "no units said: inches assumed ({default_name}; positions reach {reach:.1}); `--reader-opt units=cm` to override"
            ),
        )
    }
}

/// A decoded orientation made unit, and whether it is sane: finite, with a length in
/// `[0.5, 2)` — a quaternion or matrix from the tracker is unit to its print precision, so one
/// far off is a damaged record, and the sample is marked not sane (identity in its place)
/// rather than turned into a guess. Every Polhemus reader applies this one rule.
///
/// ```
/// use glam::DQuat;
/// use kokkaku_readkit::polhemus::sane_orientation;
///
/// assert_eq!(sane_orientation(DQuat::from_xyzw(0.0, 0.0, 0.0, 1.1)), (DQuat::IDENTITY, true));
/// assert_eq!(sane_orientation(DQuat::from_xyzw(0.0, 0.0, 0.0, 0.1)), (DQuat::IDENTITY, false));
/// assert!(!sane_orientation(DQuat::from_xyzw(f64::NAN, 0.0, 0.0, 1.0)).1);
/// ```
#[inline]
pub fn sane_orientation(q: DQuat) -> (DQuat, bool) {
    let len = q.length();
    if q.is_finite() && (0.5..2.0).contains(&len) {
        (q * len.recip(), true)
    } else {
        (DQuat::IDENTITY, false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_parse_and_print() {
        let l = parse_list("2,54, 1").unwrap();
        assert_eq!(l.len(), 3);
        assert!(l[1].extended && l[1].item == Item::Euler);
        assert_eq!(list_text(&l), "2,54,1");
        assert!(parse_list("2,9").is_err());
        assert!(parse_list("x").is_err());
        assert!(parse_list("").is_err());
    }

    #[test]
    fn counts_map_to_lists() {
        assert_eq!(lists_for_count(6)[0], &[Item::Position, Item::Euler]);
        assert!(lists_for_count(5).is_empty());
    }
}
