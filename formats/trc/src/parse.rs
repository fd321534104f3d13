//! The TRC grammar, one function per rule, over a file held in memory.
//!
//! The file is read line by line (LF or CR LF). Header lines are parsed with nom rules; the
//! data rows, nearly all of the bytes, with a tight cell splitter and the standard library's
//! float parser.
//!
//! Cells are TAB-separated, each TAB ending one cell, so an empty cell (two TABs in a row) is
//! a marker the cameras did not see. A line without any TAB is split on runs of spaces
//! instead (hand-edited and re-exported files); there an unseen marker can only be `NaN`.

use glam::{DMat3, DVec3};
use kokkaku_model::{ReadError, ReadErrorKind, ReadOptions};
use kokkaku_readkit::numbers::{fast_decimal, find_byte, scan_f64, shorten};
use kokkaku_readkit::text::missing_value_word;
use nom::Parser;
use nom::bytes::complete::{tag, tag_no_case};
use nom::character::complete::space0;
use nom::combinator::{opt, rest};
use nom::error::context;
use nom::sequence::preceded;

use crate::error::{ID, PResult, at, syntax};

/// A line of the file: its byte offset and its text without the line ending.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Line<'a> {
    pub(crate) offset: usize,
    pub(crate) text: &'a str,
}

/// Walks a text line by line.
pub(crate) struct Lines<'a> {
    text: &'a str,
    pos: usize,
}

impl<'a> Lines<'a> {
    pub(crate) fn new(text: &'a str) -> Self {
        // A UTF-8 byte order mark is not part of the first line.
        let pos = if text.starts_with('\u{feff}') { 3 } else { 0 };
        Lines { text, pos }
    }

    pub(crate) fn next_line(&mut self) -> Option<Line<'a>> {
        if self.pos >= self.text.len() {
            return None;
        }
        let rest = &self.text[self.pos..];
        let (body, advance) = match rest.find('\n') {
            Some(i) => (&rest[..i], i + 1),
            None => (rest, rest.len()),
        };
        let line = Line {
            offset: self.pos,
            text: body.strip_suffix('\r').unwrap_or(body),
        };
        self.pos += advance;
        Some(line)
    }

    fn at_end(&self) -> bool {
        self.text[self.pos.min(self.text.len())..].trim().is_empty()
    }
}

/// One cell of a line: its byte offset in the line and its text, trimmed of spaces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Cell<'a> {
    pub(crate) column: usize,
    pub(crate) text: &'a str,
}

/// Splits a line into cells: by TAB when the line has one, else by runs of spaces.
pub(crate) fn cells(line: &str) -> Vec<Cell<'_>> {
    let mut out = Vec::new();
    let bytes = line.as_bytes();
    if bytes.contains(&b'\t') {
        let mut start = 0;
        loop {
            let end = bytes[start..]
                .iter()
                .position(|b| *b == b'\t')
                .map_or(bytes.len(), |i| start + i);
            out.push(trimmed_cell(line, start, end));
            if end >= bytes.len() {
                break;
            }
            start = end + 1;
        }
    } else {
        let mut i = 0;
        while i < bytes.len() {
            while i < bytes.len() && bytes[i] == b' ' {
                i += 1;
            }
            let start = i;
            while i < bytes.len() && bytes[i] != b' ' {
                i += 1;
            }
            if i > start {
                out.push(Cell {
                    column: start,
                    text: &line[start..i],
                });
            }
        }
    }
    out
}

fn trimmed_cell(line: &str, start: usize, end: usize) -> Cell<'_> {
    let raw = &line[start..end];
    let lead = raw.len() - raw.trim_start_matches(' ').len();
    Cell {
        column: start + lead,
        text: raw.trim_matches(' '),
    }
}

/// `file_type_line := "PathFileType" sep rest` — the rest (`4`, `(X/Y/Z)`, a file name) is kept
/// as metadata.
///
/// ```text
/// PathFileType  4  (X/Y/Z)  walk.trc
/// ```
fn file_type_line(input: &str) -> PResult<'_, &str> {
    context(
        "`PathFileType` (the first word of a TRC file)",
        preceded(tag_no_case("PathFileType"), rest),
    )
    .parse(input)
}

