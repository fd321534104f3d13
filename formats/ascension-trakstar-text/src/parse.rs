//! The `PyTrak` log grammar: comment lines, a header row naming the columns, then one row per
//! sensor per sample.
//!
//! ```text
//! file    := (comment | blank)* header EOL (row | comment | blank)*
//! comment := "#" text EOL
//! header  := name ("," name)*          ; subject_id time sensor x y z a e r quality udp …
//! row     := cell ("," cell)*          ; as many cells as the header has names
//! EOL     := LF | CR LF
//! ```

use kokkaku_readkit::numbers::scan_f64;
use nom::bytes::complete::take_till;
use nom::character::complete::char;
use nom::multi::separated_list1;
use nom::{IResult, Parser};

/// What a column holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Column {
    /// `subject_id` (Expyriment), ignored.
    Subject,
    /// `time`.
    Time,
    /// `sensor`.
    Sensor,
    /// `x`, `y`, `z`, `a`, `e`, `r` (index 0..6).
    Value(usize),
    /// `quality`.
    Quality,
    /// Anything else (`udp`, …), ignored.
    Other,
}

/// The column a header name stands for.
pub(crate) fn classify(name: &str) -> Column {
    let n = name.trim().trim_matches('"').to_ascii_lowercase();
    match n.as_str() {
        "subject_id" | "subject" => Column::Subject,
        "time" | "timestamp" | "time_ms" => Column::Time,
        "sensor" | "sensor_id" => Column::Sensor,
        "x" => Column::Value(0),
        "y" => Column::Value(1),
        "z" => Column::Value(2),
        "a" | "azimuth" => Column::Value(3),
        "e" | "elevation" => Column::Value(4),
        "r" | "roll" => Column::Value(5),
        "quality" | "q" => Column::Quality,
        _ => Column::Other,
    }
}

/// `header := name ("," name)*`: the cells of the header line.
pub(crate) fn header(line: &str) -> IResult<&str, Vec<&str>> {
    separated_list1(char(','), take_till(|c| c == ',')).parse(line)
}

/// The columns of a header line: where time, sensor, the six values and quality are.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct Layout {
    /// What each cell is.
    pub(crate) columns: Vec<Column>,
    /// `true` when azimuth, elevation and roll are all there.
    pub(crate) angles: bool,
    /// `true` when there is a time column.
    pub(crate) time: bool,
    /// `true` when there is a quality column.
    pub(crate) quality: bool,
}

/// The layout of a header line, or the name of the first required column it lacks.
pub(crate) fn layout(line: &str) -> Result<Layout, &'static str> {
    let (_, cells) = header(line).map_err(|_| "a header row")?;
    let columns: Vec<Column> = cells.iter().map(|c| classify(c)).collect();
    let has = |c: Column| columns.contains(&c);
    if !has(Column::Sensor) {
        return Err("a `sensor` column");
    }
    for (i, name) in ["x", "y", "z"].iter().enumerate() {
        if !has(Column::Value(i)) {
            return Err(match *name {
                "x" => "an `x` column",
                "y" => "a `y` column",
                _ => "a `z` column",
            });
        }
    }
    let angles = (3..6).all(|i| has(Column::Value(i)));
    Ok(Layout {
        angles,
        time: has(Column::Time),
        quality: has(Column::Quality),
        columns,
    })
}

/// One data row.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Row<'a> {
    /// The time cell (NaN without a time column).
    pub(crate) time: f64,
    /// The sensor cell, trimmed.
    pub(crate) sensor: &'a str,
    /// x, y, z, a, e, r (angles 0 when absent; NaN for `nan`/`None`/empty cells).
    pub(crate) values: [f64; 6],
    /// The quality cell (0 when absent).
    pub(crate) quality: u16,
}

/// Why a row does not parse: the byte offset in the line and what was expected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct RowError {
    /// Offset of the offending cell in the line.
    pub(crate) at: usize,
    /// Its length.
    pub(crate) len: usize,
    /// What was expected.
    pub(crate) expected: &'static str,
}

/// A number cell: a float, or a missing value (`nan`, `None`, empty) as NaN.
#[inline]
fn number(cell: &str) -> Option<f64> {
    let t = cell.trim();
    // The float parser already takes `nan`; the other missing-value spellings are rare, so
    // they are looked at only when it fails.
    t.parse()
        .ok()
        .or_else(|| (t.is_empty() || t.eq_ignore_ascii_case("none")).then_some(f64::NAN))
}

