//! Writing a [`Recording`] as a log of BirdNet data packets, so that
//! [`AscensionMotionstarReader`](crate::AscensionMotionstarReader) reads it back.

use glam::{DMat3, DQuat, DVec3};
use kokkaku_model::{AxisConvention, EulerOrder, LengthUnit, Recording, WriteError, WriteOptions};

use crate::error::ID;
use crate::parse::{DATA_MULTI, Format, MAX_WORDS, Nibbles, PROTOCOL};
use crate::reader::SCALES;

fn unsupported(what: impl Into<String>) -> WriteError {
    WriteError::Unsupported {
        format: ID,
        what: what.into(),
    }
}

/// A value as a word of `full` full scale.
fn counts(v: f64, full: f64) -> i16 {
    let c = (v / full * 32768.0).round();
    if c.is_finite() {
        c.clamp(-32768.0, 32767.0) as i16
    } else {
        0
    }
}

/// Writes one type-210 data packet per frame, one block per sensor.
///
/// Parameters: `mode` (default `position-quaternion`), `scale` (36, 72 or 144 in; default the
/// smallest that holds every position), `nibbles` (`format-high`, the default, or
/// `count-high`), `orientation` (`inverse`, the default, or `direct`), `buttons` (`1` writes
/// two zero button bytes per block). The frame rate sets the packet times (default 100 Hz).
/// `unit` must be inches; `axes` defaults to the transmitter frame.
pub(crate) fn write(recording: &Recording, opts: &WriteOptions) -> Result<Vec<u8>, WriteError> {
    if opts.unit.is_some_and(|u| u != LengthUnit::Inches) {
        return Err(unsupported("BirdNet positions are inches only"));
    }
    let axes = opts.axes.unwrap_or(AxisConvention::TRACKER_Z_DOWN);
    let get = |k: &str| opts.params.get(k).map(String::as_str);
    let format = match get("mode") {
        None => Format::PositionQuaternion,
        Some(m) => {
            Format::from_name(m).ok_or_else(|| unsupported(format!("unknown mode `{m}`")))?
        }
    };
    let nibbles = match get("nibbles") {
        None | Some("format-high") => Nibbles::FormatHigh,
        Some("count-high") => Nibbles::CountHigh,
        Some(v) => return Err(unsupported(format!("nibbles={v}"))),
    };
    let inverse = match get("orientation") {
        None | Some("inverse") => true,
        Some("direct") => false,
        Some(v) => return Err(unsupported(format!("orientation={v}"))),
    };
    let buttons = matches!(get("buttons"), Some("1" | "on" | "true"));
    if recording.sensors.len() > 126 {
        return Err(unsupported("more than 126 birds"));
    }
    let addresses = addresses(recording);
    let max_in = recording
        .sensors
        .iter()
        .flat_map(|s| s.positions.iter().zip(&s.valid))
        .filter(|(_, v)| **v)
        .map(|(p, _)| {
            axes.position_from_canonical(*p, LengthUnit::Inches)
                .abs()
                .max_element()
        })
        .fold(0.0f64, f64::max);
    let scale = match get("scale") {
        Some(s) => match s.parse::<f64>() {
            Ok(v) if SCALES.contains(&v) => v,
            _ => return Err(unsupported(format!("scale={s}: expected 36, 72 or 144"))),
        },
        None => SCALES
            .into_iter()
            .find(|s| max_in < s * 32767.0 / 32768.0)
            .ok_or_else(|| unsupported(format!("a position {max_in:.1} in is beyond 144 in")))?,
    };
    let rate = recording.frame_rate.filter(|r| *r > 0.0).unwrap_or(100.0);
    let n = format.words();
    let block_len = 2 + 2 * n + if buttons { 2 } else { 0 };
    let size = block_len * recording.sensors.len();
    let size16 = u16::try_from(size)
        .map_err(|_| unsupported(format!("{size} data bytes do not fit one packet")))?;
    let frames = recording.frame_count();
    let mut out = Vec::with_capacity(frames * (16 + size));
    let mut words = [0i16; MAX_WORDS];
    for f in 0..frames {
        let t = f as f64 / rate;
        let ms_total = (t * 1000.0).round() as u64;
        out.extend_from_slice(&((f & 0xffff) as u16).to_be_bytes());
        out.extend_from_slice(&((ms_total % 1000) as u16).to_be_bytes());
        out.extend_from_slice(&((ms_total / 1000) as u32).to_be_bytes());
        out.extend_from_slice(&[DATA_MULTI, 0, PROTOCOL, 0, 0, 0]);
        out.extend_from_slice(&size16.to_be_bytes());
        for (s, a) in recording.sensors.iter().zip(&addresses) {
            words.fill(0);
            if s.valid.get(f).copied().unwrap_or(false) {
                let p = s.positions.get(f).copied().unwrap_or_default();
                let q = s
                    .orientations
                    .as_ref()
                    .and_then(|o| o.get(f).copied())
                    .unwrap_or(DQuat::IDENTITY);
                fill(&mut words, format, axes, p, q, scale, inverse);
            }
            out.push(if buttons { a | 0x80 } else { *a });
            out.push(nibbles.byte(format));
            for w in &words[..n] {
                out.extend_from_slice(&w.to_be_bytes());
            }
            if buttons {
                out.extend_from_slice(&[0, 0]);
            }
        }
    }
    Ok(out)
}

