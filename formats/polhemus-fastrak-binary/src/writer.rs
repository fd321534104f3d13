//! Writing a [`Recording`] as FASTRAK IEEE binary records, so that
//! [`PolhemusFastrakBinaryReader`](crate::PolhemusFastrakBinaryReader) reads it back.

use glam::{DMat3, DQuat, DVec3};
use kokkaku_model::{AxisConvention, EulerOrder, LengthUnit, Recording, WriteError, WriteOptions};
use kokkaku_readkit::polhemus::{Item, parse_list};
use kokkaku_readkit::stations::orientation_from_canonical;
use kokkaku_readkit::stations::station_numbers;

use crate::error::ID;
use crate::parse::station_char;

fn unsupported(what: impl Into<String>) -> WriteError {
    WriteError::Unsupported {
        format: ID,
        what: what.into(),
    }
}

/// Writes every frame as one record per station, stations in order.
///
/// Options: `unit` inches (default) or centimetres, `axes` (default the tracker frame),
/// parameter `list` (default `2,4,1`, the FASTRAK default list).
pub(crate) fn write(recording: &Recording, opts: &WriteOptions) -> Result<Vec<u8>, WriteError> {
    let unit = opts.unit.unwrap_or(LengthUnit::Inches);
    let axes = opts.axes.unwrap_or(AxisConvention::TRACKER_Z_DOWN);
    let list =
        parse_list(opts.params.get("list").map_or("2,4,1", String::as_str)).map_err(unsupported)?;
    let stations = station_numbers(recording, 15, "a record").map_err(unsupported)?;
    let frames = recording.frame_count();
    let mut out = Vec::with_capacity(frames * recording.sensors.len() * 32);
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
            let status = sensor
                .status
                .as_ref()
                .and_then(|s| s.get(f).copied())
                .filter(|b| (0x21..0x7f).contains(b));
            let error = if valid { b' ' } else { status.unwrap_or(b'E') };
            out.extend_from_slice(&[b'0', station_char(*station).unwrap_or(b'1'), error]);
            for li in &list {
                match li.item {
                    Item::Space => out.push(b' '),
                    Item::Crlf => out.extend_from_slice(b"\r\n"),
                    Item::Stylus => out.push(b'0'),
                    Item::Position => floats(&mut out, &[p.x, p.y, p.z]),
                    Item::Relative => floats(&mut out, &[0.0; 3]),
                    Item::Euler => {
                        let (az, el, roll) = EulerOrder::Zyx.angles_deg(q);
                        floats(&mut out, &[az, el, roll]);
                    }
                    Item::Cosines(r) => {
                        let m = DMat3::from_quat(q).transpose();
                        floats(&mut out, &m.col(usize::from(r)).to_array());
                    }
                    Item::Quaternion => floats(&mut out, &[q.w, q.x, q.y, q.z]),
                }
            }
        }
    }
    Ok(out)
}

/// Little-endian IEEE singles.
fn floats(out: &mut Vec<u8>, v: &[f64]) {
    for x in v {
        out.extend_from_slice(&(*x as f32).to_le_bytes());
    }
}
