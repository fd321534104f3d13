//! Writing a [`Recording`] as a Bird protocol stream, so that
//! [`AscensionBirdReader`](crate::AscensionBirdReader) reads it back.

use glam::{DMat3, DQuat};
use kokkaku_model::{AxisConvention, EulerOrder, LengthUnit, Recording, WriteError, WriteOptions};

use crate::error::ID;
use crate::parse::{MAX_WORDS, Mode, unword};
use crate::reader::SCALES;

fn unsupported(what: impl Into<String>) -> WriteError {
    WriteError::Unsupported {
        format: ID,
        what: what.into(),
    }
}

/// A value as a 14-bit word of `full` full scale: rounded to the nearest 4 counts.
#[inline]
fn counts(v: f64, full: f64) -> i16 {
    let c = (v / full * 8192.0).round();
    let c = if c.is_finite() {
        c.clamp(-8192.0, 8191.0)
    } else {
        0.0
    };
    (c as i16) * 4
}

/// Writes every frame as one record per sensor (group mode with the sensors' addresses when
/// there is more than one).
///
/// Parameters: `mode` (default `position-quaternion`), `scale` (36, 72 or 144 in; default the
/// smallest that holds every position), `button` (`1` writes a zero button byte), `group`
/// (default on for more than one sensor), `orientation` (`inverse`, the default, or `direct`,
/// as for reading). `unit` must be inches (the protocol fixes it); `axes` defaults to the
/// transmitter frame.
pub(crate) fn write(recording: &Recording, opts: &WriteOptions) -> Result<Vec<u8>, WriteError> {
    if opts.unit.is_some_and(|u| u != LengthUnit::Inches) {
        return Err(unsupported("the Bird protocol writes inches only"));
    }
    let axes = opts.axes.unwrap_or(AxisConvention::TRACKER_Z_DOWN);
    let get = |k: &str| opts.params.get(k).map(String::as_str);
    let mode = match get("mode") {
        None => Mode::PositionQuaternion,
        Some(m) => Mode::from_param(m).ok_or_else(|| unsupported(format!("unknown mode `{m}`")))?,
    };
    let flag = |k: &str, default: bool| match get(k) {
        None => Ok(default),
        Some("1" | "on" | "true") => Ok(true),
        Some("0" | "off" | "false") => Ok(false),
        Some(v) => Err(unsupported(format!("{k}={v}: expected 0 or 1"))),
    };
    let button = flag("button", false)?;
    let group = flag("group", recording.sensors.len() > 1)?;
    let inverse = match get("orientation") {
        None | Some("inverse") => true,
        Some("direct") => false,
        Some(v) => return Err(unsupported(format!("orientation={v}"))),
    };
    if !group && recording.sensors.len() > 1 {
        return Err(unsupported(
            "several sensors need group mode (group-address bytes)",
        ));
    }
    let addresses = addresses(recording)?;
    let frames = recording.frame_count();
    // Positions in inches, transmitter axes.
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
        None if !mode.has_position() => SCALES[0],
        None => SCALES
            .into_iter()
            .find(|s| max_in < s * 8191.0 / 8192.0)
            .ok_or_else(|| {
                unsupported(format!(
                    "a position {max_in:.1} in from the transmitter is beyond 144 in"
                ))
            })?,
    };
    let n = mode.words();
    let len = 2 * n + usize::from(button) + usize::from(group);
    let mut out = Vec::with_capacity(frames * recording.sensors.len() * len);
    let mut words = [0i16; MAX_WORDS];
    for f in 0..frames {
        for (s, address) in recording.sensors.iter().zip(&addresses) {
            let valid = s.valid.get(f).copied().unwrap_or(false);
            words.fill(0);
            if valid {
                let p = s.positions.get(f).copied().unwrap_or_default();
                let q = s
                    .orientations
                    .as_ref()
                    .and_then(|o| o.get(f).copied())
                    .unwrap_or(DQuat::IDENTITY);
                fill(&mut words, mode, axes, p, q, scale, inverse);
            }
            for (i, w) in words[..n].iter().enumerate() {
                let [mut lo, hi] = unword(*w);
                if i == 0 {
                    lo |= 0x80;
                }
                out.push(lo);
                out.push(hi);
            }
            if button {
                out.push(
                    s.status
                        .as_ref()
                        .and_then(|st| st.get(f))
                        .map_or(0, |b| b & 0x70),
                );
            }
            if group {
                out.push(*address);
            }
        }
    }
    Ok(out)
}

/// The words of one valid sample.
fn fill(
    words: &mut [i16; MAX_WORDS],
    mode: Mode,
    axes: AxisConvention,
    p: glam::DVec3,
    q: DQuat,
    scale: f64,
    inverse: bool,
) {
    let o = if mode.has_position() {
        let p = axes.position_from_canonical(p, LengthUnit::Inches);
        words[0] = counts(p.x, scale);
        words[1] = counts(p.y, scale);
        words[2] = counts(p.z, scale);
        3
    } else {
        0
    };
    let r = axes.rotation_from_canonical(q);
    match mode {
        Mode::Position => {}
        Mode::Angles | Mode::PositionAngles => {
            let (az, el, roll) = EulerOrder::Zyx.angles_deg(r);
            words[o] = counts(az, 180.0);
            words[o + 1] = counts(el, 180.0);
            words[o + 2] = counts(roll, 180.0);
        }
        Mode::Matrix | Mode::PositionMatrix => {
            let m = DMat3::from_quat(r);
            let a = if inverse { m.transpose() } else { m };
            for (i, v) in a.to_cols_array().iter().enumerate() {
                words[o + i] = counts(*v, 1.0);
            }
        }
        Mode::Quaternion | Mode::PositionQuaternion => {
            let q = if inverse { r.conjugate() } else { r };
            words[o] = counts(q.w, 1.0);
            words[o + 1] = counts(q.x, 1.0);
            words[o + 2] = counts(q.y, 1.0);
            words[o + 3] = counts(q.z, 1.0);
        }
    }
}

/// The FBB address of each sensor: its name when every name is a distinct address 1..=126,
/// else its position in the file plus one.
fn addresses(recording: &Recording) -> Result<Vec<u8>, WriteError> {
    let named: Vec<Option<u8>> = recording
        .sensors
        .iter()
        .map(|s| {
            s.name
                .trim()
                .parse::<u8>()
                .ok()
                .filter(|a| (1..=126).contains(a))
        })
        .collect();
    let mut distinct: Vec<u8> = named.iter().flatten().copied().collect();
    distinct.sort_unstable();
    distinct.dedup();
    if distinct.len() == named.len() {
        return Ok(distinct_in_order(&named));
    }
    if recording.sensors.len() > 126 {
        return Err(unsupported(format!(
            "{} sensors: the Fast Bird Bus addresses at most 126",
            recording.sensors.len()
        )));
    }
    Ok((1..=recording.sensors.len() as u8).collect())
}

fn distinct_in_order(named: &[Option<u8>]) -> Vec<u8> {
    named.iter().map(|a| a.unwrap_or(1)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_round_to_fourteen_bits_and_clamp() {
        assert_eq!(counts(9.998, 36.0), 9100);
        assert_eq!(counts(1.0, 1.0), 32764);
        assert_eq!(counts(-1.0, 1.0), -32768);
        assert_eq!(counts(f64::NAN, 1.0), 0);
    }
}
