//! [`BvaReader`]: segment blocks to a [`Recording`] in the canonical frame.

use glam::{DQuat, DVec3};
use kokkaku_model::{
    AxisConvention, Confidence, EulerOrder, FormatInfo, FormatReader, LengthUnit, ReadError,
    ReadErrorKind, ReadOptions, Recording, Sensor, SourceFrame, WriteError, WriteOptions,
    quat_from_euler_deg,
};

use kokkaku_readkit::rotation::sin_cos_deg;
use kokkaku_readkit::text::classic_mac_line_ends;

use crate::error::ID;
use crate::parse::{self, Channel, SegmentBlock, UnitWord};

/// The Biovision BVA / VPM reader and writer.
pub struct BvaReader;

static INFO: FormatInfo = FormatInfo {
    id: ID,
    name: "Biovision BVA / VPM",
    description: "Biovision BVA (also VPM): per-segment world position and Z-X-Y Euler rotation, text",
    extensions: &["bva", "vpm"],
    orientations: true,
};

impl FormatReader for BvaReader {
    fn info(&self) -> &'static FormatInfo {
        &INFO
    }

    fn sniff(&self, head: &[u8]) -> Option<Confidence> {
        crate::sniff::sniff(&classic_mac_line_ends(head))
    }

    fn read(&self, input: &[u8], origin: &str, opts: &ReadOptions) -> Result<Recording, ReadError> {
        // A file saved on a classic Mac ends its lines with CR alone: read as LF.
        let input = classic_mac_line_ends(input);
        let text = as_text(&input, origin)?;
        let blocks = parse::file(text, origin, opts)?;
        to_recording(&blocks, text, origin, opts)
    }

    fn has_writer(&self) -> bool {
        true
    }

    fn write(&self, recording: &Recording, opts: &WriteOptions) -> Result<Vec<u8>, WriteError> {
        crate::writer::write(recording, opts)
    }
}

/// The input as text, or an error at the first byte that is not UTF-8.
fn as_text<'a>(input: &'a [u8], origin: &str) -> Result<&'a str, ReadError> {
    match std::str::from_utf8(input) {
        Ok(t) => Ok(t),
        Err(e) => {
            let at = e.valid_up_to();
            // Safe prefix: everything before the fault is valid UTF-8.
            let prefix = std::str::from_utf8(&input[..at]).unwrap_or("");
            Err(ReadError::text(
                ReadErrorKind::Syntax,
                ID,
                origin,
                prefix,
                at,
                0,
                format!(
                    "expected text, found the binary byte 0x{:02x} at byte {at}",
                    input[at]
                ),
            ))
        }
    }
}

fn to_recording(
    blocks: &[SegmentBlock],
    text: &str,
    origin: &str,
    opts: &ReadOptions,
) -> Result<Recording, ReadError> {
    let first = &blocks[0];
    let unit = length_unit(first);
    let mut recording = Recording::new(SourceFrame {
        unit,
        axes: AxisConvention::Y_UP,
        declared: first.units_declared,
        description: "right-handed, y up (BVA world frame)".into(),
    });
    recording.frame_rate = first.frame_rate;
    if !first.units_declared {
        recording
            .reader_notes
            .push("no units line: assumed INCHES, DEGREES, PERCENT".into());
    }
    let frames = blocks.iter().map(SegmentBlock::frames).max().unwrap_or(0);
    for block in blocks {
        if length_unit(block) != unit {
            return Err(mixed(
                block,
                text,
                origin,
                "every segment to use the same length unit",
            ));
        }
        if (block.frame_time - first.frame_time).abs() > 1e-9 {
            recording.reader_notes.push(format!(
                "segment `{}` has frame time {} s, the first segment {} s; the first is used",
                block.name, block.frame_time, first.frame_time
            ));
        }
        if block.frames() < frames {
            if opts.strict {
                return Err(mixed(
                    block,
                    text,
                    origin,
                    "every segment to have the same number of frames",
                ));
            }
            recording.reader_notes.push(format!(
                "segment `{}` has {} frames, others {frames}: padded with invalid samples",
                block.name,
                block.frames()
            ));
        }
        recording
            .sensors
            .push(segment_sensor(block, frames, &mut recording.reader_notes));
    }
    Ok(recording)
}

