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

    #[test]
    fn lines_keep_offsets_and_drop_endings() {
        let v: Vec<_> = lines("a\r\nbc\nd").collect();
        assert_eq!(v, vec![(0, "a"), (3, "bc"), (6, "d")]);
    }
}