/// `names_line_start := "Frame" "#"? sep "Time"` — the start of the marker-name line.
///
/// ```text
/// Frame#  Time  LASI      RASI
/// ```
fn names_line_start(input: &str) -> PResult<'_, ()> {
    context(
        "`Frame#` and `Time` before the marker names",
        (
            space0,
            tag_no_case("Frame"),
            opt(tag("#")),
            nom::character::complete::multispace1,
            tag_no_case("Time"),
        ),
    )
    .map(|_| ())
    .parse(input)
}

/// The header of a TRC file: the five lines before the data.
#[derive(Debug)]
pub(crate) struct Header<'a> {
    /// The cells after `PathFileType` (`4`, `(X/Y/Z)`, the file name).
    pub(crate) file_type: Vec<&'a str>,
    /// Key and value cells of lines 2 and 3, in file order; a key without a value is left out.
    pub(crate) fields: Vec<Field<'a>>,
    /// The marker names, in file order; an unnamed marker (lenient, see [`coordinate_line`])
    /// has an empty key.
    pub(crate) markers: Vec<Field<'a>>,
    /// How many markers have no name.
    pub(crate) unnamed: usize,
}

/// A named cell and where it is in the file.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Field<'a> {
    pub(crate) key: &'a str,
    pub(crate) value: &'a str,
    /// Byte offset of the value in the file.
    pub(crate) offset: usize,
}

impl<'a> Header<'a> {
    /// The value of a header key (case-insensitive).
    pub(crate) fn get(&self, key: &str) -> Option<Field<'a>> {
        self.fields
            .iter()
            .find(|f| f.key.eq_ignore_ascii_case(key))
            .copied()
    }
}

/// The data of a TRC file: one position column per marker, in file units.
#[derive(Debug, Default)]
pub(crate) struct Body {
    /// Per marker: the position per frame, already converted by the body's matrix (missing
    /// coordinates as 0), and whether the sample was seen.
    pub(crate) markers: Vec<(Vec<DVec3>, Vec<bool>)>,
    /// Time of the first and last row, seconds, where they parse.
    pub(crate) first_time: Option<f64>,
    pub(crate) last_time: Option<f64>,
    /// Rows read.
    pub(crate) frames: usize,
    /// Cells that were not numbers (lenient mode), with the first one's text position.
    pub(crate) damaged: usize,
    pub(crate) first_damage: Option<(usize, usize)>,
    /// `true` when the last row was short and padded with missing cells (lenient mode).
    pub(crate) padded_last: bool,
    /// Where the short last row starts, for the note.
    pub(crate) padded_last_at: usize,
    /// Rows before the last that were short and padded with missing cells (lenient mode).
    pub(crate) short_rows: usize,
    /// Byte offset of the first data row.
    pub(crate) data_offset: usize,
}

/// The next header line, or a truncation error naming what was expected.
fn header_line<'a>(
    lines: &mut Lines<'a>,
    text: &str,
    origin: &str,
    expected: &str,
) -> Result<Line<'a>, ReadError> {
    lines.next_line().ok_or_else(|| {
        at(
            ReadErrorKind::Truncated,
            origin,
            text,
            text.len(),
            0,
            format!("the file ends where {expected} was expected"),
        )
    })
}

/// Runs a rule at the start of a line, turning a failure into a located diagnostic.
fn line_rule<'a, T>(
    rule: impl Fn(&'a str) -> PResult<'a, T>,
    line: Line<'a>,
    text: &str,
    origin: &str,
) -> Result<(T, &'a str), ReadError> {
    match rule(line.text) {
        Ok((rest, v)) => Ok((v, rest)),
        Err(nom::Err::Error(e) | nom::Err::Failure(e)) => {
            let column = line.text.len() - e.rest.len();
            let found = e.rest.split(['\t', ' ']).next().unwrap_or("");
            let message = if found.is_empty() {
                format!("expected {}, found the end of the line", e.expected)
            } else {
                format!("expected {}, found `{}`", e.expected, shorten(found))
            };
            Err(syntax(
                origin,
                text,
                line.offset + column,
                found.len(),
                message,
            ))
        }
        Err(nom::Err::Incomplete(_)) => Err(syntax(origin, text, line.offset, 0, "expected text")),
    }
}