fn mixed(block: &SegmentBlock, text: &str, origin: &str, expected: &str) -> ReadError {
    ReadError::text(
        ReadErrorKind::Inconsistent,
        ID,
        origin,
        text,
        block.frames_line,
        0,
        format!("segment `{}`: expected {expected}", block.name),
    )
}

/// The block's translation unit (the parser checked every translation column has one).
fn length_unit(block: &SegmentBlock) -> LengthUnit {
    block
        .channels
        .iter()
        .zip(&block.units)
        .find_map(|(c, u)| match (c, u) {
            (Channel::XTran, UnitWord::Length(l)) => Some(*l),
            _ => None,
        })
        .unwrap_or(LengthUnit::Inches)
}

fn segment_sensor(block: &SegmentBlock, frames: usize, notes: &mut Vec<String>) -> Sensor {
    let column = |c: Channel| block.channels.iter().position(|x| *x == c);
    let tran = [
        column(Channel::XTran),
        column(Channel::YTran),
        column(Channel::ZTran),
    ];
    let rot = [
        column(Channel::XRot),
        column(Channel::YRot),
        column(Channel::ZRot),
    ];
    let scale = [
        column(Channel::XScale),
        column(Channel::YScale),
        column(Channel::ZScale),
    ];
    let has_rot = rot.iter().any(Option::is_some);
    let to_degrees = |i: Option<usize>| match i.map(|i| block.units[i]) {
        Some(UnitWord::Radians) => 180.0 / std::f64::consts::PI,
        _ => 1.0,
    };
    let rot_scale = [to_degrees(rot[0]), to_degrees(rot[1]), to_degrees(rot[2])];
    let unit = length_unit(block);
    let width = block.channels.len();

    let mut sensor = Sensor::new(block.name.clone(), frames, has_rot);
    let mut odd_scale = false;
    // `AxisConvention::position_to_canonical` with its matrix and scale taken once.
    let (axes, metres) = (AxisConvention::Y_UP.matrix(), unit.metres());
    for f in 0..frames {
        let Some(row) = block.values.get(f * width..(f + 1) * width) else {
            sensor.valid[f] = false;
            continue;
        };
        let get = |i: Option<usize>| i.map_or(0.0, |i| row[i]);
        let p = DVec3::new(get(tran[0]), get(tran[1]), get(tran[2]));
        let mut valid = p.is_finite();
        // A sample that is not there keeps a zero position, as in the other readers, never a
        // NaN a consumer could trip over.
        sensor.positions[f] = if valid {
            axes * p * metres
        } else {
            DVec3::ZERO
        };
        if let Some(o) = sensor.orientations.as_mut() {
            let (x, y, z) = (
                get(rot[0]) * rot_scale[0],
                get(rot[1]) * rot_scale[1],
                get(rot[2]) * rot_scale[2],
            );
            // R = Rz(ZROT)·Rx(XROT)·Ry(YROT): the DataShop readme's Z-X-Y order.
            let q = quat_from_euler_zxy_deg(z, x, y);
            if q.is_finite() {
                o[f] = q.normalize();
            } else {
                o[f] = DQuat::IDENTITY;
                valid = false;
            }
        }
        sensor.valid[f] = valid;
        odd_scale |= scale
            .iter()
            .flatten()
            .any(|&i| (row[i] - 100.0).abs() > 1e-6);
    }
    if odd_scale {
        notes.push(format!(
            "segment `{}` has scale channels other than 100 %; scale is not kept",
            block.name
        ));
    }
    sensor
}

