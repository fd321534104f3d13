//! [`AscensionTrakstarTextReader`]: `PyTrak` log rows to a [`Recording`] in the canonical frame,
//! one frame per round of sensors.

use glam::{DMat3, DVec3};
use kokkaku_model::{
    AxisConvention, Confidence, FormatInfo, FormatReader, LengthUnit, ReadError, ReadErrorKind,
    ReadOptions, Recording, Sensor, SourceFrame, WriteError, WriteOptions,
};
use kokkaku_readkit::numbers::find_byte;
use kokkaku_readkit::rotation::euler_zyx_deg_to_quats;
use kokkaku_readkit::stations::rotate_quat;
use kokkaku_readkit::text::{classic_mac_line_ends, legacy_comment_bytes};

use crate::error::{ID, at, file};
use crate::parse::{self, Layout, Row};

/// The trakSTAR text log (`PyTrak` / Expyriment) reader and writer.
pub struct AscensionTrakstarTextReader;

static INFO: FormatInfo = FormatInfo {
    id: ID,
    name: "Ascension trakSTAR text log (PyTrak / Expyriment)",
    description: "Ascension trakSTAR / driveBAY text logs as PyTrak and Expyriment write them: \
                  # comments, then time,sensor,x,y,z[,a,e,r][,quality] rows",
    extensions: &["xpd", "csv"],
    orientations: true,
};

impl FormatReader for AscensionTrakstarTextReader {
    fn info(&self) -> &'static FormatInfo {
        &INFO
    }

    fn sniff(&self, head: &[u8]) -> Option<Confidence> {
        crate::sniff::sniff(&legacy_comment_bytes(&classic_mac_line_ends(head)))
    }

    fn read(&self, input: &[u8], origin: &str, opts: &ReadOptions) -> Result<Recording, ReadError> {
        // A log saved on a classic Mac (or by Excel's "CSV (Macintosh)") ends lines with CR
        // alone: read as LF. Expyriment writes its comments in the Windows code page
        // (`coding: cp1252`): a subject's name with `é` is not UTF-8, and no setting is lost
        // by reading those bytes as `?`.
        let lf = classic_mac_line_ends(input);
        // Only a file that failed and is not UTF-8 is mended and read again, so a text file
        // is checked once, as before.
        match read(&lf, origin, opts) {
            Err(e) if std::str::from_utf8(&lf).is_err() => {
                let mended = legacy_comment_bytes(&lf);
                if *mended == *lf {
                    return Err(e);
                }
                let mut recording = read(&mended, origin, opts)?;
                recording.reader_notes.push(
                    "comment lines hold bytes that are not UTF-8 (a Windows code page, as Expyriment's `coding: cp1252`): read as `?`"
                        .into(),
                );
                Ok(recording)
            }
            other => other,
        }
    }

    fn has_writer(&self) -> bool {
        true
    }

    fn write(&self, recording: &Recording, opts: &WriteOptions) -> Result<Vec<u8>, WriteError> {
        crate::writer::write(recording, opts)
    }
}

struct Params {
    unit: Option<LengthUnit>,
    millis: Option<bool>,
    rate: Option<f64>,
}

fn params(opts: &ReadOptions, origin: &str) -> Result<Params, ReadError> {
    let bad = |key: &str, v: &str, expected: &str| {
        file(
            ReadErrorKind::Unsupported,
            origin,
            format!("reader option {key}={v}: expected {expected}"),
        )
    };
    let get = |k: &str| opts.params.get(k).map(|v| v.trim());
    let unit = match get("units") {
        None => None,
        Some(v) => Some(unit_word(v).ok_or_else(|| bad("units", v, "in or mm"))?),
    };
    let millis = match get("time") {
        None => None,
        Some("ms") => Some(true),
        Some("s") => Some(false),
        Some(v) => return Err(bad("time", v, "ms or s")),
    };
    let rate = match get("rate") {
        None => None,
        Some(v) => match v.parse::<f64>() {
            Ok(r) if r.is_finite() && r > 0.0 => Some(r),
            _ => return Err(bad("rate", v, "a frame rate in hertz")),
        },
    };
    Ok(Params { unit, millis, rate })
}