/// `header := file_type_line EOL key_line EOL value_line EOL names_line EOL coordinate_line EOL`
pub(crate) fn header<'a>(
    lines: &mut Lines<'a>,
    text: &str,
    origin: &str,
    opts: &ReadOptions,
) -> Result<Header<'a>, ReadError> {
    let Some(first) = lines.next_line() else {
        return Err(ReadError::file(
            ReadErrorKind::Empty,
            ID,
            origin,
            "the file is empty (expected a `PathFileType` line)",
        ));
    };
    if text.trim_start_matches('\u{feff}').trim().is_empty() {
        return Err(ReadError::file(
            ReadErrorKind::Empty,
            ID,
            origin,
            "the file is empty (expected a `PathFileType` line)",
        ));
    }
    let (_, after) = line_rule(file_type_line, first, text, origin)?;
    let file_type = cells(after)
        .into_iter()
        .map(|c| c.text)
        .filter(|c| !c.is_empty())
        .collect();

    let keys_at = header_line(lines, text, origin, "the header keys (`DataRate` …)")?;
    let values_at = header_line(lines, text, origin, "the header values")?;
    let keys = cells(keys_at.text);
    let values = cells(values_at.text);
    if !keys
        .first()
        .is_some_and(|k| k.text.eq_ignore_ascii_case("DataRate"))
    {
        let found = keys.first().map_or("", |k| k.text);
        return Err(syntax(
            origin,
            text,
            keys_at.offset,
            found.len(),
            format!(
                "expected the header keys starting with `DataRate`, found `{}`",
                shorten(found)
            ),
        ));
    }
    let fields = keys
        .iter()
        .zip(&values)
        .filter(|(k, _)| !k.text.is_empty())
        .map(|(k, v)| Field {
            key: k.text,
            value: v.text,
            offset: values_at.offset + v.column,
        })
        .collect();

    let named = names_line(lines, text, origin, opts)?;
    let (markers, unnamed) = coordinate_line(lines, named, text, origin, opts)?;
    Ok(Header {
        file_type,
        fields,
        markers,
        unnamed,
    })
}

/// `names := "Frame" "#"? sep "Time" (sep name sep sep)*` — the marker names, in file order,
/// each with the index of its cell on the line (`2 + 3·k` for marker `k` in a TAB-separated
/// line; what the coordinate line needs to place unnamed markers).
fn names_line<'a>(
    lines: &mut Lines<'a>,
    text: &str,
    origin: &str,
    opts: &ReadOptions,
) -> Result<Vec<(usize, Field<'a>)>, ReadError> {
    let names_at = header_line(
        lines,
        text,
        origin,
        "the marker-name line (`Frame#  Time …`)",
    )?;
    line_rule(names_line_start, names_at, text, origin)?;
    let mut markers = Vec::new();
    let tabbed = names_at.text.contains('\t');
    for (i, cell) in cells(names_at.text).into_iter().enumerate().skip(2) {
        if cell.text.is_empty() {
            continue;
        }
        if markers.len() >= opts.max_sensors {
            return Err(at(
                ReadErrorKind::Limit,
                origin,
                text,
                names_at.offset + cell.column,
                cell.text.len(),
                format!("more than {} markers", opts.max_sensors),
            ));
        }
        markers.push((
            if tabbed { i } else { usize::MAX },
            Field {
                key: cell.text,
                value: cell.text,
                offset: names_at.offset + cell.column,
            },
        ));
    }
    if markers.is_empty() {
        return Err(syntax(
            origin,
            text,
            names_at.offset + names_at.text.len(),
            0,
            "expected marker names after `Frame#` and `Time`, found none",
        ));
    }

    Ok(markers)
}

