//! [`TableReader`]: a delimited table to a [`Recording`] in the canonical frame.
//!
//! The steps: the preamble (skipped rows, comment lines with `# key: value` settings), the
//! header and its layout (from the column names, or from a dialect's column map), the rows
//! (wide: one per frame; long: one per sensor and frame), then units, axes and rate (each
//! from the reader options, the dialect, the file, or a guess, in that order).

// The row loop and the layout builder are one pass over the grammar each; splitting them
// would scatter their state across helpers. `match` on `Option` reads better than
// `if let … else` where both arms do work.
#![allow(clippy::too_many_lines, clippy::single_match_else)]

use std::borrow::Cow;

use glam::{DQuat, DVec3};
use kokkaku_model::{
    AxisConvention, Confidence, EulerOrder, FormatInfo, FormatReader, LengthUnit, Location,
    ReadError, ReadErrorKind, ReadOptions, Recording, Sensor, SourceFrame, WriteError,
    WriteOptions, quat_from_euler_deg,
};
use kokkaku_readkit::numbers::shorten;
use kokkaku_readkit::text::{classic_mac_line_ends, legacy_comment_bytes};

use crate::columns::{self, Channel, Column, Role, TimeUnit};
use crate::dialect::{self, Delimiter, Dialect};
use crate::error::{ID, at, syntax};
use crate::parse::{self, Line, Lines, RowCell, Value};

/// The plain delimited table reader and writer.
pub struct TableReader;

static INFO: FormatInfo = FormatInfo {
    id: ID,
    name: "Delimited table (CSV / TSV / whitespace)",
    description: "plain delimited tables of sensor positions and orientations, wide or long, laid out by the header or a YAML dialect",
    extensions: &["csv", "tsv", "txt"],
    orientations: true,
};

impl FormatReader for TableReader {
    fn info(&self) -> &'static FormatInfo {
        &INFO
    }

    fn sniff(&self, head: &[u8]) -> Option<Confidence> {
        crate::sniff::sniff(
            &legacy_header_bytes(legacy_comment_bytes(&classic_mac_line_ends(head))).0,
        )
    }

    fn read(&self, input: &[u8], origin: &str, opts: &ReadOptions) -> Result<Recording, ReadError> {
        // Excel's "CSV (Macintosh)" ends lines with a lone CR: read as LF, offsets kept.
        let lf = classic_mac_line_ends(input);
        // A lab's `#` comments in a Windows code page (a name with `ü`, `µs`) are not UTF-8;
        // they carry only ASCII settings, so those bytes read as `?` (a note says so).
        // So may the header's names be (`Hüfte_x`, `Tête_x`): read as `H?fte`, `T?te`.
        // Only a file that is not UTF-8 is looked at again, so a text file is checked once.
        let mended;
        let (text, mended_comments, mended_header) = match std::str::from_utf8(&lf) {
            Ok(text) => (text, false, false),
            Err(_) => {
                let comments = legacy_comment_bytes(&lf);
                let in_comments = *comments != *lf;
                let (bytes, in_header) = legacy_header_bytes(comments);
                mended = bytes;
                (as_text(&mended, origin)?, in_comments, in_header)
            }
        };
        let dialect = match opts.params.get("dialect") {
            Some(yaml) => {
                let name = opts
                    .params
                    .get("dialect_origin")
                    .map_or("dialect", String::as_str);
                dialect::parse(yaml, name)?
            }
            None => Dialect::default(),
        };
        let settings = Settings::new(&dialect, opts, origin)?;
        let mut recording = read_table(text, origin, opts, &dialect, settings)?;
        if mended_comments {
            recording.reader_notes.push(
                "comment lines hold bytes that are not UTF-8 (a Windows code page): read as `?`"
                    .into(),
            );
        }
        if mended_header {
            recording.reader_notes.push(
                "the header holds bytes that are not UTF-8 (a Windows code page): read as `?` in the column names"
                    .into(),
            );
        }
        Ok(recording)
    }

    fn has_writer(&self) -> bool {
        true
    }

    fn write(&self, recording: &Recording, opts: &WriteOptions) -> Result<Vec<u8>, WriteError> {
        crate::writer::write(recording, opts)
    }
}