/// The unit a word names (`in`, `inches`, `mm`, `millimetres`, `metric`).
fn unit_word(v: &str) -> Option<LengthUnit> {
    match v.trim().to_ascii_lowercase().as_str() {
        "in" | "inch" | "inches" => Some(LengthUnit::Inches),
        "mm" | "millimetres" | "millimeters" | "metric" => Some(LengthUnit::Millimetres),
        _ => None,
    }
}

/// The input as text, or an error at the first byte that is not UTF-8.
fn as_text<'a>(input: &'a [u8], origin: &str) -> Result<&'a str, ReadError> {
    std::str::from_utf8(input).map_err(|e| {
        let good = e.valid_up_to();
        let prefix = std::str::from_utf8(&input[..good]).unwrap_or("");
        at(
            ReadErrorKind::Syntax,
            origin,
            prefix,
            good,
            0,
            format!("expected text, found the byte 0x{:02x}", input[good]),
        )
    })
}

/// What the comment lines said.
#[derive(Default)]
struct Comments {
    first: Option<String>,
    expyriment: bool,
    unit: Option<LengthUnit>,
}

/// A header error with help when the header is cut by `;` or TABs: a log re-saved by a
/// spreadsheet may have traded `PyTrak`'s commas for those (and its points for decimal
/// commas), which the generic table reader reads.
fn delimiter_help(e: ReadError, header: &str) -> ReadError {
    match [';', '\t']
        .into_iter()
        .find(|d| !header.contains(',') && header.contains(*d))
    {
        Some(d) => e.with_help(format!(
            "the header's cells are separated by {} (a spreadsheet's re-save?), not PyTrak's commas: `--format table --reader-opt axes=tracker` reads such a table",
            if d == ';' { "`;`" } else { "TABs" }
        )),
        None => e,
    }
}

/// The note on malformed rows skipped: how many, and the first one's line and byte offset.
fn skipped_note(skipped: usize, text: &str, first: usize) -> String {
    let at = match kokkaku_model::Location::in_text(text, first) {
        kokkaku_model::Location::Line { line, offset, .. } => format!("{line}, byte {offset}"),
        other => other.to_string(),
    };
    format!(
        "{skipped} malformed rows skipped (wrong cell count or text where a number belongs), the first at line {at}"
    )
}

fn read(input: &[u8], origin: &str, opts: &ReadOptions) -> Result<Recording, ReadError> {
    if input.is_empty() {
        return Err(file(
            ReadErrorKind::Empty,
            origin,
            "empty file: expected a PyTrak log",
        ));
    }
    let p = params(opts, origin)?;
    let text = as_text(input, origin)?;
    let mut comments = Comments::default();
    let mut header = None;
    for (off, line) in parse::lines(text) {
        let t = line.trim_start_matches('\u{feff}').trim();
        if t.is_empty() {
            continue;
        }
        if let Some(c) = t.strip_prefix('#') {
            comment(&mut comments, c);
            continue;
        }
        header = Some((off, line));
        break;
    }
    let Some((hoff, hline)) = header else {
        return Err(file(
            ReadErrorKind::Truncated,
            origin,
            "expected a header row (time,sensor,x,y,z…), found only comments",
        ));
    };
    let layout = parse::layout(hline).map_err(|expected| {
        let e = at(
            ReadErrorKind::Syntax,
            origin,
            text,
            hoff,
            hline.len(),
            format!("header row: expected {expected} (time,sensor,x,y,z[,a,e,r][,quality])"),
        );
        delimiter_help(e, hline)
    })?;
    let bytes = text.as_bytes();
    // Data start after the header's line ending.
    let mut pos = find_byte(b'\n', &bytes[hoff..]).map_or(bytes.len(), |i| hoff + i + 1);
    // Rows are about as long as the first one; the bound is the input, never a declared count.
    let first_row = find_byte(b'\n', &bytes[pos..]).map_or(bytes.len() - pos, |i| i + 1);
    let mut rows: Vec<Row> = Vec::with_capacity((bytes.len() - pos) / first_row.max(8) + 16);
    let mut skipped = 0;
    let mut last_bad = None;
    let mut first_bad = None;
    while pos < bytes.len() {
        if let Some((r, used)) = parse::fast_row(&text[pos..], &layout) {
            rows.push(r);
            pos += used;
            continue;
        }
        // Anything the fast path does not take goes through the grammar, line by line.
        let off = pos;
        let end = find_byte(b'\n', &bytes[pos..]).map_or(bytes.len(), |i| pos + i);
        pos = end + 1;
        let line = &text[off..end];
        let line = line.strip_suffix('\r').unwrap_or(line);
        if line.trim().is_empty() || line.trim_start().starts_with('#') {
            continue;
        }
        match parse::row(line, &layout) {
            Ok(r) => rows.push(r),
            Err(e) => {
                if opts.strict {
                    return Err(at(
                        ReadErrorKind::Syntax,
                        origin,
                        text,
                        off + e.at,
                        e.len,
                        format!("expected {}", e.expected),
                    )
                    .with_help("without --strict the reader skips the row and counts it"));
                }
                skipped += 1;
                last_bad = Some(off);
                first_bad.get_or_insert(off);
            }
        }
    }
    if rows.is_empty() {
        let offset = last_bad.unwrap_or(text.len());
        return Err(at(
            ReadErrorKind::Truncated,
            origin,
            text,
            offset,
            0,
            "expected data rows after the header",
        ));
    }
    let mut recording = assemble(&rows, &layout, &p, &comments, origin, opts)?;
    if let Some(first) = first_bad {
        recording
            .reader_notes
            .push(skipped_note(skipped, text, first));
    }
    Ok(recording)
}