/// `coords := sep* label (sep label)*` — three labels (`X1 Y1 Z1`) per marker. Gives the
/// markers and how many of them are unnamed.
///
/// Cortex and `EVaRT` leave the name cell of a marker that was never labelled empty (often the
/// last ones), while its `X Y Z` labels and data columns are there. Lenient, when the
/// coordinate line has more label triples than there are names and every name stands in the
/// cell of a marker (`2 + 3·k` on a TAB-separated line), the markers are the coordinate
/// line's, the unnamed ones with an empty key (named `M<n>` by the reader, with a note). With
/// `strict`, or when the names do not line up, the mismatch is an error: no way to tell which
/// line is wrong.
fn coordinate_line<'a>(
    lines: &mut Lines<'_>,
    named: Vec<(usize, Field<'a>)>,
    text: &str,
    origin: &str,
    opts: &ReadOptions,
) -> Result<(Vec<Field<'a>>, usize), ReadError> {
    let coords_at = header_line(lines, text, origin, "the coordinate line (`X1 Y1 Z1 …`)")?;
    let labels: Vec<Cell<'_>> = cells(coords_at.text)
        .into_iter()
        .filter(|c| !c.text.is_empty())
        .collect();
    let markers = named.len();
    let slots = labels.len() / 3;
    let lined_up = !opts.strict
        && labels.len().is_multiple_of(3)
        && slots > markers
        && named
            .iter()
            .all(|(i, _)| *i != usize::MAX && (i - 2).is_multiple_of(3) && (i - 2) / 3 < slots);
    let (fields, unnamed) = if lined_up {
        let mut fields = vec![
            Field {
                key: "",
                value: "",
                offset: coords_at.offset,
            };
            slots
        ];
        for (i, f) in &named {
            fields[(i - 2) / 3] = *f;
        }
        (fields, slots - markers)
    } else {
        (named.into_iter().map(|(_, f)| f).collect(), 0)
    };
    if labels.len() != 3 * fields.len() {
        return Err(at(
            ReadErrorKind::Inconsistent,
            origin,
            text,
            coords_at.offset,
            coords_at.text.len(),
            format!(
                "the coordinate line has {} labels for {} markers (expected {}, `X1 Y1 Z1 …`)",
                labels.len(),
                markers,
                3 * markers
            ),
        ));
    }
    if let Some(bad) = labels.iter().find(|c| {
        c.text.parse::<f64>().is_ok() || !c.text.starts_with(['X', 'Y', 'Z', 'x', 'y', 'z'])
    }) {
        return Err(syntax(
            origin,
            text,
            coords_at.offset + bad.column,
            bad.text.len(),
            format!(
                "expected a coordinate label (`X1`, `Y1`, `Z1`, …), found `{}`",
                shorten(bad.text)
            ),
        ));
    }
    Ok((fields, unnamed))
}

/// What a data cell holds.
enum Value {
    Number(f64),
    /// Empty or `NaN`: the marker was not seen.
    Missing,
    /// Not a number.
    Damaged,
}

#[inline]
fn value(cell: &str) -> Value {
    // Nearly every cell is a plain number without blanks: try that first.
    if let Some(v) = fast_decimal(cell) {
        return Value::Number(v);
    }
    let t = cell.trim_matches(' ');
    if t.is_empty() {
        return Value::Missing;
    }
    if let Some(v) = fast_decimal(t) {
        return Value::Number(v);
    }
    match t.parse::<f64>() {
        Ok(v) if v.is_nan() => Value::Missing,
        Ok(v) => Value::Number(v),
        // `NA`, `#N/A`, `-1.#IND00`: written for a marker that was not seen.
        Err(_) if missing_value_word(t) => Value::Missing,
        Err(_) => Value::Damaged,
    }
}

/// `data := blank* row (EOL blank* row)* blank*`,
/// `row := frame sep time (sep x sep y sep z){markers} sep*`
///
/// ```text
/// 1  0.00000  120.5  950.2  35.1  -118.9  951.0  33.8
/// 2  0.01667  121.0  949.8  38.4
/// ```
///
/// Rules of repair (lenient mode): a cell that is not a number makes that marker's sample
/// missing and is counted; a short row (trailing empty cells trimmed, or an interrupted last
/// row) is padded with missing cells, as long as the padding stays within the bytes read so
/// far. With `strict` both are errors.
pub(crate) fn body(
    lines: &mut Lines<'_>,
    markers: usize,
    to_canonical: DMat3,
    text: &str,
    origin: &str,
    opts: &ReadOptions,
) -> Result<Body, ReadError> {
    let width = 2 + 3 * markers;
    let remaining = text.len().saturating_sub(lines.pos);
    // Never trust a declared count: reserve by what the bytes can hold (a row is at least
    // `width` bytes, its separators).
    let rows_hint = (remaining / width.max(1)).min(1 << 16);
    let mut body = Body {
        markers: (0..markers)
            .map(|_| (Vec::with_capacity(rows_hint), Vec::with_capacity(rows_hint)))
            .collect(),
        data_offset: lines.pos,
        ..Body::default()
    };
    let mut row_cells: Vec<RowCell<'_>> = Vec::with_capacity(width + 4);
    let mut padded = 0usize;
    while let Some(line) = lines.next_line() {
        if line.text.trim().is_empty() {
            continue;
        }
        if body.frames >= opts.max_frames {
            return Err(at(
                ReadErrorKind::Limit,
                origin,
                text,
                line.offset,
                line.text.len(),
                format!("more than {} frames", opts.max_frames),
            ));
        }
        split_row(line.text, &mut row_cells);
        // Trailing empty cells beyond the width are the writer's padding, not data.
        while row_cells.len() > width && row_cells.last().is_some_and(|c| c.1.trim().is_empty()) {
            row_cells.pop();
        }
        if row_cells.len() > width {
            let (col, cell, _) = row_cells[width];
            return Err(syntax(
                origin,
                text,
                line.offset + col,
                cell.len(),
                format!(
                    "expected {width} cells in this row (frame, time and 3 per marker), found more"
                ),
            ));
        }
        if row_cells.len() < width {
            let last = lines.at_end();
            // Lenient: a short row is a writer that trimmed trailing empty cells (markers not
            // seen), or an interrupted last row. The padding is budgeted by the bytes read so
            // far, so a few bytes can never stand for many samples.
            padded += width - row_cells.len();
            let over_budget = padded > line.offset + line.text.len();
            if opts.strict || over_budget {
                let kind = if last && !over_budget {
                    ReadErrorKind::Truncated
                } else {
                    ReadErrorKind::Syntax
                };
                return Err(at(
                    kind,
                    origin,
                    text,
                    line.offset + line.text.len(),
                    0,
                    format!(
                        "expected {width} cells in this row (frame, time and 3 per marker), found {}",
                        row_cells.len()
                    ),
                ));
            }
            if last {
                body.padded_last = true;
                body.padded_last_at = line.offset;
            } else {
                body.short_rows += 1;
            }
        }
        row(
            &row_cells,
            line,
            &mut body,
            to_canonical,
            text,
            origin,
            opts,
        )?;
        body.frames += 1;
    }
    Ok(body)
}