/// `bytes` with every non-ASCII byte of the header line (the first line that is neither blank
/// nor a `#` comment) turned into `?`, when that line is not UTF-8: a header written in a
/// Windows code page (`true` then). The same length, so offsets stay the file's; a data row
/// that is not UTF-8 is still an error at its byte.
fn legacy_header_bytes(bytes: Cow<'_, [u8]>) -> (Cow<'_, [u8]>, bool) {
    if std::str::from_utf8(&bytes).is_ok() {
        return (bytes, false);
    }
    let mut start = if bytes.starts_with(b"\xef\xbb\xbf") {
        3
    } else {
        0
    };
    while start < bytes.len() {
        let end = bytes[start..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(bytes.len(), |i| start + i);
        let line = &bytes[start..end];
        let body = line.trim_ascii_start();
        if body.is_empty() || body.starts_with(b"#") {
            start = end + 1;
            continue;
        }
        if std::str::from_utf8(line).is_ok() {
            return (bytes, false);
        }
        let mut out = bytes.into_owned();
        for b in &mut out[start..end] {
            if *b >= 0x80 {
                *b = b'?';
            }
        }
        return (Cow::Owned(out), true);
    }
    (bytes, false)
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

/// Where a setting came from, for the notes and `SourceFrame::declared`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum From {
    Option,
    Dialect,
    File,
}

/// The settings the options and the dialect fix before the file is read; the file's own
/// comments and column names fill in the rest.
struct Settings {
    units: Option<(LengthUnit, From)>,
    axes: Option<(AxisConvention, From)>,
    radians: Option<(bool, From)>,
    order: EulerOrder,
    rate: Option<(f64, From)>,
    flag_duplicates: bool,
    /// Decimal commas (`1,5`): the option, else detected from the first data row (`File`).
    decimal_comma: Option<(bool, From)>,
}

fn option_error(origin: &str, key: &str, value: &str, expected: &str) -> ReadError {
    ReadError::file(
        ReadErrorKind::Unsupported,
        ID,
        origin,
        format!("reader option {key}=`{value}`: expected {expected}"),
    )
}

impl Settings {
    fn new(d: &Dialect, opts: &ReadOptions, origin: &str) -> Result<Self, ReadError> {
        let p = &opts.params;
        let units = match p.get("units") {
            Some(v) => Some((
                dialect::unit(v)
                    .ok_or_else(|| option_error(origin, "units", v, "mm, cm, m, in or ft"))?,
                From::Option,
            )),
            None => d.units.map(|u| (u, From::Dialect)),
        };
        let axes = if let Some(v) = p.get("axes") {
            Some((
                dialect::axes(v).ok_or_else(|| {
                    option_error(
                        origin,
                        "axes",
                        v,
                        "`tracker` or three signed axes (`+z,-x,-y`)",
                    )
                })?,
                From::Option,
            ))
        } else if let Some(v) = p.get("up") {
            Some((
                dialect::up_axis(v)
                    .ok_or_else(|| option_error(origin, "up", v, "x, -x, y, -y, z or -z"))?,
                From::Option,
            ))
        } else {
            d.axes.map(|a| (a, From::Dialect))
        };
        let radians = match p.get("angles").map(String::as_str) {
            Some("deg" | "degrees") => Some((false, From::Option)),
            Some("rad" | "radians") => Some((true, From::Option)),
            Some(v) => return Err(option_error(origin, "angles", v, "`deg` or `rad`")),
            None => d.radians.map(|r| (r, From::Dialect)),
        };
        let order = match p.get("angle_order") {
            Some(v) => dialect::euler_order(v).ok_or_else(|| {
                option_error(origin, "angle_order", v, "zyx, zxy, yxz, yzx, xyz or xzy")
            })?,
            None => d.angle_order.unwrap_or(EulerOrder::Zyx),
        };
        let rate = match p.get("rate") {
            Some(v) => Some((
                v.parse::<f64>()
                    .ok()
                    .filter(|r| r.is_finite() && *r > 0.0)
                    .ok_or_else(|| option_error(origin, "rate", v, "a frame rate in hertz"))?,
                From::Option,
            )),
            None => d.rate.map(|r| (r, From::Dialect)),
        };
        let flag_duplicates = match p.get("duplicates").map(String::as_str) {
            Some("flag") => true,
            Some("keep") => false,
            Some(v) => return Err(option_error(origin, "duplicates", v, "`flag` or `keep`")),
            None => d.duplicates.unwrap_or(true),
        };
        let decimal_comma = match p.get("decimal").map(String::as_str) {
            Some("comma") => Some((true, From::Option)),
            Some("point") => Some((false, From::Option)),
            Some(v) => return Err(option_error(origin, "decimal", v, "`comma` or `point`")),
            None => None,
        };
        Ok(Settings {
            units,
            axes,
            radians,
            order,
            rate,
            flag_duplicates,
            decimal_comma,
        })
    }

    /// A `# key: value` comment line before the header (the writer's, or a lab's) fills in
    /// what the options and the dialect left open.
    fn comment(&mut self, body: &str) {
        let Some((k, v)) = body.split_once([':', '=']) else {
            return;
        };
        let (k, v) = (k.trim().to_ascii_lowercase(), v.trim());
        match k.as_str() {
            "units" if self.units.is_none() => {
                self.units = dialect::unit(v).map(|u| (u, From::File));
            }
            "axes" if self.axes.is_none() => {
                self.axes = dialect::axes(v).map(|a| (a, From::File));
            }
            "up" if self.axes.is_none() => {
                self.axes = dialect::up_axis(v).map(|a| (a, From::File));
            }
            "angles" if self.radians.is_none() => {
                self.radians = match v {
                    "deg" | "degrees" => Some((false, From::File)),
                    "rad" | "radians" => Some((true, From::File)),
                    _ => None,
                };
            }
            "rate" if self.rate.is_none() => {
                self.rate = v
                    .trim_end_matches("Hz")
                    .trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|r| r.is_finite() && *r > 0.0)
                    .map(|r| (r, From::File));
            }
            _ => {}
        }
    }
}

/// The columns of one sensor.
#[derive(Clone, Debug, Default)]
struct SensorColumns {
    name: String,
    pos: [Option<usize>; 3],
    quat: [Option<usize>; 4],
    euler: [Option<usize>; 3],
    valid: Option<usize>,
}

impl SensorColumns {
    fn oriented(&self) -> bool {
        self.quat[0].is_some() || self.euler[0].is_some()
    }
}

/// The layout of a table: which column is what.
#[derive(Debug, Default)]
struct Layout {
    /// Long: one row per sensor and frame, the sensor named by `sensor`; `sensors` holds one
    /// template. Wide: one row per frame.
    sensor: Option<usize>,
    time: Option<(usize, TimeUnit)>,
    frame: Option<usize>,
    valid: Option<usize>,
    sensors: Vec<SensorColumns>,
    width: usize,
    ignored: Vec<String>,
    /// Unit hints of the position columns (`x (mm)`), and of the angle columns.
    unit_hint: Option<LengthUnit>,
    radians_hint: Option<bool>,
    /// A row of units under the header was read as such.
    units_row: bool,
}

impl Layout {
    fn has_validity(&self) -> bool {
        self.valid.is_some() || self.sensors.iter().any(|s| s.valid.is_some())
    }
}

/// A layout error at the header.
fn header_error(
    origin: &str,
    text: &str,
    header: Line<'_>,
    message: impl Into<String>,
) -> ReadError {
    syntax(origin, text, header.offset, header.text.len(), message).with_help(
        "describe the columns with `--dialect FILE.yaml` (see the table reader's README)",
    )
}

