//! Writing a [`Recording`] as ISOTRAK 16-bit binary records, so that
//! [`PolhemusIsotrakBinaryReader`](crate::PolhemusIsotrakBinaryReader) reads it back.

use glam::{DQuat, DVec3};
use kokkaku_model::{AxisConvention, LengthUnit, Recording, WriteError, WriteOptions};
use kokkaku_readkit::stations::orientation_from_canonical;
use kokkaku_readkit::stations::station_numbers;

use crate::error::ID;
use crate::parse::{LOGICAL, pack, station_char};
use crate::reader::Device;

fn unsupported(what: impl Into<String>) -> WriteError {
    WriteError::Unsupported {
        format: ID,
        what: what.into(),
    }
}

/// A count of a value, or `None` beyond the 16-bit range.
fn count(v: f64, per_count: f64) -> Option<i16> {
    let c = (v / per_count).round();
    (c.is_finite() && c.abs() <= 32767.0).then_some(c as i16)
}

/// Writes every frame as one record per station, stations in order.
///
/// Options: `unit` centimetres (the default: ISOTRAK II metric scale) or inches (the 3SPACE
/// scale; read it back with `device=3space`), `axes` (default the tracker frame). A position
/// beyond the ±166 cm full scale is clamped and its record flagged `E`.
pub(crate) fn write(recording: &Recording, opts: &WriteOptions) -> Result<Vec<u8>, WriteError> {
    let device = match opts.unit {
        None | Some(LengthUnit::Centimetres) => Device::Isotrak2,
        Some(LengthUnit::Inches) => Device::Space3,
        Some(u) => {
            return Err(unsupported(format!(
                "unit {u}: the tracker counts in centimetres (ISOTRAK II) or inches (3SPACE)"
            )));
        }
    };
    let (unit, per_count) = device.scale();
    let axes = opts.axes.unwrap_or(AxisConvention::TRACKER_Z_DOWN);
    let stations = station_numbers(recording, 15, "a record").map_err(unsupported)?;
    let frames = recording.frame_count();
    let mut out = Vec::with_capacity(frames * recording.sensors.len() * 20);
    for f in 0..frames {
        for (sensor, station) in recording.sensors.iter().zip(&stations) {
            let p = sensor.positions.get(f).copied().unwrap_or(DVec3::ZERO);
            let q = sensor
                .orientations
                .as_ref()
                .and_then(|o| o.get(f).copied())
                .unwrap_or(DQuat::IDENTITY);
            let valid = sensor.valid.get(f).copied().unwrap_or(false);
            let p = axes.position_from_canonical(p, unit);
            let q = if axes == AxisConvention::TRACKER_Z_DOWN {
                orientation_from_canonical(q)
            } else {
                axes.rotation_from_canonical(q)
            };
            let counts = [
                count(p.x, per_count),
                count(p.y, per_count),
                count(p.z, per_count),
            ];
            let in_range = counts.iter().all(Option::is_some);
            let status = sensor
                .status
                .as_ref()
                .and_then(|s| s.get(f).copied())
                .filter(u8::is_ascii_alphabetic);
            let status = match (valid && in_range, status) {
                (true, _) => b' ',
                (false, Some(b)) => b,
                (false, None) => b'E',
            };
            let mut l = [0u8; LOGICAL];
            l[0] = b'0';
            l[1] = station_char(*station).unwrap_or(b'1');
            l[2] = status;
            let clamp = |v: f64| (v / per_count).round().clamp(-32767.0, 32767.0) as i16;
            let values = [
                counts[0].unwrap_or_else(|| clamp(p.x)),
                counts[1].unwrap_or_else(|| clamp(p.y)),
                counts[2].unwrap_or_else(|| clamp(p.z)),
                (q.w * 32767.0).round() as i16,
                (q.x * 32767.0).round() as i16,
                (q.y * 32767.0).round() as i16,
                (q.z * 32767.0).round() as i16,
            ];
            for (i, v) in values.iter().enumerate() {
                l[3 + 2 * i..5 + 2 * i].copy_from_slice(&v.to_le_bytes());
            }
            out.extend_from_slice(&pack(&l));
        }
    }
    Ok(out)
}