/// A data row's cell: its byte offset in the line, its text, and its number when the fast
/// scan read it (`None`: [`value`] decides).
type RowCell<'a> = (usize, &'a str, Option<f64>);

/// Splits a data row into cells, reusing `out`.
///
/// The common cell, a number of the fast form ending exactly at the separator, is read as it
/// is cut: it is then the whole cell, and its value bit-identical to what [`value`] gives.
#[inline]
fn split_row<'a>(line: &'a str, out: &mut Vec<RowCell<'a>>) {
    out.clear();
    let bytes = line.as_bytes();
    if bytes.contains(&b'\t') {
        let mut start = 0;
        loop {
            if let Some((v, len)) = scan_f64(&bytes[start..]) {
                let end = start + len;
                if end == bytes.len() || bytes[end] == b'\t' {
                    out.push((start, &line[start..end], Some(v)));
                    if end == bytes.len() {
                        return;
                    }
                    start = end + 1;
                    continue;
                }
            }
            let Some(i) = find_byte(b'\t', &bytes[start..]) else {
                out.push((start, &line[start..], None));
                return;
            };
            out.push((start, &line[start..start + i], None));
            start += i + 1;
        }
    } else {
        let mut i = 0;
        while i < bytes.len() {
            while i < bytes.len() && bytes[i] == b' ' {
                i += 1;
            }
            let start = i;
            if let Some((v, len)) = scan_f64(&bytes[i..])
                && (i + len == bytes.len() || bytes[i + len] == b' ')
            {
                i += len;
                out.push((start, &line[start..i], Some(v)));
                continue;
            }
            while i < bytes.len() && bytes[i] != b' ' {
                i += 1;
            }
            if i > start {
                out.push((start, &line[start..i], None));
            }
        }
    }
}