/// The layout from classified header cells.
fn layout(
    classified: &[(usize, Column<'_>, Option<&str>, &str)],
    width: usize,
    header: Line<'_>,
    text: &str,
    origin: &str,
) -> Result<Layout, ReadError> {
    let mut l = Layout {
        width,
        ..Layout::default()
    };
    // Per sensor key, the plain x/y/z columns and a bare w, decided once all are seen.
    let mut plain: Vec<[Option<usize>; 4]> = Vec::new();
    let mut positioned: Vec<bool> = Vec::new();
    let mut unit_hints: Vec<LengthUnit> = Vec::new();
    for &(i, column, hint, raw) in classified {
        let clash = |what: &str| {
            header_error(
                origin,
                text,
                header,
                format!(
                    "column `{}` ({}) gives {what} a second time",
                    shorten(raw.trim()),
                    i + 1
                ),
            )
        };
        match column {
            // Loggers often write a second clock (`time` and `timestamp`, seconds beside
            // host milliseconds): the first one is the time, later ones are not used (named
            // in the note), rather than refusing a take over a redundant column.
            Column::Time(u) => {
                if l.time.is_none() {
                    l.time = Some((i, u));
                } else {
                    l.ignored.push(raw.trim().to_owned());
                }
            }
            Column::Frame => {
                if l.frame.replace(i).is_some() {
                    return Err(clash("the frame number"));
                }
            }
            Column::Sensor => {
                if l.sensor.replace(i).is_some() {
                    return Err(clash("the sensor id"));
                }
            }
            Column::Valid => l.valid = Some(i),
            Column::Ignored => l.ignored.push(raw.trim().to_owned()),
            Column::Unknown => {
                if !raw.trim().is_empty() {
                    l.ignored.push(raw.trim().to_owned());
                }
            }
            Column::Value {
                sensor,
                role,
                channel,
            } => {
                let s = match l.sensors.iter().position(|s| s.name == sensor) {
                    Some(s) => s,
                    None => {
                        l.sensors.push(SensorColumns {
                            name: sensor.to_owned(),
                            ..SensorColumns::default()
                        });
                        plain.push([None; 4]);
                        positioned.push(false);
                        l.sensors.len() - 1
                    }
                };
                let cols = &mut l.sensors[s];
                let slot = match (role, channel) {
                    (Role::Position, Channel::X) => &mut cols.pos[0],
                    (Role::Position, Channel::Y) => &mut cols.pos[1],
                    (Role::Position, Channel::Z) => &mut cols.pos[2],
                    (Role::Quaternion, Channel::W | Channel::Qw) | (Role::Plain, Channel::Qw) => {
                        &mut cols.quat[0]
                    }
                    (Role::Quaternion, Channel::X | Channel::Qx) | (Role::Plain, Channel::Qx) => {
                        &mut cols.quat[1]
                    }
                    (Role::Quaternion, Channel::Y | Channel::Qy) | (Role::Plain, Channel::Qy) => {
                        &mut cols.quat[2]
                    }
                    (Role::Quaternion, Channel::Z | Channel::Qz) | (Role::Plain, Channel::Qz) => {
                        &mut cols.quat[3]
                    }
                    (Role::Euler | Role::Plain, Channel::Az) => &mut cols.euler[0],
                    (Role::Euler | Role::Plain, Channel::El) => &mut cols.euler[1],
                    (Role::Euler | Role::Plain, Channel::Ro) => &mut cols.euler[2],
                    (_, Channel::Valid) => &mut cols.valid,
                    (Role::Plain, Channel::X) => &mut plain[s][1],
                    (Role::Plain, Channel::Y) => &mut plain[s][2],
                    (Role::Plain, Channel::Z) => &mut plain[s][3],
                    (Role::Plain, Channel::W) => &mut plain[s][0],
                    _ => {
                        return Err(header_error(
                            origin,
                            text,
                            header,
                            format!(
                                "column `{}` mixes a role and a channel that do not go together",
                                shorten(raw.trim())
                            ),
                        ));
                    }
                };
                if slot.replace(i).is_some() {
                    return Err(clash(&format!("a channel of sensor `{sensor}`")));
                }
                if role == Role::Position {
                    positioned[s] = true;
                }
                if matches!(channel, Channel::X | Channel::Y | Channel::Z)
                    && role != Role::Quaternion
                    && let Some(u) = hint.and_then(dialect::unit)
                {
                    unit_hints.push(u);
                }
                if matches!(channel, Channel::Az | Channel::El | Channel::Ro) {
                    match hint {
                        Some("rad" | "radians") => l.radians_hint = Some(true),
                        Some("deg" | "degrees") => l.radians_hint = Some(false),
                        _ => {}
                    }
                }
            }
        }
    }
    // Plain x, y, z next to a bare w and separate location columns are a quaternion (the
    // LIBERTY lab log `w1,x1,y1,z1,…,loc1_x,…`); otherwise they are the position.
    for (s, cols) in l.sensors.iter_mut().enumerate() {
        let [w, x, y, z] = plain[s];
        if w.is_some() && positioned[s] {
            for (k, c) in [w, x, y, z].into_iter().enumerate() {
                if c.is_some() && cols.quat[k].replace(c.unwrap_or(0)).is_some() {
                    return Err(header_error(
                        origin,
                        text,
                        header,
                        format!("sensor `{}` has two quaternions", cols.name),
                    ));
                }
            }
        } else if w.is_some() {
            return Err(header_error(
                origin,
                text,
                header,
                format!(
                    "sensor `{}` has a `w` column but no location columns (`loc…_x`): cannot tell position from quaternion",
                    cols.name
                ),
            ));
        } else {
            for (k, c) in [x, y, z].into_iter().enumerate() {
                if c.is_some() && cols.pos[k].replace(c.unwrap_or(0)).is_some() {
                    return Err(header_error(
                        origin,
                        text,
                        header,
                        format!("sensor `{}` has two positions", cols.name),
                    ));
                }
            }
        }
    }
    for cols in &l.sensors {
        let shown = if cols.name.is_empty() {
            "the long table".to_owned()
        } else {
            format!("sensor `{}`", cols.name)
        };
        if cols.pos.iter().any(Option::is_none) {
            return Err(header_error(
                origin,
                text,
                header,
                format!("{shown} needs x, y and z position columns"),
            ));
        }
        let q = cols.quat.iter().filter(|c| c.is_some()).count();
        let e = cols.euler.iter().filter(|c| c.is_some()).count();
        if (q != 0 && q != 4) || (e != 0 && e != 3) || (q != 0 && e != 0) {
            return Err(header_error(
                origin,
                text,
                header,
                format!(
                    "{shown} needs a whole orientation: four quaternion columns or three angles, not a mix"
                ),
            ));
        }
    }
    if l.sensors.is_empty() {
        return Err(header_error(
            origin,
            text,
            header,
            "expected a header naming sensor columns (`S1_x`, `x1`, `loc1_x`, or `sensor,x,y,z` for a long table)",
        ));
    }
    let unnamed = l.sensors.iter().filter(|s| s.name.is_empty()).count();
    match (l.sensor, unnamed) {
        (Some(_), 1) if l.sensors.len() == 1 => {}
        (Some(_), _) => {
            return Err(header_error(
                origin,
                text,
                header,
                "a long table (with a sensor column) has plain `x, y, z, …` columns, not per-sensor ones",
            ));
        }
        (None, 0) => {}
        (None, _) if l.sensors.len() == 1 => "1".clone_into(&mut l.sensors[0].name),
        (None, _) => {
            return Err(header_error(
                origin,
                text,
                header,
                "plain `x, y, z` columns beside per-sensor ones: cannot tell the layout",
            ));
        }
    }
    if let Some(&first) = unit_hints.first()
        && unit_hints.iter().all(|u| *u == first)
    {
        l.unit_hint = Some(first);
    }
    Ok(l)
}

/// The layout from a dialect's column map; every mapped column must be in the header.
fn dialect_layout(
    d: &Dialect,
    header: Option<&[(usize, &str)]>,
    width: usize,
    header_line: Line<'_>,
    text: &str,
    origin: &str,
    opts: &ReadOptions,
) -> Result<Layout, ReadError> {
    let yaml = opts.params.get("dialect").map_or("", String::as_str);
    let yaml_origin = opts
        .params
        .get("dialect_origin")
        .map_or("dialect", String::as_str);
    let mut targets: Vec<Option<&dialect::Target>> = vec![None; width];
    for m in &d.columns {
        let index = match header {
            Some(cells) => cells.iter().position(|(_, c)| {
                columns::clean(c).0.eq_ignore_ascii_case(m.name.trim()) || c.trim() == m.name
            }),
            None => m
                .name
                .trim()
                .parse::<usize>()
                .ok()
                .filter(|n| (1..=width).contains(n))
                .map(|n| n - 1),
        };
        let Some(index) = index else {
            let found: Vec<String> = match header {
                Some(cells) => cells
                    .iter()
                    .map(|(_, c)| columns::clean(c).0.to_owned())
                    .collect(),
                None => vec![format!("1..{width}")],
            };
            return Err(ReadError::text(
                ReadErrorKind::Syntax,
                ID,
                yaml_origin,
                yaml,
                m.offset,
                m.len,
                format!(
                    "unknown column `{}`: the table has {}",
                    m.name,
                    shorten(&found.join(", "))
                ),
            ));
        };
        targets[index] = Some(&m.target);
    }
    let names: Vec<String> = (0..width)
        .map(|i| {
            header
                .and_then(|h| h.get(i))
                .map_or_else(|| (i + 1).to_string(), |(_, c)| c.to_string())
        })
        .collect();
    let classified: Vec<(usize, Column<'_>, Option<&str>, &str)> = targets
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let column = t.map_or(Column::Ignored, |t| t.column());
            (i, column, None, names[i].as_str())
        })
        .collect();
    let mut l = layout(&classified, width, header_line, text, origin)?;
    // Columns the dialect leaves out are not worth a note: the map is the whole truth.
    l.ignored.clear();
    Ok(l)
}

/// A sensor being filled.
struct Building {
    name: String,
    positions: Vec<DVec3>,
    orientations: Option<Vec<DQuat>>,
    valid: Vec<bool>,
}

impl Building {
    fn new(name: String, oriented: bool, capacity: usize) -> Self {
        Building {
            name,
            positions: Vec::with_capacity(capacity),
            orientations: oriented.then(|| Vec::with_capacity(capacity)),
            valid: Vec::with_capacity(capacity),
        }
    }

    fn push_missing(&mut self) {
        self.positions.push(DVec3::ZERO);
        if let Some(o) = self.orientations.as_mut() {
            o.push(DQuat::IDENTITY);
        }
        self.valid.push(false);
    }
}

/// What the rows gave besides the samples.
#[derive(Default)]
struct RowStats {
    rows: usize,
    damaged: usize,
    first_damage: Option<usize>,
    padded_last: bool,
    /// Where the short last row starts, for the note.
    padded_last_at: usize,
    repeated_headers: usize,
    first_time: Option<f64>,
    last_time: Option<f64>,
}

/// A table row's cells, the row's line, and how to report its faults.
struct RowReader<'t> {
    text: &'t str,
    origin: &'t str,
    strict: bool,
    radians: bool,
    order: EulerOrder,
    decimal_comma: bool,
    /// The header line (trimmed), when the table has one: a data line equal to it is the
    /// header of a take appended to the file, not a row.
    header: Option<&'t str>,
}

