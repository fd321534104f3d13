//! Writing a [`Recording`] as FASTRAK ASCII records, so that
//! [`PolhemusAsciiReader`](crate::PolhemusAsciiReader) reads it back.

use glam::{DMat3, DQuat, DVec3};
use kokkaku_model::{AxisConvention, EulerOrder, LengthUnit, Recording, WriteError, WriteOptions};
use kokkaku_readkit::polhemus::{Item, ListItem, parse_list};
use kokkaku_readkit::stations::orientation_from_canonical;
use kokkaku_readkit::stations::station_numbers;

use crate::error::ID;
use crate::parse::{EXTENDED, ORIGINAL, station_char};

fn unsupported(what: impl Into<String>) -> WriteError {
    WriteError::Unsupported {
        format: ID,
        what: what.into(),
    }
}

/// Writes every frame as one record per station, stations in order, CR LF after each.
///
/// Options: `unit` inches (default) or centimetres (then a status record `21S3F2` declares
/// it), `axes` (default the tracker frame), parameter `list` (the output list, default
/// `2,4,1`; extended-precision codes 52, 54, 55–57, 61 write 13-character numbers).
pub(crate) fn write(recording: &Recording, opts: &WriteOptions) -> Result<Vec<u8>, WriteError> {
    let unit = opts.unit.unwrap_or(LengthUnit::Inches);
    if !matches!(unit, LengthUnit::Inches | LengthUnit::Centimetres) {
        return Err(unsupported(format!(
            "unit {unit}: the tracker writes inches or centimetres"
        )));
    }
    let axes = opts.axes.unwrap_or(AxisConvention::TRACKER_Z_DOWN);
    let list =
        parse_list(opts.params.get("list").map_or("2,4,1", String::as_str)).map_err(unsupported)?;
    let stations = station_numbers(recording, 15, "a record").map_err(unsupported)?;
    let frames = recording.frame_count();
    let mut out = Vec::with_capacity(frames * recording.sensors.len() * 50 + 16);
    if unit == LengthUnit::Centimetres {
        // Configuration code 3F2: ASCII output (bit 0 clear), centimetres (bit 1 set).
        out.extend_from_slice(b"21S3F2\r\n");
    }
    for f in 0..frames {
        for (sensor, station) in recording.sensors.iter().zip(&stations) {
            let p = sensor.positions.get(f).copied().unwrap_or(DVec3::ZERO);
            let q = sensor
                .orientations
                .as_ref()
                .and_then(|o| o.get(f).copied())
                .unwrap_or(DQuat::IDENTITY);
            let valid = sensor.valid.get(f).copied().unwrap_or(false);
            let mut p = axes.position_from_canonical(p, unit);
            let mut q = if axes == AxisConvention::TRACKER_Z_DOWN {
                orientation_from_canonical(q)
            } else {
                axes.rotation_from_canonical(q)
            };
            let finite = p.is_finite() && q.is_finite();
            if !finite {
                p = DVec3::ZERO;
                q = DQuat::IDENTITY;
            }
            let status = sensor
                .status
                .as_ref()
                .and_then(|s| s.get(f).copied())
                .filter(|b| b.is_ascii_graphic() || *b == b' ');
            let error = match (valid && finite, status) {
                (true, _) => b' ',
                (false, Some(b)) if b != b' ' => b,
                (false, _) => b'E',
            };
            out.push(b'0');
            out.push(station_char(*station).unwrap_or(b'1'));
            out.push(error);
            record(&mut out, &list, p, q)?;
        }
    }
    Ok(out)
}

/// The items of one record after its header.
fn record(out: &mut Vec<u8>, list: &[ListItem], p: DVec3, q: DQuat) -> Result<(), WriteError> {
    let mut ended = false;
    for li in list {
        let values: Vec<f64> = match li.item {
            Item::Space => {
                out.push(b' ');
                continue;
            }
            Item::Crlf => {
                out.extend_from_slice(b"\r\n");
                ended = true;
                continue;
            }
            Item::Stylus => {
                out.push(b'0');
                continue;
            }
            Item::Position => p.to_array().to_vec(),
            Item::Relative => vec![0.0; 3],
            Item::Euler => {
                let (az, el, roll) = EulerOrder::Zyx.angles_deg(q);
                vec![az, el, roll]
            }
            Item::Cosines(r) => {
                let m = DMat3::from_quat(q).transpose();
                m.col(usize::from(r)).to_array().to_vec()
            }
            Item::Quaternion => vec![q.w, q.x, q.y, q.z],
        };
        let four = matches!(li.item, Item::Quaternion | Item::Cosines(_));
        for v in values {
            if li.extended {
                extended(out, v);
            } else {
                original(out, v, four)?;
            }
        }
    }
    if !ended {
        out.extend_from_slice(b"\r\n");
    }
    Ok(())
}

/// `Sxxx.xx` (or `Sx.xxxx` for cosines and quaternions): 7 characters, right-aligned.
fn original(out: &mut Vec<u8>, v: f64, four: bool) -> Result<(), WriteError> {
    let s = if four {
        format!("{v:>7.4}")
    } else {
        format!("{v:>7.2}")
    };
    let s = if s.trim_start().starts_with('-') && s.bytes().all(|b| b"- 0.".contains(&b)) {
        s.replace('-', " ")
    } else {
        s
    };
    if s.len() != ORIGINAL {
        return Err(unsupported(format!(
            "{v} does not fit the 7-character field of original precision (use an extended list, e.g. `list=52,54,1`)"
        )));
    }
    out.extend_from_slice(s.as_bytes());
    Ok(())
}

/// `Sx.xxxxxESxx ` : sign or blank, one digit, five decimals, signed two-digit exponent, blank.
fn extended(out: &mut Vec<u8>, v: f64) {
    let s = format!("{:.5e}", v.abs());
    let (mantissa, exp) = s.split_once('e').unwrap_or(("0.00000", "0"));
    let exp: i32 = exp.parse().unwrap_or(0);
    let (mantissa, exp) = if v == 0.0 || exp < -99 {
        ("0.00000", 0)
    } else {
        (mantissa, exp.min(99))
    };
    out.push(if v < 0.0 && mantissa != "0.00000" {
        b'-'
    } else {
        b' '
    });
    out.extend_from_slice(mantissa.as_bytes());
    out.push(b'E');
    out.push(if exp < 0 { b'-' } else { b'+' });
    let e = exp.unsigned_abs();
    out.push(b'0' + (e / 10) as u8);
    out.push(b'0' + (e % 10) as u8);
    out.push(b' ');
    debug_assert_eq!(EXTENDED, 13);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_fill_their_cells() {
        let mut out = Vec::new();
        original(&mut out, 10.25, false).unwrap();
        original(&mut out, -170.25, false).unwrap();
        original(&mut out, -0.001, false).unwrap();
        original(&mut out, 0.60182, true).unwrap();
        assert_eq!(out, b"  10.25-170.25   0.00 0.6018");
        assert!(original(&mut out, 12345.5, false).is_err());
        let mut out = Vec::new();
        extended(&mut out, 10.25);
        extended(&mut out, -0.25);
        extended(&mut out, 0.0);
        assert_eq!(out, b" 1.02500E+01 -2.50000E-01  0.00000E+00 ");
    }
}