/// One data row into the body.
fn row(
    cells: &[RowCell<'_>],
    line: Line<'_>,
    body: &mut Body,
    to_canonical: DMat3,
    text: &str,
    origin: &str,
    opts: &ReadOptions,
) -> Result<(), ReadError> {
    let mut damage = |col: usize, cell: &str, what: &str| -> Result<(), ReadError> {
        if opts.strict {
            return Err(syntax(
                origin,
                text,
                line.offset + col,
                cell.len(),
                format!("expected {what}, found `{}`", shorten(cell.trim())),
            ));
        }
        body.damaged += 1;
        body.first_damage
            .get_or_insert((line.offset + col, cell.len()));
        Ok(())
    };
    if let Some(&(col, cell, fast)) = cells.first()
        && fast.is_none()
        && matches!(value(cell), Value::Damaged)
    {
        damage(col, cell, "a frame number")?;
    }
    if let Some(&(col, cell, fast)) = cells.get(1) {
        match fast.map_or_else(|| value(cell), Value::Number) {
            Value::Number(t) => {
                body.first_time.get_or_insert(t);
                body.last_time = Some(t);
            }
            Value::Damaged => damage(col, cell, "a time in seconds")?,
            Value::Missing => {}
        }
    }
    for m in 0..body.markers.len() {
        let mut p = [0.0; 3];
        let mut seen = true;
        for (k, slot) in p.iter_mut().enumerate() {
            let Some(&(col, cell, fast)) = cells.get(2 + 3 * m + k) else {
                seen = false;
                continue;
            };
            match fast.map_or_else(|| value(cell), Value::Number) {
                // An infinity is not a position either.
                Value::Number(v) if v.is_finite() => *slot = v,
                Value::Number(_) | Value::Missing => seen = false,
                Value::Damaged => {
                    seen = false;
                    damage(col, cell, "a coordinate (a number, or empty)")?;
                }
            }
        }
        let (positions, valid) = &mut body.markers[m];
        positions.push(to_canonical * DVec3::from_array(p));
        valid.push(seen);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_split_on_tabs_or_space_runs() {
        let c = cells("a\t\t b \tc");
        let texts: Vec<&str> = c.iter().map(|c| c.text).collect();
        assert_eq!(texts, ["a", "", "b", "c"]);
        assert_eq!(c[2].column, 4);
        let texts: Vec<&str> = cells("  a  b c ").iter().map(|c| c.text).collect();
        assert_eq!(texts, ["a", "b", "c"]);
    }

    #[test]
    fn missing_value_words_are_missing_not_damage() {
        for cell in ["", "NaN", "NA", "-1.#IND00", "1.#QNAN0", "#N/A"] {
            assert!(matches!(value(cell), Value::Missing), "{cell:?}");
        }
        for cell in ["1.#XYZ", "N.A.", "x"] {
            assert!(matches!(value(cell), Value::Damaged), "{cell:?}");
        }
    }

    #[test]
    fn header_rules() {
        assert_eq!(file_type_line("PathFileType\t4"), Ok(("", "\t4")));
        assert!(file_type_line("DataRate\t60").is_err());
        assert!(names_line_start("Frame#\tTime\tLASI").is_ok());
        assert!(names_line_start("Frame  Time").is_ok());
        assert!(names_line_start("Time\tFrame#").is_err());
    }

    #[test]
    fn values_tell_missing_from_damaged() {
        assert!(matches!(value(" 1.5 "), Value::Number(v) if (v - 1.5).abs() < 1e-12));
        assert!(matches!(value(""), Value::Missing));
        assert!(matches!(value("NaN"), Value::Missing));
        assert!(matches!(value("abc"), Value::Damaged));
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(4000))]

        /// The cutter cuts what splitting on TABs (else on runs of spaces) cuts, and its
        /// numbers are [`value`]'s, bit for bit.
        #[test]
        fn rows_split_like_the_plain_splitter(line in "[-+0-9.eE \t,xN]{0,40}") {
            let mut fast = Vec::new();
            split_row(&line, &mut fast);
            let mut plain: Vec<(usize, &str)> = Vec::new();
            let mut at = 0;
            if line.contains('\t') {
                for cell in line.split('\t') {
                    plain.push((at, cell));
                    at += cell.len() + 1;
                }
            } else {
                for cell in line.split(' ') {
                    if !cell.is_empty() {
                        plain.push((at, cell));
                    }
                    at += cell.len() + 1;
                }
            }
            let cut: Vec<(usize, &str)> = fast.iter().map(|c| (c.0, c.1)).collect();
            proptest::prop_assert_eq!(&cut, &plain);
            for (_, text, v) in &fast {
                if let Some(v) = v {
                    proptest::prop_assert!(matches!(value(text), Value::Number(w) if w.to_bits() == v.to_bits()));
                }
            }
        }
    }

    #[test]
    fn rows_split_keeping_empty_cells() {
        let mut out = Vec::new();
        split_row("1\t0.0\t\t2", &mut out);
        assert_eq!(
            out,
            [
                (0, "1", Some(1.0)),
                (2, "0.0", Some(0.0)),
                (6, "", None),
                (7, "2", Some(2.0))
            ]
        );
        split_row("1  0.0 2", &mut out);
        assert_eq!(
            out,
            [
                (0, "1", Some(1.0)),
                (3, "0.0", Some(0.0)),
                (7, "2", Some(2.0))
            ]
        );
        split_row(" 1\tx\t", &mut out);
        assert_eq!(out, [(0, " 1", None), (3, "x", None), (5, "", None)]);
    }
}