impl RowReader<'_> {
    /// A number cell; `None` for missing, damaged cells counted (or an error with `strict`).
    fn number(
        &self,
        cells: &[RowCell<'_>],
        i: usize,
        line: Line<'_>,
        stats: &mut RowStats,
    ) -> Result<Option<f64>, ReadError> {
        let Some(&(col, cell, fast)) = cells.get(i) else {
            return Ok(None);
        };
        if fast.is_some() {
            return Ok(fast);
        }
        let value = if self.decimal_comma {
            parse::value_decimal_comma(cell)
        } else {
            parse::value(cell)
        };
        match value {
            Value::Number(v) => Ok(Some(v)),
            Value::Missing => Ok(None),
            Value::Damaged => {
                if self.strict {
                    return Err(syntax(
                        self.origin,
                        self.text,
                        line.offset + col,
                        cell.len(),
                        format!("expected a number, found `{}`", shorten(cell.trim())),
                    ));
                }
                stats.damaged += 1;
                stats.first_damage.get_or_insert(line.offset + col);
                Ok(None)
            }
        }
    }

    /// One sensor's sample from a row: position, orientation (file frame), valid.
    fn sample(
        &self,
        cols: &SensorColumns,
        cells: &[RowCell<'_>],
        line: Line<'_>,
        stats: &mut RowStats,
    ) -> Result<(DVec3, Option<DQuat>, bool), ReadError> {
        let mut ok = true;
        let mut get = |c: Option<usize>, stats: &mut RowStats| -> Result<f64, ReadError> {
            match c {
                Some(i) => match self.number(cells, i, line, stats)? {
                    Some(v) => Ok(v),
                    None => {
                        ok = false;
                        Ok(0.0)
                    }
                },
                None => Ok(0.0),
            }
        };
        let p = DVec3::new(
            get(cols.pos[0], stats)?,
            get(cols.pos[1], stats)?,
            get(cols.pos[2], stats)?,
        );
        let q = if cols.quat[0].is_some() {
            let (w, x, y, z) = (
                get(cols.quat[0], stats)?,
                get(cols.quat[1], stats)?,
                get(cols.quat[2], stats)?,
                get(cols.quat[3], stats)?,
            );
            Some(DQuat::from_xyzw(x, y, z, w))
        } else if cols.euler[0].is_some() {
            let scale = if self.radians {
                180.0 / std::f64::consts::PI
            } else {
                1.0
            };
            let (a, b, c) = (
                get(cols.euler[0], stats)? * scale,
                get(cols.euler[1], stats)? * scale,
                get(cols.euler[2], stats)? * scale,
            );
            Some(quat_from_euler_deg(self.order, a, b, c))
        } else {
            None
        };
        let mut valid = ok && p.is_finite();
        let q = q.map(|q| {
            let n = q.length();
            if n.is_finite() && n > 1e-9 {
                q / n
            } else {
                valid = false;
                DQuat::IDENTITY
            }
        });
        if let Some(v) = cols.valid {
            valid &= self
                .number(cells, v, line, stats)?
                .is_some_and(|v| v != 0.0);
        }
        Ok((p, q, valid))
    }
}

fn read_table(
    text: &str,
    origin: &str,
    opts: &ReadOptions,
    dialect: &Dialect,
    mut settings: Settings,
) -> Result<Recording, ReadError> {
    let comment = dialect.comment.as_deref().unwrap_or("#");
    let mut lines = Lines::new(text);
    for _ in 0..dialect.skip_rows {
        lines.next();
    }
    let is_comment = |l: &Line<'_>| !comment.is_empty() && l.text.trim_start().starts_with(comment);
    // The preamble: blank lines and comments, which may carry settings.
    let first = loop {
        let Some(line) = lines.next() else {
            return Err(ReadError::file(
                ReadErrorKind::Empty,
                ID,
                origin,
                "the file is empty (expected a header row naming the columns)",
            ));
        };
        if line.text.trim().is_empty() {
            continue;
        }
        if is_comment(&line) {
            settings.comment(line.text.trim_start()[comment.len()..].trim());
            continue;
        }
        break line;
    };
    let has_header = dialect.header.unwrap_or(true);
    let delimiter = dialect
        .delimiter
        .unwrap_or_else(|| parse::detect_delimiter(first.text));
    let header_cells: Vec<(usize, &str)> = parse::cells(first.text, delimiter).collect();
    let width = header_cells.len();
    if width > 16 * opts.max_sensors.max(1) {
        return Err(at(
            ReadErrorKind::Limit,
            origin,
            text,
            first.offset,
            first.text.len(),
            format!("{width} columns: more than the reader's limit"),
        ));
    }
    let mut layout = if dialect.columns.is_empty() {
        if !has_header {
            return Err(header_error(
                origin,
                text,
                first,
                "a table without a header needs a dialect `columns:` map",
            ));
        }
        let classified: Vec<(usize, Column<'_>, Option<&str>, &str)> = header_cells
            .iter()
            .enumerate()
            .map(|(i, (_, c))| {
                let (_, hint) = columns::clean(c);
                (i, columns::classify(c), hint, *c)
            })
            .collect();
        if let Some((_, cell)) = header_cells
            .iter()
            .find(|(_, c)| matches!(parse::value(c), Value::Number(_)))
        {
            return Err(syntax(
                origin,
                text,
                first.offset + cell.as_ptr() as usize - first.text.as_ptr() as usize,
                cell.len(),
                format!("expected a header row naming the columns, found the number `{}`", shorten(cell.trim())),
            )
            .with_help("describe the columns with `--dialect FILE.yaml` (`header: false` and a `columns:` map by number)"));
        }
        layout(&classified, width, first, text, origin)?
    } else {
        dialect_layout(
            dialect,
            has_header.then_some(&header_cells[..]),
            width,
            first,
            text,
            origin,
            opts,
        )?
    };
    if layout.sensor.is_none() && layout.sensors.len() > opts.max_sensors {
        return Err(at(
            ReadErrorKind::Limit,
            origin,
            text,
            first.offset,
            first.text.len(),
            format!(
                "{} sensors: more than the limit of {}",
                layout.sensors.len(),
                opts.max_sensors
            ),
        ));
    }
    // A second header row of units (`,s,mm,mm,mm`, as spreadsheet and Vicon-style exports
    // write) is the columns' units, not a frame of damaged cells.
    let mut after_units = None;
    if has_header && dialect.columns.is_empty() {
        let mut peek = lines.clone();
        if let Some(line) = peek.find(|l| !l.text.trim().is_empty() && !is_comment(l))
            && units_row(line.text, delimiter, &mut layout)
        {
            after_units = Some(peek.pos);
        }
    }
    let radians = settings
        .radians
        .map(|r| r.0)
        .or(layout.radians_hint)
        .unwrap_or(false);
    let mut data_lines = lines.clone();
    if !has_header {
        // The first line was data: read it again.
        data_lines.pos = first.offset;
    }
    if let Some(pos) = after_units {
        data_lines.pos = pos;
    }
    // A table cut by `;`, TAB, `|` or blanks may use decimal commas (a European
    // spreadsheet's export): decided once, from the first data row.
    let decimal_comma = match settings.decimal_comma {
        Some((d, _)) => d,
        None => {
            let d = delimiter != Delimiter::Byte(b',')
                && data_lines
                    .clone()
                    .find(|l| !l.text.trim().is_empty() && !is_comment(l))
                    .is_some_and(|l| parse::looks_decimal_comma(l.text, delimiter));
            if d {
                settings.decimal_comma = Some((true, From::File));
            }
            d
        }
    };
    let reader = RowReader {
        text,
        origin,
        strict: opts.strict,
        radians,
        order: settings.order,
        decimal_comma,
        header: has_header.then(|| first.text.trim()),
    };
    let mut stats = RowStats::default();
    let built = rows(
        &mut data_lines,
        &layout,
        &reader,
        delimiter,
        comment,
        opts,
        &mut stats,
    )?;
    Ok(finish(built, &layout, &settings, &stats, text))
}

/// Whether `line` is a row of units under the header: every cell empty or a unit word
/// (`mm`, `[cm]`, `s`, `ms`, `deg`, `rad`), at least one a length unit on a position column.
/// If so, its units fill in what the header's own hints left open (positions only when every
/// position column agrees), and the row is not data.
fn units_row(line: &str, delimiter: Delimiter, layout: &mut Layout) -> bool {
    let words: Vec<&str> = parse::cells(line, delimiter)
        .map(|(_, c)| {
            let t = c.trim().trim_matches('"').trim();
            t.strip_prefix(['(', '['])
                .and_then(|t| t.strip_suffix([')', ']']))
                .map_or(t, str::trim)
        })
        .collect();
    let time_word = |w: &str| {
        ["s", "sec", "secs", "seconds", "ms", "msec", "milliseconds"]
            .iter()
            .any(|t| t.eq_ignore_ascii_case(w))
    };
    let angle_word = |w: &str| {
        ["deg", "degrees", "rad", "radians"]
            .iter()
            .any(|t| t.eq_ignore_ascii_case(w))
    };
    if words.len() != layout.width
        || !words
            .iter()
            .all(|w| w.is_empty() || dialect::unit(w).is_some() || time_word(w) || angle_word(w))
    {
        return false;
    }
    let positions: Vec<LengthUnit> = layout
        .sensors
        .iter()
        .flat_map(|s| s.pos.iter().flatten())
        .filter_map(|&i| dialect::unit(words[i]))
        .collect();
    let Some(&first) = positions.first() else {
        return false;
    };
    if layout.unit_hint.is_none() && positions.iter().all(|u| *u == first) {
        layout.unit_hint = Some(first);
    }
    if let Some((t, _)) = layout.time {
        let w = words[t].to_ascii_lowercase();
        if w.starts_with("ms") || w == "milliseconds" {
            layout.time = Some((t, TimeUnit::Millis));
        } else if time_word(&w) {
            layout.time = Some((t, TimeUnit::Seconds));
        }
    }
    if layout.radians_hint.is_none()
        && let Some(&a) = layout.sensors.iter().find_map(|s| s.euler[0].as_ref())
        && angle_word(words[a])
    {
        layout.radians_hint = Some(words[a].to_ascii_lowercase().starts_with("rad"));
    }
    layout.units_row = true;
    true
}

/// Reads every data row into sensors (raw file units and axes).
fn rows(
    lines: &mut Lines<'_>,
    layout: &Layout,
    reader: &RowReader<'_>,
    delimiter: Delimiter,
    comment: &str,
    opts: &ReadOptions,
    stats: &mut RowStats,
) -> Result<Vec<Building>, ReadError> {
    let (text, origin) = (reader.text, reader.origin);
    let width = layout.width;
    let remaining = text.len().saturating_sub(lines.pos);
    let hint = (remaining / (2 * width).max(1)).min(1 << 16);
    let long = layout.sensor.is_some();
    let mut sensors: Vec<Building> = if long {
        Vec::new()
    } else {
        layout
            .sensors
            .iter()
            .map(|c| Building::new(c.name.clone(), c.oriented(), hint))
            .collect()
    };
    let mut frames = 0usize;
    // Long tables: the current frame's key (frame or time cell) and which sensors it has.
    let mut frame_key: Option<&str> = None;
    let mut seen: Vec<usize> = Vec::new();
    let mut cells: Vec<RowCell<'_>> = Vec::with_capacity(width + 4);
    while let Some(line) = lines.next() {
        if line.text.trim().is_empty()
            || (!comment.is_empty() && line.text.trim_start().starts_with(comment))
        {
            continue;
        }
        if reader.header.is_some_and(|h| h == line.text.trim()) {
            // A logger that appends each take with its own header: the header again.
            if opts.strict {
                return Err(syntax(
                    origin,
                    text,
                    line.offset,
                    line.text.len(),
                    "expected a data row, found the header row again (takes appended to one file?)",
                ));
            }
            stats.repeated_headers += 1;
            continue;
        }
        parse::row_cells(line.text, delimiter, &mut cells);
        while cells.len() > width && cells.last().is_some_and(|c| c.1.trim().is_empty()) {
            cells.pop();
        }
        if cells.len() > width {
            let (col, cell, _) = cells[width];
            return Err(syntax(
                origin,
                text,
                line.offset + col,
                cell.len(),
                format!("expected {width} cells in this row, as in the header, found more"),
            ));
        }
        if cells.len() < width {
            let last = lines.at_end();
            if !last || opts.strict {
                return Err(at(
                    if last {
                        ReadErrorKind::Truncated
                    } else {
                        ReadErrorKind::Syntax
                    },
                    origin,
                    text,
                    line.offset + line.text.len(),
                    0,
                    format!(
                        "expected {width} cells in this row, as in the header, found {}",
                        cells.len()
                    ),
                ));
            }
            stats.padded_last = true;
            stats.padded_last_at = line.offset;
        }
        stats.rows += 1;
        if let Some((t, unit)) = layout.time
            && let Some(v) = match cells.get(t).and_then(|c| parse::clock_seconds(c.1)) {
                // A logger's wall-clock time of day (`12:03:04.125`), in the column's unit.
                Some(secs) => Some(if unit == TimeUnit::Millis {
                    secs * 1e3
                } else {
                    secs
                }),
                None => reader.number(&cells, t, line, stats)?,
            }
        {
            stats.first_time.get_or_insert(v);
            stats.last_time = Some(v);
        }
        if let Some(f) = layout.frame {
            reader.number(&cells, f, line, stats)?;
        }
        let row_valid = match layout.valid {
            Some(v) => reader
                .number(&cells, v, line, stats)?
                .is_some_and(|v| v != 0.0),
            None => true,
        };
        if let Some(sensor_col) = layout.sensor {
            let name = cells
                .get(sensor_col)
                .map_or("", |c| c.1.trim().trim_matches('"').trim());
            if name.is_empty() {
                if opts.strict {
                    return Err(syntax(
                        origin,
                        text,
                        line.offset,
                        line.text.len(),
                        "expected a sensor id in this row",
                    ));
                }
                stats.damaged += 1;
                stats.first_damage.get_or_insert(line.offset);
                continue;
            }
            let s = match sensors.iter().position(|b| b.name == name) {
                Some(s) => s,
                None => {
                    if sensors.len() >= opts.max_sensors {
                        return Err(at(
                            ReadErrorKind::Limit,
                            origin,
                            text,
                            line.offset,
                            line.text.len(),
                            format!("more than {} sensors", opts.max_sensors),
                        ));
                    }
                    let mut b = Building::new(name.to_owned(), layout.sensors[0].oriented(), 0);
                    for _ in 0..frames {
                        b.push_missing();
                    }
                    sensors.push(b);
                    seen.push(usize::MAX);
                    sensors.len() - 1
                }
            };
            let key_col = layout.frame.or(layout.time.map(|t| t.0));
            let key = key_col.and_then(|k| cells.get(k)).map(|c| c.1.trim());
            let new_frame =
                frames == 0 || seen[s] == frames - 1 || key.is_some_and(|k| frame_key != Some(k));
            if new_frame {
                if frames >= opts.max_frames {
                    return Err(at(
                        ReadErrorKind::Limit,
                        origin,
                        text,
                        line.offset,
                        line.text.len(),
                        format!("more than {} frames", opts.max_frames),
                    ));
                }
                frames += 1;
                // A sparse long table could make frames × sensors far larger than its rows.
                if frames.saturating_mul(sensors.len()) > 4 * stats.rows + 1024 {
                    return Err(at(
                        ReadErrorKind::Limit,
                        origin,
                        text,
                        line.offset,
                        line.text.len(),
                        "the long table is too sparse: frames × sensors far exceeds its rows",
                    ));
                }
                for b in &mut sensors {
                    b.push_missing();
                }
                frame_key = key;
            }
            seen[s] = frames - 1;
            let (p, q, valid) = reader.sample(&layout.sensors[0], &cells, line, stats)?;
            let b = &mut sensors[s];
            let f = frames - 1;
            b.positions[f] = p;
            if let (Some(o), Some(q)) = (b.orientations.as_mut(), q) {
                o[f] = q;
            }
            b.valid[f] = valid && row_valid;
        } else {
            if frames >= opts.max_frames {
                return Err(at(
                    ReadErrorKind::Limit,
                    origin,
                    text,
                    line.offset,
                    line.text.len(),
                    format!("more than {} frames", opts.max_frames),
                ));
            }
            frames += 1;
            for (cols, b) in layout.sensors.iter().zip(&mut sensors) {
                let (p, q, valid) = reader.sample(cols, &cells, line, stats)?;
                b.positions.push(p);
                if let (Some(o), Some(q)) = (b.orientations.as_mut(), q) {
                    o.push(q);
                }
                b.valid.push(valid && row_valid);
            }
        }
    }
    Ok(sensors)
}

/// Units guessed from magnitudes: the body seen in one frame is about a metre or two across
/// (or, with one sensor, within a metre or so of the transmitter).
fn guess_unit(sensors: &[Building]) -> (LengthUnit, String) {
    let frames = sensors.iter().map(|s| s.positions.len()).max().unwrap_or(0);
    let step = (frames / 2000).max(1);
    let mut spans = Vec::new();
    for f in (0..frames).step_by(step) {
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        let mut n = 0;
        for s in sensors {
            if s.valid.get(f).copied().unwrap_or(false) {
                lo = lo.min(s.positions[f]);
                hi = hi.max(s.positions[f]);
                n += 1;
            }
        }
        if n >= 2 {
            spans.push((hi - lo).length());
        }
    }
    let (measure, target, what) = if spans.is_empty() {
        let mut d: Vec<f64> = sensors
            .iter()
            .flat_map(|s| {
                s.positions
                    .iter()
                    .zip(&s.valid)
                    .filter(|(_, v)| **v)
                    .map(|(p, _)| p.length())
            })
            .step_by(step)
            .collect();
        d.sort_by(f64::total_cmp);
        (
            d.get(d.len() / 2).copied().unwrap_or(0.0),
            0.8,
            "distance from the origin",
        )
    } else {
        spans.sort_by(f64::total_cmp);
        (spans[spans.len() / 2], 1.2, "span of the sensors")
    };
    if !(measure.is_finite() && measure > 0.0) {
        return (
            LengthUnit::Metres,
            "units: no valid positions to guess from, assumed m".into(),
        );
    }
    let candidates = [
        LengthUnit::Metres,
        LengthUnit::Centimetres,
        LengthUnit::Millimetres,
        LengthUnit::Inches,
    ];
    let mut best = LengthUnit::Metres;
    let mut best_err = f64::INFINITY;
    for u in candidates {
        let err = (measure * u.metres() / target).ln().abs();
        if err < best_err {
            best = u;
            best_err = err;
        }
    }
    (
        best,
        format!(
            "units guessed from magnitudes: {} (median {what} {measure:.3} file units, {:.2} m); pass `--reader-opt units=…` to be sure",
            best.short_name(),
            measure * best.metres()
        ),
    )
}

fn finish(
    mut built: Vec<Building>,
    layout: &Layout,
    settings: &Settings,
    stats: &RowStats,
    text: &str,
) -> Recording {
    let mut notes = Vec::new();
    let (unit, unit_from) = match settings.units.or(layout.unit_hint.map(|u| (u, From::File))) {
        Some(u) => (u.0, Some(u.1)),
        None => {
            let (u, note) = guess_unit(&built);
            notes.push(note);
            (u, None)
        }
    };
    let (axes, axes_from) = match settings.axes {
        Some((a, f)) => (a, Some(f)),
        None => (AxisConvention::Y_UP, None),
    };
    let description = match axes_from {
        None => "assumed right-handed, y up (the table does not say; `--reader-opt up=…` or `axes=tracker`)".to_owned(),
        Some(From::Option) => format!("{axes} (reader option)"),
        Some(From::Dialect) => format!("{axes} (dialect)"),
        Some(From::File) => format!("{axes} (the file's comment)"),
    };
    let mut recording = Recording::new(SourceFrame {
        unit,
        axes,
        declared: axes_from.is_some() && unit_from.is_some(),
        description,
    });
    let frames = built.iter().map(|b| b.positions.len()).max().unwrap_or(0);
    // Duplicate frames: every sensor exactly as in the frame before (the host polled faster
    // than the tracker updated). Kept, but flagged, unless the file says what is valid.
    let mut duplicates = 0;
    if settings.flag_duplicates && !layout.has_validity() && !built.is_empty() {
        let mut previous_was_duplicate_of: Vec<(DVec3, Option<DQuat>)> = Vec::new();
        for f in 0..frames {
            let current: Vec<(DVec3, Option<DQuat>)> = built
                .iter()
                .map(|b| (b.positions[f], b.orientations.as_ref().map(|o| o[f])))
                .collect();
            let all_valid = built.iter().all(|b| b.valid[f]);
            if f > 0 && all_valid && current == previous_was_duplicate_of {
                for b in &mut built {
                    b.valid[f] = false;
                }
                duplicates += 1;
            }
            previous_was_duplicate_of = current;
        }
    }
    if duplicates > 0 {
        notes.push(format!(
            "{duplicates} frames repeat the frame before exactly (the host polled faster than the tracker): kept, marked invalid"
        ));
    }
    recording.frame_rate = match settings.rate {
        Some((r, _)) => Some(r),
        None => {
            let scale = match layout.time {
                Some((_, TimeUnit::Millis)) => 1e-3,
                _ => 1.0,
            };
            match (stats.first_time, stats.last_time) {
                (Some(a), Some(b)) if frames > 1 && b > a => {
                    let mut r = (frames - 1) as f64 / ((b - a) * scale);
                    // A plain `time` column counting milliseconds (PyTrak logs do) would
                    // give a rate below 2 Hz; a tracker runs at 10 Hz to 10 kHz.
                    if matches!(layout.time, Some((_, TimeUnit::Seconds)))
                        && r < 2.0
                        && (10.0..=10_000.0).contains(&(r * 1e3))
                    {
                        r *= 1e3;
                        notes.push(
                            "the time column counts in milliseconds, by its step (name it `time_ms` to say so)".into(),
                        );
                    }
                    let whole = r.round();
                    let r = if whole >= 1.0 && (whole - r).abs() < 1e-3 * whole {
                        whole
                    } else {
                        r
                    };
                    notes.push(format!("frame rate {r:.4} Hz from the time column"));
                    Some(r)
                }
                _ => None,
            }
        }
    };
    if stats.damaged > 0 {
        let where_ = stats.first_damage.map_or_else(String::new, |o| {
            format!(" (first at {})", Location::in_text(text, o))
        });
        notes.push(format!(
            "{} not a number{where_}: those samples are marked invalid",
            if stats.damaged == 1 {
                "1 cell was".to_owned()
            } else {
                format!("{} cells were", stats.damaged)
            }
        ));
    }
    if settings.decimal_comma == Some((true, From::File)) {
        notes.push(
            "decimal commas (`1,5`) detected in the first data row: read as decimal points; `--reader-opt decimal=point` refuses them"
                .into(),
        );
    }
    if layout.units_row {
        notes.push("a row of units under the header (`mm`, `s`, …): read as the columns' units, not as data".into());
    }
    if stats.repeated_headers > 0 {
        notes.push(format!(
            "the header row comes again {} time(s) among the rows (takes appended to one file): skipped",
            stats.repeated_headers
        ));
    }
    if stats.padded_last {
        notes.push(format!(
            "the last row is short (line {}): its missing cells are marked invalid",
            line_of(text, stats.padded_last_at)
        ));
    }
    if !layout.ignored.is_empty() {
        notes.push(format!(
            "columns not used: {}",
            shorten(&layout.ignored.join(", "))
        ));
    }
    if stats.rows == 0 {
        notes.push("the table has no data rows".into());
    }
    // Both conversions are linear in a signed permutation M: positions by M·unit, and a
    // rotation M·R·Mᵀ, whose quaternion is (w, det(M)·M·v) — no matrix round trip per sample.
    let m = axes.matrix();
    let to_canonical = m * unit.metres();
    let det = m.determinant().signum();
    for b in built {
        let positions = b.positions.iter().map(|p| to_canonical * *p).collect();
        let orientations = b.orientations.map(|o| {
            o.iter()
                .map(|q| {
                    let v = det * (m * glam::DVec3::new(q.x, q.y, q.z));
                    DQuat::from_xyzw(v.x, v.y, v.z, q.w).normalize()
                })
                .collect()
        });
        recording.sensors.push(Sensor {
            name: b.name,
            positions,
            orientations,
            valid: b.valid,
            status: None,
        });
    }
    recording.reader_notes = notes;
    recording
}

/// The line number of a byte offset (from 1), for notes.
fn line_of(text: &str, offset: usize) -> String {
    match Location::in_text(text, offset) {
        Location::Line { line, .. } => format!("{line}, byte {offset}"),
        other => other.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use glam::DQuat;
    use kokkaku_model::{AxisConvention, EulerOrder, quat_from_euler_deg};

    #[test]
    fn the_quaternion_shortcut_matches_the_matrix_conjugation() {
        let q = quat_from_euler_deg(EulerOrder::Zyx, 30.0, -20.0, 75.0);
        let mirrored = super::dialect::axes("-x +y +z").unwrap();
        for axes in [
            AxisConvention::TRACKER_Z_DOWN,
            AxisConvention::Z_UP,
            mirrored,
        ] {
            let m = axes.matrix();
            let v = m.determinant().signum() * (m * glam::DVec3::new(q.x, q.y, q.z));
            let fast = DQuat::from_xyzw(v.x, v.y, v.z, q.w).normalize();
            let slow = axes.rotation_to_canonical(q);
            assert!(
                fast.dot(slow).abs() > 1.0 - 1e-12,
                "{axes}: {fast} vs {slow}"
            );
        }
    }

    /// Reads `text` with the table reader and default options.
    fn read(text: &str) -> kokkaku_model::Recording {
        use kokkaku_model::{FormatReader, ReadOptions};
        super::TableReader
            .read(text.as_bytes(), "t.csv", &ReadOptions::default())
            .unwrap()
    }

    #[test]
    fn decimal_commas_and_mac_line_ends_read_as_the_plain_table() {
        let plain = "time,S1_x,S1_y,S1_z,S1_az,S1_el,S1_ro\n\
                     0.00,12.5,-3.25,100.0,10.5,-20.25,0.0\n\
                     0.02,12.75,-3.5,,11.0,-20.0,0.5\n\
                     0.04,13.0,-3.75,99.5,12.25,-19.5,1.0\n";
        let european = plain.replace(',', ";").replace('.', ",");
        let mac = plain.replace('\n', "\r");
        let want = read(plain);
        for text in [european.as_str(), mac.as_str()] {
            let got = read(text);
            assert_eq!(got.frame_rate, want.frame_rate, "{text:?}");
            assert_eq!(got.sensors.len(), 1);
            let (g, w) = (&got.sensors[0], &want.sensors[0]);
            assert_eq!(g.positions, w.positions, "{text:?}");
            assert_eq!(g.orientations, w.orientations, "{text:?}");
            assert_eq!(g.valid, w.valid, "{text:?}");
        }
        // The missing cell stays a dropout, and a comma table is never read with commas.
        assert_eq!(want.sensors[0].valid, [true, false, true]);
        assert!(parse_note(&read(&european), "decimal commas"));
        assert!(!parse_note(&want, "decimal commas"));
    }

    #[test]
    fn code_page_comments_keep_their_settings() {
        use kokkaku_model::{FormatReader, LengthUnit, ReadOptions};
        let text = b"# Subject: J\xfcrgen\n# units: cm\nx,y,z\n1,2,3\n";
        let r = super::TableReader
            .read(text, "t.csv", &ReadOptions::default())
            .unwrap();
        assert_eq!(r.source.unit, LengthUnit::Centimetres);
        assert!(parse_note(&r, "not UTF-8"));
        // Outside a comment the byte is still not text.
        let data = b"x,y,z\n1,\xfc,3\n";
        assert!(
            super::TableReader
                .read(data, "t.csv", &ReadOptions::default())
                .is_err()
        );
    }

    #[test]
    fn a_units_row_is_units_not_a_frame() {
        let with = read("t,x,y,z\n[ms],cm,cm,cm\n0,1,2,3\n10,1,2,3.5\n20,1,2,4\n");
        let without = read("t,x,y,z\n0,1,2,3\n10,1,2,3.5\n20,1,2,4\n");
        assert_eq!(with.frame_count(), 3);
        assert_eq!(with.frame_rate, Some(100.0));
        assert_eq!(with.source.unit, kokkaku_model::LengthUnit::Centimetres);
        assert_eq!(with.sensors[0].valid, [true; 3]);
        assert_eq!(without.frame_count(), 3);
        // A row with a number in it is data, even beside unit-like words.
        let data = read("t,x,y,z\n0,mm,mm,mm\n1,1,2,3\n");
        assert_eq!(data.frame_count(), 2);
    }

    #[test]
    fn a_second_time_column_is_named_not_used() {
        let r = read("frame,time,timestamp,x,y,z\n0,0.0,1000,1,2,3\n1,0.01,1010,1,2,3.5\n");
        assert_eq!(r.frame_rate, Some(100.0));
        assert!(parse_note(&r, "columns not used: timestamp"));
    }

    fn parse_note(r: &kokkaku_model::Recording, what: &str) -> bool {
        r.reader_notes.iter().any(|n| n.contains(what))
    }
}