/// `row := cell ("," cell)*` with the header's number of cells.
pub(crate) fn row<'a>(line: &'a str, layout: &Layout) -> Result<Row<'a>, RowError> {
    let mut out = Row {
        time: f64::NAN,
        sensor: "",
        values: [0.0; 6],
        quality: 0,
    };
    let mut offset = 0;
    let mut cells = line.split(',');
    for column in &layout.columns {
        let Some(cell) = cells.next() else {
            return Err(RowError {
                at: line.len(),
                len: 0,
                expected: "another cell: the row has fewer cells than the header",
            });
        };
        let bad = |expected| RowError {
            at: offset,
            len: cell.len(),
            expected,
        };
        match column {
            Column::Time => out.time = number(cell).ok_or_else(|| bad("a time"))?,
            Column::Sensor => {
                out.sensor = cell.trim();
                if out.sensor.is_empty() {
                    return Err(bad("a sensor number"));
                }
            }
            Column::Value(i) => out.values[*i] = number(cell).ok_or_else(|| bad("a number"))?,
            Column::Quality => {
                let q = number(cell).ok_or_else(|| bad("a quality number"))?;
                out.quality = if q.is_finite() {
                    q.clamp(0.0, f64::from(u16::MAX)) as u16
                } else {
                    0
                };
            }
            Column::Subject | Column::Other => {}
        }
        offset += cell.len() + 1;
    }
    if cells.next().is_some() {
        return Err(RowError {
            at: offset.saturating_sub(1),
            len: line.len().saturating_sub(offset.saturating_sub(1)),
            expected: "the end of the row: it has more cells than the header",
        });
    }
    Ok(out)
}

/// The fast path of [`row`] for the rows nearly every file is made of: plain numbers and a
/// bare sensor name between single commas. Parses the row at the start of `text` and returns
/// it with the bytes it took, its line ending included; `None` for anything else (blanks,
/// quotes, `nan`, a blank or comment line, a wrong cell count), which the caller then gives
/// to [`row`] so that skipping rules and error positions stay those of the grammar.
///
/// One pass over the bytes, no allocation: each number is scanned where it stands and must
/// end at the comma (or the line end) — then the cell is exactly what [`row`] would cut, and
/// the value bit-identical to its `str::parse`.
#[inline]
pub(crate) fn fast_row<'a>(text: &'a str, layout: &Layout) -> Option<(Row<'a>, usize)> {
    let b = text.as_bytes();
    // Blank and comment lines (leading blanks, `#`) are the caller's to skip.
    if !b
        .first()
        .is_some_and(|c| c.is_ascii_graphic() && *c != b'#')
    {
        return None;
    }
    let mut out = Row {
        time: f64::NAN,
        sensor: "",
        values: [0.0; 6],
        quality: 0,
    };
    let mut i = 0;
    let last = layout.columns.len().checked_sub(1)?;
    for (k, column) in layout.columns.iter().enumerate() {
        let start = i;
        match column {
            Column::Time | Column::Value(_) | Column::Quality => {
                let (v, len) = scan_f64(&b[i..])?;
                i += len;
                match column {
                    Column::Time => out.time = v,
                    Column::Value(j) => out.values[*j] = v,
                    _ => {
                        out.quality = if v.is_finite() {
                            v.clamp(0.0, f64::from(u16::MAX)) as u16
                        } else {
                            0
                        };
                    }
                }
            }
            Column::Sensor | Column::Subject | Column::Other => {
                while i < b.len() && b[i] != b',' && b[i] != b'\n' {
                    i += 1;
                }
                if *column == Column::Sensor {
                    // The last cell ends before a CR LF's CR, as the grammar's line does.
                    let end = if k == last && i > start && b[i - 1] == b'\r' {
                        i - 1
                    } else {
                        i
                    };
                    // A name with blanks or other text around it is trimmed by the grammar.
                    let name = &b[start..end];
                    let plain = |c: &u8| c.is_ascii_graphic();
                    if !(name.first().is_some_and(plain) && name.last().is_some_and(plain)) {
                        return None;
                    }
                    out.sensor = &text[start..end];
                }
            }
        }
        if k < last {
            if b.get(i) != Some(&b',') {
                return None;
            }
            i += 1;
        }
    }
    // The line end: LF, CR LF, or the end of the text (a lone CR before it too). An ignored
    // last cell took the CR with it, as the grammar's line (CR stripped) would not: only its
    // existence matters there.
    match b.get(i..) {
        Some([] | [b'\r']) => Some((out, b.len())),
        Some([b'\n', ..]) => Some((out, i + 1)),
        Some([b'\r', b'\n', ..]) => Some((out, i + 2)),
        _ => None,
    }
}

