//! The labelled CSV writer (`shared/spec/cli.md`, output layout `csv`): long format, one row
//! per frame and sensor, header `frame,time_s,sensor,part,x_m,y_m,z_m,qw,qx,qy,qz,valid`.
//!
//! Positions in metres and orientations (unit quaternions, sensor to world) in the canonical
//! frame as labelling saw it (flip repair, mirror, reflection applied), turned so that the
//! labelled up is `+y` (a no-op unless the file broke its convention). Every sample is
//! written, dropouts too, with `valid` 0; the quaternion cells are empty for a positions-only
//! dialect, `time_s` empty when the file has no rate, `part` empty for an unlabelled sensor.

use glam::DQuat;
use kokkaku_model::{Labeling, Recording, SignedAxis};

use crate::motion::{Row, push_uint, up_rotation};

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
    // As bytes, made a `String` once at the end: every piece is UTF-8 (the names) or ASCII
    // (the rest), and checking each number's few bytes on its own was a third of the time.
    let mut out: Vec<u8> =
        Vec::with_capacity(recording.frame_count() * recording.sensors.len() * 90);
    out.extend_from_slice(CSV_HEADER.as_bytes());
    out.push(b'\n');
    let rate = recording.frame_rate.filter(|r| r.is_finite() && *r > 0.0);
    // `frame,time_s,`: the same for every row of a frame.
    let mut lead = Vec::new();
    let mut row = Row::new();
    for t in 0..recording.frame_count() {
        lead.clear();
        push_uint(&mut lead, t);
        lead.push(b',');
        if let Some(r) = rate {
            row.num6(t as f64 / r, &mut lead);
            row.flush(&mut lead);
        }
        lead.push(b',');
        for (i, s) in recording.sensors.iter().enumerate() {
            let p = u * s.positions[t];
            let q = s.orientations.as_ref().map(|o| {
                let q: DQuat = (u * o[t]).normalize();
                // One sign per rotation: w ≥ 0.
                if q.w < 0.0 { -q } else { q }
            });
            // `frame,time_s,sensor,part,x_m,y_m,z_m,qw,qx,qy,qz,valid`: the numbers written
            // into the row's buffer, then appended in one copy.
            out.extend_from_slice(&lead);
            out.extend_from_slice(names[i].as_bytes());
            out.push(b',');
            out.extend_from_slice(parts[i].as_bytes());
            out.push(b',');
            for v in [p.x, p.y, p.z] {
                row.num6(v, &mut out);
                row.byte(b',', &mut out);
            }
            match q {
                Some(q) => {
                    for v in [q.w, q.x, q.y, q.z] {
                        row.num6(v, &mut out);
                        row.byte(b',', &mut out);
                    }
                }
                None => {
                    for _ in 0..4 {
                        row.byte(b',', &mut out);
                    }
                }
            }
            row.byte(if s.valid[t] { b'1' } else { b'0' }, &mut out);
            row.byte(b'\n', &mut out);
            row.flush(&mut out);
        }
    }
    // Valid UTF-8 by construction; the lossy arm is never taken.
    String::from_utf8(out).unwrap_or_else(|e| String::from_utf8_lossy(e.as_bytes()).into_owned())
}

/// A CSV cell: quoted (RFC 4180) when it holds a comma, a quote or a line break.
fn quote(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_owned()
    }
}
