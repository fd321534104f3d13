//! Writing a [`Recording`] as a wide CSV table that [`TableReader`](crate::TableReader) reads
//! back: `frame,time_s,S1_x,S1_y,S1_z[,S1_qw,S1_qx,S1_qy,S1_qz],S1_valid,…`, with the unit,
//! axes and rate in `#` comment lines above the header.

use std::fmt::Write as _;

use kokkaku_model::{AxisConvention, LengthUnit, Recording, WriteError, WriteOptions};

use crate::columns::{Column, Role, classify};
use crate::error::ID;

/// Writes the wide layout.
///
/// Options: `unit` (default metres), `axes` (default y up), and the parameters `precision`
/// (decimals of lengths, default 6) and `delimiter` (`,` default, `tab`, `;`).
pub(crate) fn write(recording: &Recording, opts: &WriteOptions) -> Result<Vec<u8>, WriteError> {
    let unsupported = |what: String| WriteError::Unsupported { format: ID, what };
    let unit = opts.unit.unwrap_or(LengthUnit::Metres);
    if matches!(unit, LengthUnit::Scaled(_)) {
        return Err(unsupported("a table has no word for a scaled unit".into()));
    }
    let axes = opts.axes.unwrap_or(AxisConvention::Y_UP);
    let decimals: usize = match opts.params.get("precision") {
        Some(p) => p
            .parse()
            .map_err(|_| unsupported(format!("precision `{p}` is not a whole number")))?,
        None => 6,
    };
    let sep = match opts.params.get("delimiter").map(String::as_str) {
        None | Some(",") => ',',
        Some("tab" | "\t") => '\t',
        Some(";") => ';',
        Some(d) => {
            return Err(unsupported(format!(
                "delimiter `{d}`: expected `,`, `tab` or `;`"
            )));
        }
    };
    if recording.sensors.is_empty() {
        return Err(unsupported("a table needs at least one sensor".into()));
    }
    let mut names: Vec<String> = Vec::with_capacity(recording.sensors.len());
    for (i, s) in recording.sensors.iter().enumerate() {
        let name = column_name(&s.name, i);
        if names.contains(&name) {
            return Err(unsupported(format!("two sensors are named `{name}`")));
        }
        names.push(name);
    }
    let frames = recording.frame_count();
    let rate = recording.frame_rate.filter(|r| *r > 0.0);
    let mut out =
        String::with_capacity((frames + 8) * recording.sensors.len() * 8 * (decimals + 4));
    out.push_str("# kokkaku table\n");
    let _ = writeln!(out, "# units: {}", unit.short_name());
    let [a, b, c] = axes.images;
    let _ = writeln!(out, "# axes: {a} {b} {c}");
    if let Some(r) = rate {
        let _ = writeln!(out, "# rate: {r}");
    }
    let _ = write!(out, "frame{sep}time_s");
    for (s, name) in recording.sensors.iter().zip(&names) {
        for ch in ["x", "y", "z"] {
            let _ = write!(out, "{sep}{name}_{ch}");
        }
        if s.orientations.is_some() {
            for ch in ["qw", "qx", "qy", "qz"] {
                let _ = write!(out, "{sep}{name}_{ch}");
            }
        }
        let _ = write!(out, "{sep}{name}_valid");
    }
    out.push('\n');
    let period = rate.map_or(0.0, |r| 1.0 / r);
    for f in 0..frames {
        let _ = write!(out, "{f}{sep}{}", num(f as f64 * period, 6));
        for s in &recording.sensors {
            let p = s.positions.get(f).copied().unwrap_or_default();
            let p = axes.position_from_canonical(p, unit);
            for v in [p.x, p.y, p.z] {
                let _ = write!(out, "{sep}{}", num(v, decimals));
            }
            if let Some(o) = &s.orientations {
                let q = o.get(f).copied().unwrap_or_default();
                let mut q = axes.rotation_from_canonical(q);
                // One sign per quaternion keeps the file stable (q and −q are one rotation).
                if q.w < 0.0 {
                    q = -q;
                }
                for v in [q.w, q.x, q.y, q.z] {
                    let _ = write!(out, "{sep}{}", num(v, 9));
                }
            }
            let valid = s.valid.get(f).copied().unwrap_or(false) && p.is_finite();
            let _ = write!(out, "{sep}{}", u8::from(valid));
        }
        out.push('\n');
    }
    Ok(out.into_bytes())
}

/// A sensor name that reads back as itself in `<name>_x` (no delimiter, quote or blank; not
/// one the column heuristics would take apart), else `S<n>`.
fn column_name(name: &str, index: usize) -> String {
    let cleaned: String = name
        .trim()
        .chars()
        .map(|c| {
            if c.is_whitespace() || c.is_control() || matches!(c, ',' | ';' | '"' | '\'' | '#') {
                '_'
            } else {
                c
            }
        })
        .collect();
    let probe = format!("{cleaned}_x");
    match classify(&probe) {
        Column::Value {
            sensor,
            role: Role::Plain,
            ..
        } if sensor == cleaned && !cleaned.is_empty() => cleaned,
        _ => format!("S{}", index + 1),
    }
}

/// A number with fixed decimals, without a negative zero (so output is stable).
fn num(v: f64, decimals: usize) -> String {
    if !v.is_finite() {
        return String::new();
    }
    let s = format!("{v:.decimals$}");
    if s.starts_with('-') && s[1..].bytes().all(|b| b == b'0' || b == b'.') {
        s[1..].to_owned()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_read_back() {
        assert_eq!(column_name("S1", 0), "S1");
        assert_eq!(column_name("left hand", 0), "left_hand");
        assert_eq!(column_name("loc1", 4), "S5");
        assert_eq!(column_name("", 1), "S2");
    }

    #[test]
    fn numbers_have_no_negative_zero() {
        assert_eq!(num(-0.000_000_1, 6), "0.000000");
        assert_eq!(num(f64::NAN, 6), "");
    }
}
