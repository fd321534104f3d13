//! Writing a [`Recording`] as TRC, so that [`TrcReader`](crate::TrcReader) reads it back.

use std::fmt::Write as _;

use kokkaku_model::{AxisConvention, LengthUnit, Recording, WriteError, WriteOptions};

use crate::error::ID;

/// The `Units` word of a length unit.
fn unit_word(unit: LengthUnit) -> Result<&'static str, WriteError> {
    Ok(match unit {
        LengthUnit::Millimetres => "mm",
        LengthUnit::Centimetres => "cm",
        LengthUnit::Metres => "m",
        LengthUnit::Inches => "in",
        LengthUnit::Feet => "ft",
        LengthUnit::Scaled(_) => {
            return Err(WriteError::Unsupported {
                format: ID,
                what: "TRC has no word for a scaled unit".into(),
            });
        }
    })
}

/// Writes every sensor's positions as a marker; orientations are dropped (TRC has none).
/// Invalid samples are written as empty cells, the TRC way of saying "not seen".
///
/// Options: `unit` (default mm), `axes` (default y up), and the parameters `precision`
/// (decimals, default 4) and `name` (the file name on the first line, default `kokkaku.trc`).
pub(crate) fn write(recording: &Recording, opts: &WriteOptions) -> Result<Vec<u8>, WriteError> {
    let unit = opts.unit.unwrap_or(LengthUnit::Millimetres);
    let word = unit_word(unit)?;
    let axes = opts.axes.unwrap_or(AxisConvention::Y_UP);
    let decimals: usize = match opts.params.get("precision") {
        Some(p) => p.parse().map_err(|_| WriteError::Unsupported {
            format: ID,
            what: format!("precision `{p}` is not a whole number"),
        })?,
        None => 4,
    };
    if recording.sensors.is_empty() {
        return Err(WriteError::Unsupported {
            format: ID,
            what: "a TRC file needs at least one marker".into(),
        });
    }
    let file_name = opts
        .params
        .get("name")
        .map_or("kokkaku.trc", String::as_str);
    let frames = recording.frame_count();
    let markers = recording.sensors.len();
    let rate = recording.frame_rate.filter(|r| *r > 0.0).unwrap_or(60.0);
    let mut out = String::with_capacity((frames + 6) * (markers * 3 * (decimals + 6) + 16));
    let _ = writeln!(out, "PathFileType\t4\t(X/Y/Z)\t{}", sanitize(file_name, 0));
    out.push_str(
        "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n",
    );
    let _ = writeln!(
        out,
        "{rate}\t{rate}\t{frames}\t{markers}\t{word}\t{rate}\t1\t{frames}"
    );
    out.push_str("Frame#\tTime");
    for (i, s) in recording.sensors.iter().enumerate() {
        let _ = write!(out, "\t{}\t\t", sanitize(&s.name, i));
    }
    out.push_str("\n\t");
    for i in 1..=markers {
        let _ = write!(out, "\tX{i}\tY{i}\tZ{i}");
    }
    out.push_str("\n\n");
    for f in 0..frames {
        let _ = write!(out, "{}\t{}", f + 1, num(f as f64 / rate, 5));
        for s in &recording.sensors {
            let valid = s.valid.get(f).copied().unwrap_or(false);
            match s.positions.get(f) {
                Some(p) if valid && p.is_finite() => {
                    let p = axes.position_from_canonical(*p, unit);
                    let _ = write!(
                        out,
                        "\t{}\t{}\t{}",
                        num(p.x, decimals),
                        num(p.y, decimals),
                        num(p.z, decimals)
                    );
                }
                _ => out.push_str("\t\t\t"),
            }
        }
        out.push('\n');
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

/// A marker name the reader gives back: one cell, no blanks, not empty.
fn sanitize(name: &str, index: usize) -> String {
    let cleaned: String = name
        .trim()
        .chars()
        .map(|c| {
            if c.is_control() || c.is_whitespace() {
                '_'
            } else {
                c
            }
        })
        .collect();
    if cleaned.is_empty() {
        format!("M{}", index + 1)
    } else {
        cleaned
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
    fn names_stay_one_cell() {
        assert_eq!(sanitize(" a\tb c ", 0), "a_b_c");
        assert_eq!(sanitize("  ", 2), "M3");
    }
}
