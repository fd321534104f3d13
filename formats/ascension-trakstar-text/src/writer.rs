//! Writing a [`Recording`] as a `PyTrak` log, so that
//! [`AscensionTrakstarTextReader`](crate::AscensionTrakstarTextReader) reads it back.

use std::fmt::Write as _;

use kokkaku_model::{AxisConvention, EulerOrder, LengthUnit, Recording, WriteError, WriteOptions};

use crate::error::ID;

fn unsupported(what: impl Into<String>) -> WriteError {
    WriteError::Unsupported {
        format: ID,
        what: what.into(),
    }
}

/// Writes the `PyTrak` comment, a `# units:` comment, the header
/// `time,sensor,x,y,z,a,e,r,quality`, and one row per sensor per frame.
///
/// `unit`: inches (default) or millimetres; `axes` default the transmitter frame. Parameter
/// `precision` (decimals of positions and angles, default 4). Time is milliseconds from the
/// first frame (frame rate, default 80 Hz). Sensors are numbered by their names when every
/// name is a distinct whole number, else 1, 2, … in file order. Invalid samples are rows of
/// zeros (the tracker's "no data"); `Sensor::status` is the quality.
pub(crate) fn write(recording: &Recording, opts: &WriteOptions) -> Result<Vec<u8>, WriteError> {
    let unit = match opts.unit {
        None | Some(LengthUnit::Inches) => LengthUnit::Inches,
        Some(LengthUnit::Millimetres) => LengthUnit::Millimetres,
        Some(u) => return Err(unsupported(format!("trakSTAR logs are in or mm, not {u}"))),
    };
    let axes = opts.axes.unwrap_or(AxisConvention::TRACKER_Z_DOWN);
    let decimals: usize = match opts.params.get("precision") {
        None => 4,
        Some(p) => p
            .parse()
            .map_err(|_| unsupported(format!("precision `{p}` is not a whole number")))?,
    };
    let rate = recording.frame_rate.filter(|r| *r > 0.0).unwrap_or(80.0);
    let ids = ids(recording);
    let frames = recording.frame_count();
    let mut out = String::with_capacity(64 + frames * recording.sensors.len() * 72);
    out.push_str("# Motion tracking data recorded with PyTrak interface (written by kokkaku)\n");
    let _ = writeln!(
        out,
        "# units: {}",
        if unit == LengthUnit::Inches {
            "in"
        } else {
            "mm"
        }
    );
    out.push_str("time,sensor,x,y,z,a,e,r,quality\n");
    for f in 0..frames {
        let t = f as f64 * 1000.0 / rate;
        for (s, id) in recording.sensors.iter().zip(&ids) {
            let mut v = [0.0f64; 6];
            if s.valid.get(f).copied().unwrap_or(false) {
                let p = axes
                    .position_from_canonical(s.positions.get(f).copied().unwrap_or_default(), unit);
                v[..3].copy_from_slice(&p.to_array());
                if let Some(q) = s.orientations.as_ref().and_then(|o| o.get(f)) {
                    let (a, e, r) = EulerOrder::Zyx.angles_deg(axes.rotation_from_canonical(*q));
                    v[3..].copy_from_slice(&[a, e, r]);
                }
            }
            let q = s
                .status
                .as_ref()
                .and_then(|st| st.get(f))
                .copied()
                .unwrap_or(0);
            let _ = write!(out, "{t:.3},{id}");
            for x in v {
                out.push(',');
                out.push_str(&num(x, decimals));
            }
            let _ = writeln!(out, ",{q}");
        }
    }
    Ok(out.into_bytes())
}

/// A number with fixed decimals, without a negative zero.
fn num(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    if s.starts_with('-') && s[1..].bytes().all(|b| b == b'0' || b == b'.') {
        s[1..].to_owned()
    } else {
        s
    }
}

/// The sensor numbers: the names when all are distinct whole numbers, else 1, 2, ….
fn ids(recording: &Recording) -> Vec<String> {
    let nums: Vec<Option<i64>> = recording
        .sensors
        .iter()
        .map(|s| s.name.trim().parse().ok())
        .collect();
    let mut distinct: Vec<i64> = nums.iter().flatten().copied().collect();
    distinct.sort_unstable();
    distinct.dedup();
    if distinct.len() == recording.sensors.len() {
        nums.iter().map(|n| n.unwrap_or(0).to_string()).collect()
    } else {
        (1..=recording.sensors.len())
            .map(|i| i.to_string())
            .collect()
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
}