fn comment(c: &mut Comments, line: &str) {
    let t = line.trim();
    if c.first.is_none() {
        c.first = Some(t.to_owned());
    }
    if t.to_ascii_lowercase().starts_with("expyriment") {
        c.expyriment = true;
    }
    if let Some(v) = t
        .strip_prefix("units:")
        .or_else(|| t.strip_prefix("Units:"))
    {
        c.unit = unit_word(v);
    }
}

/// Two sensor names are the same: a byte loop, because names are a few bytes and a call to
/// `memcmp` per row cost more than the comparison.
#[inline]
fn same(a: &str, b: &str) -> bool {
    a.len() == b.len() && a.bytes().zip(b.bytes()).all(|(x, y)| x == y)
}

/// Frame and sensor of every row: a frame is complete when a sensor repeats.
fn place<'a>(rows: &[Row<'a>]) -> (Vec<(usize, usize)>, Vec<&'a str>) {
    let mut names: Vec<&str> = Vec::new();
    let mut seen: Vec<bool> = Vec::new();
    let mut out = Vec::with_capacity(rows.len());
    let mut frame = 0;
    let mut guess = 0;
    for r in rows {
        // Rows cycle through the sensors, so the next name is usually the guess.
        let i = if names.get(guess).is_some_and(|n| same(n, r.sensor)) {
            guess
        } else if let Some(i) = names.iter().position(|n| same(n, r.sensor)) {
            i
        } else {
            names.push(r.sensor);
            seen.push(false);
            names.len() - 1
        };
        if seen[i] {
            seen.fill(false);
            frame += 1;
        }
        seen[i] = true;
        out.push((frame, i));
        guess = (i + 1) % names.len();
    }
    (out, names)
}

