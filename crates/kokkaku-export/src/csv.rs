//! The labelled CSV writer (`shared/spec/cli.md`, output layout `csv`): long format, one row
//! per frame and sensor, header `frame,time_s,sensor,part,x_m,y_m,z_m,qw,qx,qy,qz,valid`.
//!
//! Positions in metres and orientations (unit quaternions, sensor to world) in the canonical
//! frame as labelling saw it (flip repair, mirror, reflection applied), turned so that the
//! labelled up is `+y` (a no-op unless the file broke its convention). Every sample is
//! written, dropouts too, with `valid` 0; the quaternion cells are empty for a positions-only
//! dialect, `time_s` empty when the file has no rate, `part` empty for an unlabelled sensor.

use std::fmt::Write as _;

use glam::DQuat;
use kokkaku_model::{Labeling, Recording, SignedAxis};

use crate::motion::{fmt_num, push_num, up_rotation};

/// The header line, without its newline.
pub const CSV_HEADER: &str = "frame,time_s,sensor,part,x_m,y_m,z_m,qw,qx,qy,qz,valid";

/// Writes the labelled CSV of a cleaned recording.
pub fn write_csv(recording: &Recording, labeling: &Labeling, up: SignedAxis) -> String {
    let u = up_rotation(up);
    let names: Vec<String> = recording.sensors.iter().map(|s| quote(&s.name)).collect();
    let parts: Vec<&str> = (0..recording.sensors.len())
        .map(|i| {
            labeling
                .sensors
                .get(i)
                .and_then(|l| l.part)
                .map_or("", |p| p.name())
        })
        .collect();
    let mut out = String::with_capacity(recording.frame_count() * recording.sensors.len() * 90);
    out.push_str(CSV_HEADER);
    out.push('\n');
    let rate = recording.frame_rate.filter(|r| r.is_finite() && *r > 0.0);
    for t in 0..recording.frame_count() {
        let time = rate.map_or_else(String::new, |r| fmt_num(t as f64 / r, 6));
        for (i, s) in recording.sensors.iter().enumerate() {
            let p = u * s.positions[t];
            let q = s.orientations.as_ref().map(|o| {
                let q: DQuat = (u * o[t]).normalize();
                // One sign per rotation: w ≥ 0.
                if q.w < 0.0 { -q } else { q }
            });
            // `frame,time_s,sensor,part,x_m,y_m,z_m,qw,qx,qy,qz,valid`, the numbers appended
            // in place: a row is eleven numbers, and a `String` for each was most of the time.
            let _ = write!(out, "{t},");
            for cell in [time.as_str(), names[i].as_str(), parts[i]] {
                out.push_str(cell);
                out.push(',');
            }
            for v in [p.x, p.y, p.z] {
                push_num(&mut out, v, 6);
                out.push(',');
            }
            match q {
                Some(q) => {
                    for v in [q.w, q.x, q.y, q.z] {
                        push_num(&mut out, v, 6);
                        out.push(',');
                    }
                }
                None => out.push_str(",,,,"),
            }
            out.push(if s.valid[t] { '1' } else { '0' });
            out.push('\n');
        }
    }
    out
}

/// A CSV cell: quoted (RFC 4180) when it holds a comma, a quote or a line break.
fn quote(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_owned()
    }
}