fn fill(
    words: &mut [i16; MAX_WORDS],
    format: Format,
    axes: AxisConvention,
    p: DVec3,
    q: DQuat,
    scale: f64,
    inverse: bool,
) {
    let o = if format.has_position() {
        let p = axes.position_from_canonical(p, LengthUnit::Inches);
        words[0] = counts(p.x, scale);
        words[1] = counts(p.y, scale);
        words[2] = counts(p.z, scale);
        3
    } else {
        0
    };
    let r = axes.rotation_from_canonical(q);
    match format {
        Format::None | Format::Position => {}
        Format::Angles | Format::PositionAngles => {
            let (az, el, roll) = EulerOrder::Zyx.angles_deg(r);
            words[o] = counts(az, 180.0);
            words[o + 1] = counts(el, 180.0);
            words[o + 2] = counts(roll, 180.0);
        }
        Format::Matrix | Format::PositionMatrix => {
            let m = DMat3::from_quat(r);
            let a = if inverse { m.transpose() } else { m };
            for (i, v) in a.to_cols_array().iter().enumerate() {
                words[o + i] = counts(*v, 1.0);
            }
        }
        Format::Quaternion | Format::PositionQuaternion => {
            let q = if inverse { r.conjugate() } else { r };
            words[o] = counts(q.w, 1.0);
            words[o + 1] = counts(q.x, 1.0);
            words[o + 2] = counts(q.y, 1.0);
            words[o + 3] = counts(q.z, 1.0);
        }
    }
}

/// Each sensor's FBB address: its name when all names are distinct numbers 1..=126, else
/// 1, 2, … in file order.
fn addresses(recording: &Recording) -> Vec<u8> {
    let named: Vec<u8> = recording
        .sensors
        .iter()
        .filter_map(|s| {
            s.name
                .trim()
                .parse::<u8>()
                .ok()
                .filter(|a| (1..=126).contains(a))
        })
        .collect();
    let mut distinct = named.clone();
    distinct.sort_unstable();
    distinct.dedup();
    if distinct.len() == recording.sensors.len() {
        named
    } else {
        (1..=recording.sensors.len() as u8).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_clamp_to_sixteen_bits() {
        assert_eq!(counts(1.0, 1.0), 32767);
        assert_eq!(counts(-1.0, 1.0), -32768);
        assert_eq!(counts(90.0, 180.0), 16384);
        assert_eq!(counts(f64::INFINITY, 1.0), 0);
    }
}