fn assemble(
    rows: &[Row],
    layout: &Layout,
    p: &Params,
    comments: &Comments,
    origin: &str,
    opts: &ReadOptions,
) -> Result<Recording, ReadError> {
    let (placed, names) = place(rows);
    let frames = placed.last().map_or(0, |(f, _)| f + 1);
    if frames > opts.max_frames || names.len() > opts.max_sensors {
        return Err(file(
            ReadErrorKind::Limit,
            origin,
            format!(
                "{frames} frames of {} sensors exceed the reader limits",
                names.len()
            ),
        ));
    }
    if names.len() * frames > 2 * rows.len() + 256 {
        return Err(file(
            ReadErrorKind::Inconsistent,
            origin,
            format!(
                "{} rows of {} sensors do not make regular frames: expected every sensor once \
                 per frame",
                rows.len(),
                names.len()
            ),
        ));
    }
    let mut notes = Vec::new();
    let (unit, declared) = choose_unit(rows, p.unit.or(comments.unit), &mut notes);
    let axes = AxisConvention::TRACKER_Z_DOWN;
    let mut recording = Recording::new(SourceFrame {
        unit,
        axes,
        declared,
        description: format!(
            "x forward, y right, z down, {} (Ascension transmitter frame)",
            unit.short_name()
        ),
    });
    // Sensors sorted by number when every name is one, else in order of appearance.
    let mut order: Vec<usize> = (0..names.len()).collect();
    let numbers: Vec<Option<i64>> = names.iter().map(|n| n.parse().ok()).collect();
    if numbers.iter().all(Option::is_some) {
        order.sort_by_key(|i| numbers[*i]);
    }
    let mut slot = vec![0; names.len()];
    for (k, i) in order.iter().enumerate() {
        slot[*i] = k;
        let mut s = Sensor::new(names[*i], frames, layout.angles);
        s.valid.fill(false);
        if layout.quality {
            s.status = Some(vec![0; frames]);
        }
        recording.sensors.push(s);
    }
    let times = fill(
        &mut recording.sensors,
        rows,
        &placed,
        &slot,
        axes.matrix(),
        unit.metres(),
        frames,
    );
    let (rate, millis) = rate(&times, p.millis.or(comments.expyriment.then_some(true)));
    recording.frame_rate = p.rate.or(rate);
    if layout.time {
        recording
            .metadata
            .insert("time_unit".into(), if millis { "ms" } else { "s" }.into());
        if p.millis.is_none() && !comments.expyriment && rate.is_some() {
            notes.push(format!(
                "time column read as {} (from the size of the steps); --reader-opt time=ms|s \
                 overrides",
                if millis { "milliseconds" } else { "seconds" }
            ));
        }
    }
    if let Some(c) = &comments.first {
        recording.metadata.insert("comment".into(), c.clone());
    }
    recording.reader_notes = notes;
    Ok(recording)
}

/// Puts every row's sample into its sensor's frame, in the canonical frame (`m`, `scale`);
/// returns the time of each frame (its first row's).
fn fill(
    sensors: &mut [Sensor],
    rows: &[Row],
    placed: &[(usize, usize)],
    slot: &[usize],
    m: DMat3,
    scale: f64,
    frames: usize,
) -> Vec<f64> {
    // The angles go through the batch conversion a block at a time (no buffer the size of the
    // take); the rest of a row is placed as it comes.
    const BLOCK: usize = 256;
    let mut times = vec![f64::NAN; frames];
    let mut angles: Vec<[f64; 3]> = Vec::with_capacity(BLOCK);
    let mut quats = Vec::with_capacity(BLOCK);
    let oriented = sensors.first().is_some_and(|s| s.orientations.is_some());
    for (block, places) in rows.chunks(BLOCK).zip(placed.chunks(BLOCK)) {
        if oriented {
            angles.clear();
            angles.extend(
                block
                    .iter()
                    .map(|r| [r.values[3], r.values[4], r.values[5]]),
            );
            quats.clear();
            euler_zyx_deg_to_quats(&angles, &mut quats);
        }
        for (k, (r, (f, i))) in block.iter().zip(places).enumerate() {
            let s = &mut sensors[slot[*i]];
            let [x, y, z, ..] = r.values;
            let pos = DVec3::new(x, y, z);
            s.positions[*f] = m * pos * scale;
            let mut valid = pos.is_finite();
            if let Some(o) = s.orientations.as_mut() {
                let q = quats[k];
                if q.is_finite() {
                    o[*f] = rotate_quat(m, q);
                } else {
                    valid = false;
                }
            }
            // All zeros: the tracker's "no data".
            valid &= r.values.iter().any(|v| *v != 0.0);
            s.valid[*f] = valid;
            if let Some(st) = s.status.as_mut() {
                st[*f] = r.quality.min(255) as u8;
            }
            if times[*f].is_nan() {
                times[*f] = r.time;
            }
        }
    }
    times
}

