//! [`TrcReader`]: a TRC header and its rows to a [`Recording`] in the canonical frame.

use kokkaku_model::{
    Axis, AxisConvention, Confidence, FormatInfo, FormatReader, LengthUnit, ReadError,
    ReadErrorKind, ReadOptions, Recording, Sensor, SignedAxis, SourceFrame, WriteError,
    WriteOptions,
};
use kokkaku_readkit::numbers::shorten;
use kokkaku_readkit::text::classic_mac_line_ends;

use crate::error::{ID, at, syntax};
use crate::parse::{self, Body, Field, Header, Lines};

/// The Motion Analysis TRC reader and writer.
pub struct TrcReader;

static INFO: FormatInfo = FormatInfo {
    id: ID,
    name: "Motion Analysis TRC",
    description: "Motion Analysis TRC: marker positions per frame, TAB-separated text, no orientations",
    extensions: &["trc"],
    orientations: false,
};

impl FormatReader for TrcReader {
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
        let mut lines = Lines::new(text);
        let header = parse::header(&mut lines, text, origin, opts)?;
        let mut notes = Vec::new();
        let unit = unit(&header, opts, text, origin, &mut notes)?;
        let (axes, axes_given, description) = axes(opts, origin)?;
        // The conversion is linear: one matrix for axes and unit, applied as rows are read.
        let to_canonical = axes.matrix() * unit.metres();
        let body = parse::body(
            &mut lines,
            header.markers.len(),
            to_canonical,
            text,
            origin,
            opts,
        )?;
        let frame = SourceFrame {
            unit,
            axes,
            // The axes are what TRC files never say; only an explicit `up=` declares them.
            declared: axes_given,
            description,
        };
        to_recording(&header, body, frame, notes, text, origin, opts)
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
            let prefix = std::str::from_utf8(&input[..at]).unwrap_or("");
            Err(syntax(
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

/// A TRC `Units` value as a length unit.
pub(crate) fn unit_from_word(word: &str) -> Option<LengthUnit> {
    Some(match word.to_ascii_lowercase().as_str() {
        "mm" | "millimeters" | "millimetres" => LengthUnit::Millimetres,
        "cm" | "centimeters" | "centimetres" => LengthUnit::Centimetres,
        "m" | "meters" | "metres" => LengthUnit::Metres,
        "in" | "inch" | "inches" => LengthUnit::Inches,
        "ft" | "feet" => LengthUnit::Feet,
        _ => return None,
    })
}

/// The right-handed convention whose `up` file axis is canonical +y, the others kept as close
/// to the canonical x and z as a proper rotation allows.
pub(crate) fn convention_with_up(up: SignedAxis) -> AxisConvention {
    let s = |axis, negative| SignedAxis::new(axis, negative);
    let images = match (up.axis, up.negative) {
        (Axis::Y, false) => return AxisConvention::Y_UP,
        (Axis::Z, false) => return AxisConvention::Z_UP,
        (Axis::Y, true) => [s(Axis::X, false), s(Axis::Y, true), s(Axis::Z, true)],
        (Axis::Z, true) => [s(Axis::X, false), s(Axis::Z, false), s(Axis::Y, true)],
        (Axis::X, false) => [s(Axis::Y, false), s(Axis::X, true), s(Axis::Z, false)],
        (Axis::X, true) => [s(Axis::Y, true), s(Axis::X, false), s(Axis::Z, false)],
    };
    AxisConvention { images }
}

/// The axis convention: `--reader-opt up=…`, else y up (TRC files do not say).
fn axes(opts: &ReadOptions, origin: &str) -> Result<(AxisConvention, bool, String), ReadError> {
    match opts.params.get("up") {
        None => Ok((
            AxisConvention::Y_UP,
            false,
            "as calibrated; assumed right-handed, y up (TRC files do not say)".into(),
        )),
        Some(v) => {
            let up: SignedAxis = v.parse().map_err(|_| {
                ReadError::file(
                    ReadErrorKind::Unsupported,
                    ID,
                    origin,
                    format!(
                        "reader option up=`{v}` is not an axis (expected x, -x, y, -y, z or -z)"
                    ),
                )
            })?;
            Ok((
                convention_with_up(up),
                true,
                format!("right-handed, {up} up (reader option up={v})"),
            ))
        }
    }
}

/// The length unit: `--reader-opt units=…`, else the header's `Units`, else millimetres.
fn unit(
    header: &Header<'_>,
    opts: &ReadOptions,
    text: &str,
    origin: &str,
    notes: &mut Vec<String>,
) -> Result<LengthUnit, ReadError> {
    // An empty `Units` cell says no more than a missing key (a writer that left it blank).
    let file = header
        .get("Units")
        .filter(|f| !f.value.is_empty())
        .map(|f| {
            (
                f,
                unit_from_word(f.value).ok_or_else(|| {
                    syntax(
                        origin,
                        text,
                        f.offset,
                        f.value.len(),
                        format!(
                            "expected a length unit (mm, cm, m, in), found `{}`",
                            shorten(f.value)
                        ),
                    )
                    .with_help("the reader option `units=mm` (or cm, m, in) overrides the header")
                }),
            )
        });
    if let Some(given) = opts.params.get("units") {
        let u = unit_from_word(given).ok_or_else(|| {
            ReadError::file(
                ReadErrorKind::Unsupported,
                ID,
                origin,
                format!("reader option units=`{given}` is not a length unit (mm, cm, m, in)"),
            )
        })?;
        if let Some((f, _)) = file {
            notes.push(format!(
                "units {} from the reader option; the header says `{}`",
                u.short_name(),
                f.value
            ));
        }
        return Ok(u);
    }
    if let Some((_, u)) = file {
        return u;
    }
    notes.push(if header.get("Units").is_some() {
        "the header's `Units` is empty: assumed mm".into()
    } else {
        "no `Units` in the header: assumed mm".into()
    });
    Ok(LengthUnit::Millimetres)
}

/// A header count (`NumFrames`, `NumMarkers`) as a number, if present.
fn count<'a>(
    field: Option<Field<'a>>,
    text: &str,
    origin: &str,
) -> Result<Option<(usize, Field<'a>)>, ReadError> {
    let Some(f) = field else { return Ok(None) };
    if f.value.is_empty() {
        return Ok(None);
    }
    match f.value.parse::<u64>() {
        Ok(n) => Ok(Some((usize::try_from(n).unwrap_or(usize::MAX), f))),
        Err(_) => Err(syntax(
            origin,
            text,
            f.offset,
            f.value.len(),
            format!(
                "expected {} (a whole number), found `{}`",
                f.key,
                shorten(f.value)
            ),
        )),
    }
}

/// Checks a declared count against what the file holds: a note, or with `strict` an error.
fn check_count(
    declared: Option<(usize, Field<'_>)>,
    found: usize,
    what: &str,
    text: &str,
    origin: &str,
    opts: &ReadOptions,
    notes: &mut Vec<String>,
) -> Result<(), ReadError> {
    let Some((n, f)) = declared else {
        return Ok(());
    };
    if n == found {
        return Ok(());
    }
    let message = format!(
        "{} {n} does not match the {found} {what} in the file",
        f.key
    );
    if opts.strict {
        return Err(at(
            ReadErrorKind::Inconsistent,
            origin,
            text,
            f.offset,
            f.value.len(),
            message,
        ));
    }
    notes.push(format!("{message}: the file's {what} are used"));
    Ok(())
}

fn to_recording(
    header: &Header<'_>,
    body: Body,
    frame: SourceFrame,
    mut notes: Vec<String>,
    text: &str,
    origin: &str,
    opts: &ReadOptions,
) -> Result<Recording, ReadError> {
    check_count(
        count(header.get("NumMarkers"), text, origin)?,
        header.markers.len(),
        "markers",
        text,
        origin,
        opts,
        &mut notes,
    )?;
    check_count(
        count(header.get("NumFrames"), text, origin)?,
        body.frames,
        "rows",
        text,
        origin,
        opts,
        &mut notes,
    )?;
    let mut recording = Recording::new(frame);
    recording.frame_rate = frame_rate(header, &body, text, origin, &mut notes)?;
    if body.damaged > 0 {
        let (offset, _) = body.first_damage.unwrap_or((body.data_offset, 0));
        notes.push(format!(
            "{} not a number (first at {}): those samples are marked invalid",
            if body.damaged == 1 {
                "1 cell was".to_owned()
            } else {
                format!("{} cells were", body.damaged)
            },
            kokkaku_model::Location::in_text(text, offset)
        ));
    }
    if body.short_rows > 0 {
        notes.push(format!(
            "{} early (trailing empty cells left out): the missing markers are marked invalid",
            if body.short_rows == 1 {
                "1 row ends".to_owned()
            } else {
                format!("{} rows end", body.short_rows)
            }
        ));
    }
    if body.padded_last {
        notes.push(format!(
            "the last row is short (line {}): its missing cells are marked invalid",
            match kokkaku_model::Location::in_text(text, body.padded_last_at) {
                kokkaku_model::Location::Line { line, offset, .. } =>
                    format!("{line}, byte {offset}"),
                other => other.to_string(),
            }
        ));
    }
    if body.frames == 0 {
        notes.push("the file has no data rows".into());
    }
    let mut metadata = std::collections::BTreeMap::new();
    metadata.insert("PathFileType".to_owned(), header.file_type.join(" "));
    for f in &header.fields {
        metadata.insert(f.key.to_owned(), f.value.to_owned());
    }
    recording.metadata = metadata;
    if header.unnamed > 0 {
        notes.push(if header.unnamed == 1 {
            "1 marker has no name on the names line (its X Y Z labels are there): named M<n> by its place".to_owned()
        } else {
            format!(
                "{} markers have no name on the names line (their X Y Z labels are there): named M<n> by their place",
                header.unnamed
            )
        });
    }
    for (n, (marker, (positions, valid))) in header.markers.iter().zip(body.markers).enumerate() {
        recording.sensors.push(Sensor {
            name: if marker.key.is_empty() {
                format!("M{}", n + 1)
            } else {
                marker.key.to_owned()
            },
            positions,
            orientations: None,
            valid,
            status: None,
        });
    }
    recording.reader_notes = notes;
    Ok(recording)
}

/// `DataRate`, else the rate the time column implies.
fn frame_rate(
    header: &Header<'_>,
    body: &Body,
    text: &str,
    origin: &str,
    notes: &mut Vec<String>,
) -> Result<Option<f64>, ReadError> {
    if let Some(f) = header.get("DataRate").filter(|f| !f.value.is_empty()) {
        let rate: f64 = f.value.parse().map_err(|_| {
            syntax(
                origin,
                text,
                f.offset,
                f.value.len(),
                format!(
                    "expected DataRate (frames per second), found `{}`",
                    shorten(f.value)
                ),
            )
        })?;
        if rate.is_finite() && rate > 0.0 {
            return Ok(Some(rate));
        }
    }
    let from_times = match (body.first_time, body.last_time) {
        (Some(a), Some(b)) if body.frames > 1 && b > a => {
            // Times are printed rounded (0.03333): snap to a whole rate the rounding explains.
            let r = (body.frames - 1) as f64 / (b - a);
            let whole = r.round();
            Some(if whole >= 1.0 && (whole - r).abs() < 1e-3 * whole {
                whole
            } else {
                r
            })
        }
        _ => None,
    };
    notes.push(match from_times {
        Some(r) => format!("no usable DataRate: {r:.4} Hz from the time column"),
        None => "no usable DataRate and no time column to tell the rate".into(),
    });
    Ok(from_times)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_up_axis_gives_a_right_handed_convention_with_that_axis_up() {
        for up in SignedAxis::ALL {
            let c = convention_with_up(up);
            assert!(c.is_valid() && c.is_right_handed(), "{up}: {c}");
            assert_eq!(c.file_up(), up, "{c}");
        }
    }

    #[test]
    fn unit_words() {
        assert_eq!(unit_from_word("MM"), Some(LengthUnit::Millimetres));
        assert_eq!(unit_from_word("in"), Some(LengthUnit::Inches));
        assert_eq!(unit_from_word("furlong"), None);
    }

    const HEAD: &str = "PathFileType\t4\t(X/Y/Z)\tt.trc\n\
        DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n60\t60\t2\t3\tmm\n";

    fn read(text: &str, strict: bool) -> Result<Recording, ReadError> {
        let opts = ReadOptions {
            strict,
            ..ReadOptions::default()
        };
        TrcReader.read(text.as_bytes(), "t.trc", &opts)
    }

    #[test]
    fn unnamed_markers_take_their_place_when_the_names_line_up() {
        let rows = "\t\tX1\tY1\tZ1\tX2\tY2\tZ2\tX3\tY3\tZ3\n\n\
                    1\t0\t1\t2\t3\t4\t5\t6\t7\t8\t9\n2\t0.01667\t1\t2\t3\t4\t5\t6\t7\t8\t9.5\n";
        let text = format!("{HEAD}Frame#\tTime\tA\t\t\t\t\t\tC\t\t\n{rows}");
        let r = read(&text, false).unwrap();
        let names: Vec<&str> = r.sensors.iter().map(|s| s.name.as_str()).collect();
        assert_eq!(names, ["A", "M2", "C"]);
        let near = |p: glam::DVec3, x: f64, y: f64, z: f64| {
            (p - glam::DVec3::new(x, y, z) / 1000.0).length() < 1e-12
        };
        assert!(near(r.sensors[1].positions[0], 4.0, 5.0, 6.0));
        assert!(near(r.sensors[2].positions[1], 7.0, 8.0, 9.5));
        assert!(r.reader_notes.iter().any(|n| n.contains("no name")));
        // Strict keeps the mismatch an error; so do names off their cells.
        assert!(read(&text, true).is_err());
        let off = format!("{HEAD}Frame#\tTime\tA\t\tC\t\t\n{rows}");
        assert!(read(&off, false).is_err());
    }

    #[test]
    fn classic_mac_line_ends_read_as_lf() {
        let text = format!(
            "{HEAD}Frame#\tTime\tA\t\t\tB\t\t\tC\t\t\n\t\tX1\tY1\tZ1\tX2\tY2\tZ2\tX3\tY3\tZ3\n\n\
             1\t0\t1\t2\t3\t4\t5\t6\t7\t8\t9\n2\t0.01667\t1.5\t2\t3\t4\t5\t6\t7\t8\t9\n"
        );
        let want = read(&text, true).unwrap();
        let got = read(&text.replace('\n', "\r"), true).unwrap();
        assert_eq!(got.frame_count(), 2);
        for (g, w) in got.sensors.iter().zip(&want.sensors) {
            assert_eq!(
                (&g.name, &g.positions, &g.valid),
                (&w.name, &w.positions, &w.valid)
            );
        }
        assert!(
            TrcReader
                .sniff(text.replace('\n', "\r").as_bytes())
                .is_some()
        );
    }
}