/// The quaternion of R = Rz(a)·Rx(b)·Ry(c), angles in degrees: what
/// `quat_from_euler_deg(EulerOrder::Zxy, a, b, c)` gives (glam's formula for this order, term
/// for term) to a few units of 1e-16, with readkit's call-free sines instead of libm's, which
/// were a fifth of the reading time. Huge or non-finite angles take the model's path.
#[inline]
fn quat_from_euler_zxy_deg(a: f64, b: f64, c: f64) -> DQuat {
    const LIMIT: f64 = 1.0e12;
    if !(a.abs() <= LIMIT && b.abs() <= LIMIT && c.abs() <= LIMIT) {
        return quat_from_euler_deg(EulerOrder::Zxy, a, b, c);
    }
    // glam: half angles, the middle one negated for this (even-parity) order.
    let (si, ci) = sin_cos_deg(0.5 * a);
    let (sj, cj) = sin_cos_deg(-b * 0.5);
    let (sh, ch) = sin_cos_deg(0.5 * c);
    let cc = ci * ch;
    let cs = ci * sh;
    let sc = si * ch;
    let ss = si * sh;
    DQuat::from_xyzw(
        -(cj * ss + sj * cc),
        cj * cs - sj * sc,
        cj * sc - sj * cs,
        cj * cc + sj * ss,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_zxy_quaternions_match_the_model() {
        let mut worst = 0.0f64;
        for a in (-720..=720).step_by(7) {
            for b in (-180..=180).step_by(11) {
                for c in (-360..=360).step_by(13) {
                    let (a, b, c) = (f64::from(a) * 0.5, f64::from(b) * 1.01, f64::from(c));
                    let q = quat_from_euler_zxy_deg(a, b, c);
                    let q0 = quat_from_euler_deg(EulerOrder::Zxy, a, b, c);
                    let d = (glam::DVec4::from(q) - glam::DVec4::from(q0))
                        .abs()
                        .max_element();
                    worst = worst.max(d);
                }
            }
        }
        assert!(worst < 1e-15, "worst component difference {worst:e}");
        assert!(quat_from_euler_zxy_deg(f64::NAN, 0.0, 0.0).is_nan());
        assert_eq!(
            quat_from_euler_zxy_deg(1e300, 1.0, 2.0),
            quat_from_euler_deg(EulerOrder::Zxy, 1e300, 1.0, 2.0)
        );
    }

    #[test]
    fn bom_and_line_end_variants_read_as_lf() {
        let lf = "Segment: Hips\nFrames: 2\nFrame Time: 0.033333\n\
                  XTRAN YTRAN ZTRAN XROT YROT ZROT\nINCHES INCHES INCHES DEGREES DEGREES DEGREES\n\
                  0.5 38.0 -1.0 10.0 -5.0 2.0\n0.6 38.1 -1.1 11.0 -5.5 2.5\n";
        let opts = ReadOptions::default();
        let want = BvaReader.read(lf.as_bytes(), "t.bva", &opts).unwrap();
        assert_eq!(want.frame_count(), 2);
        for text in [
            lf.replace('\n', "\r"),
            format!("\u{feff}{}", lf.replace('\n', "\r\n")),
        ] {
            let got = BvaReader.read(text.as_bytes(), "t.bva", &opts).unwrap();
            let (g, w) = (&got.sensors[0], &want.sensors[0]);
            assert_eq!(g.positions, w.positions, "{text:?}");
            assert_eq!(g.orientations, w.orientations, "{text:?}");
            assert_eq!(got.frame_rate, want.frame_rate, "{text:?}");
            assert_eq!(BvaReader.sniff(text.as_bytes()), Some(Confidence::CERTAIN));
        }
    }

    #[test]
    fn msvc_nan_words_make_the_sample_invalid() {
        let head = "Segment: Hips\nFrames: 2\nFrame Time: 0.033333\nXTRAN YTRAN ZTRAN\n";
        let opts = ReadOptions::default();
        let text = format!("{head}0.5 38.0 -1.0\n-1.#IND00 1.#QNAN0 NA\n");
        let r = BvaReader.read(text.as_bytes(), "t.bva", &opts).unwrap();
        assert_eq!(r.sensors[0].valid, [true, false]);
        let text = format!("{head}0.5 38.0 -1.0\n1.#XYZ 1 2\n");
        assert!(BvaReader.read(text.as_bytes(), "t.bva", &opts).is_err());
    }
}