/// The lines of `text` with their byte offsets, without line endings.
pub(crate) fn lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    let mut offset = 0;
    text.split_inclusive('\n').map(move |raw| {
        let at = offset;
        offset += raw.len();
        let line = raw.strip_suffix('\n').unwrap_or(raw);
        (at, line.strip_suffix('\r').unwrap_or(line))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_names_the_columns() {
        let l = layout("time,sensor,x,y,z,a,e,r,quality,udp").unwrap();
        assert!(l.angles && l.time && l.quality);
        assert_eq!(l.columns[9], Column::Other);
        let old = layout("subject_id,time,sensor,x,y,z").unwrap();
        assert!(!old.angles && old.columns[0] == Column::Subject);
        assert_eq!(layout("time,x,y,z"), Err("a `sensor` column"));
        assert_eq!(layout("sensor,x,z"), Err("a `y` column"));
    }

    #[test]
    fn rows_parse_by_the_header() {
        let l = layout("subject_id,time,sensor,x,y,z").unwrap();
        let r = row("None,2533,0,-12.55078125,1.1162109375,-3.8671875", &l).unwrap();
        assert_eq!(r.sensor, "0");
        assert!((r.time - 2533.0).abs() < 1e-12 && (r.values[2] + 3.867_187_5).abs() < 1e-12);
        let e = row("None,2533,0,abc,1,2", &l).unwrap_err();
        assert_eq!((e.at, e.len), (12, 3));
        assert!(row("None,2533,0,1,2", &l).is_err());
        assert!(row("None,2533,0,1,2,3,4", &l).is_err());
        assert!(row("None,2533,0,nan,2,3", &l).unwrap().values[0].is_nan());
    }

    /// Row equality with NaN equal to NaN (the time of a layout without one).
    fn same_row(a: &Row<'_>, b: &Row<'_>) -> bool {
        let bits = |r: &Row<'_>| {
            let mut v = vec![r.time.to_bits()];
            v.extend(r.values.iter().map(|x| x.to_bits()));
            v
        };
        a.sensor == b.sensor && a.quality == b.quality && bits(a) == bits(b)
    }

    #[test]
    fn the_fast_row_takes_plain_rows_and_leaves_the_rest() {
        let l = layout("time,sensor,x,y,z,a,e,r,quality").unwrap();
        let (r, used) = fast_row("0.5,3,1.25,-2,3e1,10,20,30,7\r\nnext", &l).unwrap();
        assert_eq!(used, "0.5,3,1.25,-2,3e1,10,20,30,7\r\n".len());
        assert!(same_row(
            &r,
            &row("0.5,3,1.25,-2,3e1,10,20,30,7", &l).unwrap()
        ));
        for line in [
            "0.5, 3,1,2,3,4,5,6,7",
            "0.5,3,nan,2,3,4,5,6,7",
            "0.5,3,1,2,3,4,5,6",
            "0.5,3,1,2,3,4,5,6,7,8",
            "0.5,,1,2,3,4,5,6,7",
            "# 0.5,3,1,2,3,4,5,6,7",
            " 0.5,3,1,2,3,4,5,6,7",
            "",
        ] {
            assert!(fast_row(line, &l).is_none(), "{line}");
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(4000))]

        /// Whatever the fast path takes, the grammar reads the same way.
        #[test]
        fn the_fast_row_agrees_with_the_grammar(
            header in proptest::sample::select(vec![
                "time,sensor,x,y,z,a,e,r,quality",
                "subject_id,time,sensor,x,y,z",
                "sensor,x,y,z,udp",
                "x,y,z,sensor",
            ]),
            // Mostly plain cells, so that many rows take the fast path.
            cells in proptest::collection::vec(
                proptest::prop_oneof![
                    8 => proptest::sample::select(vec![
                        "0", "1.5", "-2.25", "3e2", "1E-3", "+4.", ".5", "12", "-0",
                    ]),
                    1 => proptest::sample::select(vec![
                        "nan", "None", "", " 1", "1 ", "x", "12345678901234567890", "1e400",
                        "#", "\r", "7\r", "a b", "1e", "-",
                    ]),
                ],
                0..12,
            ),
            ending in proptest::sample::select(vec!["", "\n", "\r\n", "\r", "\nmore"]),
        ) {
            let l = layout(header).unwrap();
            let line = cells.join(",");
            let text = format!("{line}{ending}");
            let fast = fast_row(&text, &l);
            // Rows of the header's width in plain cells are the fast path's to take.
            let plain = ["0", "1.5", "-2.25", "3e2", "1E-3", "+4.", ".5", "12", "-0"];
            if cells.len() == l.columns.len() && cells.iter().all(|c| plain.contains(c)) {
                proptest::prop_assert!(fast.is_some(), "{text:?}");
            }
            if let Some((fast, used)) = fast {
                let raw = text.split_inclusive('\n').next().unwrap_or("");
                proptest::prop_assert_eq!(used, raw.len());
                let grammar_line = raw.strip_suffix('\n').unwrap_or(raw);
                let grammar_line = grammar_line.strip_suffix('\r').unwrap_or(grammar_line);
                let slow = row(grammar_line, &l);
                proptest::prop_assert!(
                    slow.is_ok_and(|s| same_row(&s, &fast)),
                    "{text:?}"
                );
                proptest::prop_assert!(!grammar_line.trim_start().starts_with('#'));
            }
        }
    }

    #[test]
    fn lines_keep_offsets_and_drop_endings() {
        let v: Vec<_> = lines("a\r\nbc\nd").collect();
        assert_eq!(v, vec![(0, "a"), (3, "bc"), (6, "d")]);
    }
}
