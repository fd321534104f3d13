//! Writing a [`Recording`] as LIBERTY / PATRIOT binary records, so that
//! [`PolhemusLibertyReader`](crate::PolhemusLibertyReader) reads it back.

use glam::{DQuat, DVec3};
use kokkaku_model::{AxisConvention, EulerOrder, LengthUnit, Recording, WriteError, WriteOptions};
use kokkaku_readkit::stations::orientation_from_canonical;
use kokkaku_readkit::stations::station_numbers;

use crate::error::ID;
use crate::parse::{Item, MAX_STATION, PREAMBLES, list_width, parse_list};

fn unsupported(what: impl Into<String>) -> WriteError {
    WriteError::Unsupported {
        format: ID,
        what: what.into(),
    }
}

/// Writes every frame as one record per station, stations in order.
///
/// Options: `unit` inches (default) or centimetres, `axes` (default the tracker frame),
/// parameters `list` (default `2,7,8,0`: position, quaternion, timestamp, space),
/// `preamble` (default `LY`), `size` (`payload`, the default, or `record`).
pub(crate) fn write(recording: &Recording, opts: &WriteOptions) -> Result<Vec<u8>, WriteError> {
    let unit = opts.unit.unwrap_or(LengthUnit::Inches);
    let axes = opts.axes.unwrap_or(AxisConvention::TRACKER_Z_DOWN);
    let list = parse_list(opts.params.get("list").map_or("2,7,8,0", String::as_str))
        .map_err(unsupported)?;
    let preamble = opts.params.get("preamble").map_or("LY", String::as_str);
    let preamble: [u8; 2] = PREAMBLES
        .iter()
        .find(|p| p[..] == *preamble.as_bytes())
        .map(|p| **p)
        .ok_or_else(|| {
            unsupported(format!(
                "preamble `{preamble}`: expected LY, PA, LU, MM, PL or FT"
            ))
        })?;
    let whole = match opts.params.get("size").map(String::as_str) {
        None | Some("payload") => false,
        Some("record") => true,
        Some(o) => {
            return Err(unsupported(format!(
                "size `{o}`: expected payload or record"
            )));
        }
    };
    let stations = station_numbers(recording, MAX_STATION, "LIBERTY").map_err(unsupported)?;
    let width = list_width(&list);
    let size = u16::try_from(width + if whole { 8 } else { 0 })
        .map_err(|_| unsupported("record too long"))?;
    let period_ms = 1000.0 / recording.frame_rate.filter(|r| *r > 0.0).unwrap_or(240.0);
    let frames = recording.frame_count();
    let mut out = Vec::with_capacity(frames * recording.sensors.len() * (8 + width));
    for f in 0..frames {
        let stamp = (f as f64 * period_ms).round() as u32;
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
            let status = sensor.status.as_ref().and_then(|s| s.get(f).copied());
            let error = match (valid, status) {
                (true, _) => 0,
                (false, Some(b)) if b != 0 && b != b' ' => b,
                (false, _) => b'I',
            };
            out.extend_from_slice(&preamble);
            out.extend_from_slice(&[*station, b'P', error, 0]);
            out.extend_from_slice(&size.to_le_bytes());
            for item in &list {
                match item {
                    Item::Position => floats(&mut out, &[p.x, p.y, p.z]),
                    Item::Euler => {
                        let (az, el, roll) = EulerOrder::Zyx.angles_deg(q);
                        floats(&mut out, &[az, el, roll]);
                    }
                    Item::Quaternion => floats(&mut out, &[q.w, q.x, q.y, q.z]),
                    Item::Timestamp => out.extend_from_slice(&stamp.to_le_bytes()),
                    Item::Buttons => out.extend_from_slice(&0u32.to_le_bytes()),
                    Item::Space => out.push(b' '),
                    Item::Crlf => out.extend_from_slice(b"\r\n"),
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
