//! Writing a [`Recording`] as BVA, so that [`BvaReader`](crate::BvaReader) reads it back.

use std::fmt::Write as _;

use kokkaku_model::{AxisConvention, EulerOrder, LengthUnit, Recording, WriteError, WriteOptions};

use crate::error::ID;

/// The unit word of a length unit, as the units line spells it.
fn unit_word(unit: LengthUnit) -> Result<&'static str, WriteError> {
    Ok(match unit {
        LengthUnit::Inches => "INCHES",
        LengthUnit::Centimetres => "CENTIMETERS",
        LengthUnit::Millimetres => "MILLIMETERS",
        LengthUnit::Metres => "METERS",
        LengthUnit::Feet => "FEET",
        LengthUnit::Scaled(_) => {
            return Err(WriteError::Unsupported {
                format: ID,
                what: "BVA has no word for a scaled unit".into(),
            });
        }
    })
}

/// Writes every sensor as a segment block.
///
/// Options: `unit` (default inches), `axes` (default the BVA world, y up; another convention
/// writes a file that breaks the format's convention, for testing up-axis detection), and the
/// parameter `precision` (decimals, default 4).
pub(crate) fn write(recording: &Recording, opts: &WriteOptions) -> Result<Vec<u8>, WriteError> {
    let unit = opts.unit.unwrap_or(LengthUnit::Inches);
    let word = unit_word(unit)?;
    let axes = opts.axes.unwrap_or(AxisConvention::Y_UP);
    let decimals: usize = match opts.params.get("precision") {
        Some(p) => p.parse().map_err(|_| WriteError::Unsupported {
            format: ID,
            what: format!("precision `{p}` is not a whole number"),
        })?,
        None => 4,
    };
    let frames = recording.frame_count();
    let frame_time = recording
        .frame_rate
        .filter(|r| *r > 0.0)
        .map_or(1.0 / 30.0, |r| 1.0 / r);
    let mut out = String::with_capacity(recording.sensors.len() * (frames + 6) * 80);
    for (i, sensor) in recording.sensors.iter().enumerate() {
        let name = sanitize(&sensor.name, i);
        let _ = writeln!(out, "Segment:\t{name}");
        let _ = writeln!(out, "Frames:\t{frames}");
        let _ = writeln!(out, "Frame Time:\t{frame_time:.6}");
        out.push_str("XTRAN\tYTRAN\tZTRAN\tXROT\tYROT\tZROT\tXSCALE\tYSCALE\tZSCALE\n");
        let _ = writeln!(
            out,
            "{word}\t{word}\t{word}\tDEGREES\tDEGREES\tDEGREES\tPERCENT\tPERCENT\tPERCENT"
        );
        for f in 0..frames {
            let p = sensor.positions.get(f).copied().unwrap_or_default();
            let p = axes.position_from_canonical(p, unit);
            let (z, x, y) = match sensor.orientations.as_ref().and_then(|o| o.get(f)) {
                Some(q) => EulerOrder::Zxy.angles_deg(axes.rotation_from_canonical(*q)),
                None => (0.0, 0.0, 0.0),
            };
            let _ = writeln!(
                out,
                "{} {} {} {} {} {} 100 100 100",
                num(p.x, decimals),
                num(p.y, decimals),
                num(p.z, decimals),
                num(x, decimals),
                num(y, decimals),
                num(z, decimals)
            );
        }
    }
    Ok(out.into_bytes())
}

/// A number with fixed decimals, without a negative zero (so output is stable).
fn num(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    if s.starts_with('-') && s[1..].bytes().all(|b| b == b'0' || b == b'.') {
        s[1..].to_owned()
    } else {
        s
    }
}

/// A segment name the reader gives back: one line, no surrounding blanks, not empty.
fn sanitize(name: &str, index: usize) -> String {
    let cleaned: String = name
        .chars()
        .map(|c| if c.is_control() { '_' } else { c })
        .collect();
    let trimmed = cleaned.trim();
    if trimmed.is_empty() {
        format!("S{}", index + 1)
    } else {
        trimmed.to_owned()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_have_no_negative_zero() {
        assert_eq!(num(-0.00001, 4), "0.0000");
        assert_eq!(num(-1.5, 2), "-1.50");
    }

    #[test]
    fn names_stay_on_one_line() {
        assert_eq!(sanitize(" a\nb ", 0), "a_b");
        assert_eq!(sanitize("  ", 2), "S3");
    }
}
