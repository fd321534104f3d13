//! Writing a [`Recording`] as ATC3DG binary records, so that
//! [`AscensionTrakstarReader`](crate::AscensionTrakstarReader) reads it back.

use kokkaku_model::{AxisConvention, EulerOrder, LengthUnit, Recording, WriteError, WriteOptions};

use crate::error::ID;
use crate::parse::{PACKED, PADDED};

fn unsupported(what: impl Into<String>) -> WriteError {
    WriteError::Unsupported {
        format: ID,
        what: what.into(),
    }
}

/// Writes every frame as one record per sensor, in file order.
///
/// `unit`: inches (default) or millimetres (the METRIC parameter). `axes` defaults to the
/// transmitter frame. Parameters: `record` (`64`, the padded C struct, default; or `58`),
/// `start_time` (seconds of the first frame, default 0). The frame rate sets the time stamps
/// (default 80 Hz); every sensor of a frame gets the frame's time. Invalid samples are
/// written with zero position and angles; `Sensor::status` is the quality.
pub(crate) fn write(recording: &Recording, opts: &WriteOptions) -> Result<Vec<u8>, WriteError> {
    let unit = match opts.unit {
        None | Some(LengthUnit::Inches) => LengthUnit::Inches,
        Some(LengthUnit::Millimetres) => LengthUnit::Millimetres,
        Some(u) => {
            return Err(unsupported(format!(
                "ATC3DG records are inches or millimetres, not {u}"
            )));
        }
    };
    let axes = opts.axes.unwrap_or(AxisConvention::TRACKER_Z_DOWN);
    let stride = match opts.params.get("record").map(String::as_str) {
        None | Some("64") => PADDED,
        Some("58") => PACKED,
        Some(v) => return Err(unsupported(format!("record={v}: expected 58 or 64"))),
    };
    let start: f64 = match opts.params.get("start_time") {
        None => 0.0,
        Some(v) => v
            .parse()
            .map_err(|_| unsupported(format!("start_time={v}: expected seconds")))?,
    };
    let rate = recording.frame_rate.filter(|r| *r > 0.0).unwrap_or(80.0);
    let frames = recording.frame_count();
    let mut out = Vec::with_capacity(frames * recording.sensors.len() * stride);
    for f in 0..frames {
        let time = start + f as f64 / rate;
        for s in &recording.sensors {
            let valid = s.valid.get(f).copied().unwrap_or(false);
            let mut values = [0.0f64; 6];
            if valid {
                let p = axes
                    .position_from_canonical(s.positions.get(f).copied().unwrap_or_default(), unit);
                values[..3].copy_from_slice(&p.to_array());
                if let Some(q) = s.orientations.as_ref().and_then(|o| o.get(f)) {
                    let (a, e, r) = EulerOrder::Zyx.angles_deg(axes.rotation_from_canonical(*q));
                    values[3..].copy_from_slice(&[a, e, r]);
                }
            }
            for v in values {
                out.extend_from_slice(&v.to_le_bytes());
            }
            out.extend_from_slice(&time.to_le_bytes());
            let quality = s
                .status
                .as_ref()
                .and_then(|st| st.get(f))
                .copied()
                .unwrap_or(0);
            out.extend_from_slice(&u16::from(quality).to_le_bytes());
            out.resize(out.len() + stride - PACKED, 0);
        }
    }
    Ok(out)
}