/// The length unit: given (option or `# units:` comment), else millimetres when positions
/// exceed 200 (over 5 m in inches), else inches; a note says which was chosen.
fn choose_unit(
    rows: &[Row],
    given: Option<LengthUnit>,
    notes: &mut Vec<String>,
) -> (LengthUnit, bool) {
    if let Some(u) = given {
        (u, true)
    } else {
        let max = rows
            .iter()
            .flat_map(|r| r.values[..3].iter().map(|v| v.abs()))
            .filter(|v| v.is_finite())
            .fold(0.0f64, f64::max);
        if max > 200.0 {
            notes.push(format!(
                "millimetres chosen from plausibility (positions reach {max:.0}, over 5 m in \
                 inches); --reader-opt units=in|mm overrides"
            ));
            (LengthUnit::Millimetres, false)
        } else {
            notes.push(
                "inches assumed (the ATC3DG default, METRIC off); --reader-opt units=in|mm \
                 overrides"
                    .to_owned(),
            );
            (LengthUnit::Inches, false)
        }
    }
}

/// Frames per second from the frame times, and whether they are milliseconds (given, else
/// steps over 1 — a tracker runs faster than 1 Hz). The mean of the steps up to 1.5 times the
/// median (dropped rows do not slow it), snapped to whole hertz within 1 %.
fn rate(times: &[f64], millis: Option<bool>) -> (Option<f64>, bool) {
    let mut dts: Vec<f64> = times
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|d| d.is_finite() && *d > 0.0)
        .collect();
    if dts.is_empty() {
        return (None, millis.unwrap_or(false));
    }
    dts.sort_by(f64::total_cmp);
    let median = dts[dts.len() / 2];
    let millis = millis.unwrap_or(median > 1.0);
    let normal: Vec<f64> = dts.into_iter().filter(|d| *d <= 1.5 * median).collect();
    let mean = normal.iter().sum::<f64>() / normal.len() as f64;
    let r = if millis { 1000.0 } else { 1.0 } / mean;
    let whole = r.round();
    let r = if whole >= 1.0 && (r - whole).abs() <= 0.01 * whole {
        whole
    } else {
        r
    };
    (Some(r), millis)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn expyriment_steps_give_240_hz() {
        let t = [2533.0, 2537.0, 2541.0, 2545.0, 2549.0, 2553.0, 2558.0];
        assert_eq!(rate(&t, None), (Some(240.0), true));
        let s: Vec<f64> = (0..10).map(|i| f64::from(i) / 80.0).collect();
        assert_eq!(rate(&s, None), (Some(80.0), false));
    }

    #[test]
    fn a_frame_ends_when_a_sensor_repeats() {
        let r = |s| Row {
            time: 0.0,
            sensor: s,
            values: [1.0; 6],
            quality: 0,
        };
        let rows = [r("0"), r("1"), r("0"), r("1"), r("1")];
        let (p, names) = place(&rows);
        assert_eq!(names, vec!["0", "1"]);
        assert_eq!(p, vec![(0, 0), (0, 1), (1, 0), (1, 1), (2, 1)]);
    }

    #[test]
    fn code_page_comments_and_mac_line_ends_read_as_the_plain_log() {
        let plain = "#Expyriment 0.7.0, .trakStar_data.xpd-file, coding: cp1252\n#s id: Renee\n\
                     subject_id,time,sensor,x,y,z\nNone,0,0,1.5,2,3\nNone,0,1,4,5,6\n\
                     None,4,0,1.75,2,3\nNone,4,1,4,5.5,6\n";
        let reader = AscensionTrakstarTextReader;
        let opts = ReadOptions::default();
        let want = reader.read(plain.as_bytes(), "t.xpd", &opts).unwrap();
        assert_eq!(want.frame_count(), 2);
        // `Renée` in cp1252: one byte 0xe9, not UTF-8.
        let mut cp1252 = plain.as_bytes().to_vec();
        cp1252[plain.find("Renee").unwrap() + 3] = 0xe9;
        let mac = plain.replace('\n', "\r").into_bytes();
        for bytes in [cp1252, mac] {
            let got = reader.read(&bytes, "t.xpd", &opts).unwrap();
            assert!(reader.sniff(&bytes).is_some());
            for (g, w) in got.sensors.iter().zip(&want.sensors) {
                assert_eq!((&g.positions, &g.valid), (&w.positions, &w.valid));
            }
        }
        // The same byte in a data row is still not text.
        let mut data = plain.as_bytes().to_vec();
        let row = plain.find("1.75").unwrap();
        data[row] = 0xe9;
        assert!(reader.read(&data, "t.xpd", &opts).is_err());
    }
}
