//! The YAML dialect description: a small YAML subset, parsed by hand with nom because format
//! crates may not depend on a YAML library. The CLI reads the file and passes its text as
//! `ReadOptions::params["dialect"]`.
//!
//! Grammar (one rule per line; `#` starts a comment where a value cannot continue):
//!
//! ```text
//! dialect  := (blank | comment | entry | columns)*
//! entry    := key ws* ":" ws* value ws* comment? EOL          ; at column 1
//! columns  := "columns:" ws* comment? EOL (indent column)+
//! column   := ws+ name ws* ":" ws* target ws* comment? EOL     ; indented
//! key      := [A-Za-z_][A-Za-z0-9_]*
//! name     := quoted | [^:#]+ (trimmed)                        ; a header cell, or a 1-based number
//! value    := quoted | [^#]* (trimmed)
//! quoted   := '"' ([^"\\] | "\\" any)* '"' | "'" ([^'] | "''")* "'"
//! ```

use kokkaku_model::{AxisConvention, EulerOrder, LengthUnit, ReadError, ReadErrorKind, SignedAxis};
use nom::Parser;
use nom::branch::alt;
use nom::bytes::complete::{is_not, tag, take_while, take_while1};
use nom::character::complete::{char, space0, space1};
use nom::combinator::{eof, opt, recognize};
use nom::error::context;
use nom::multi::many0;
use nom::sequence::{delimited, pair, preceded};

use crate::columns::{Channel, Column, Role, TimeUnit};
use crate::error::{ID, PResult};

/// A cell delimiter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Delimiter {
    Byte(u8),
    /// Runs of spaces and TABs.
    Whitespace,
}

/// What a dialect column maps to.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Mapping {
    /// The header cell, or a 1-based column number without a header.
    pub(crate) name: String,
    /// Byte offset of the name in the dialect text.
    pub(crate) offset: usize,
    pub(crate) len: usize,
    pub(crate) target: Target,
}

/// A column's meaning, as the dialect says.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Target {
    Time(TimeUnit),
    Frame,
    Sensor,
    Valid,
    Ignore,
    Value { sensor: String, channel: Channel },
}

impl Target {
    /// The column this target stands for.
    pub(crate) fn column(&self) -> Column<'_> {
        match self {
            Target::Time(u) => Column::Time(*u),
            Target::Frame => Column::Frame,
            Target::Sensor => Column::Sensor,
            Target::Valid => Column::Valid,
            Target::Ignore => Column::Ignored,
            Target::Value { sensor, channel } => Column::Value {
                sensor,
                role: Role::Plain,
                channel: *channel,
            },
        }
    }
}

/// A parsed dialect description.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct Dialect {
    pub(crate) delimiter: Option<Delimiter>,
    pub(crate) comment: Option<String>,
    pub(crate) skip_rows: usize,
    pub(crate) header: Option<bool>,
    pub(crate) units: Option<LengthUnit>,
    pub(crate) radians: Option<bool>,
    pub(crate) angle_order: Option<EulerOrder>,
    pub(crate) axes: Option<AxisConvention>,
    pub(crate) rate: Option<f64>,
    pub(crate) duplicates: Option<bool>,
    pub(crate) columns: Vec<Mapping>,
}

/// `key := [A-Za-z_][A-Za-z0-9_]*`
fn key(input: &str) -> PResult<'_, &str> {
    context(
        "a key (letters, digits, `_`)",
        recognize(pair(
            take_while1(|c: char| c.is_ascii_alphabetic() || c == '_'),
            take_while(|c: char| c.is_ascii_alphanumeric() || c == '_'),
        )),
    )
    .parse(input)
}

/// `quoted := '"' … '"' | "'" … "'"` — the text between the quotes, escapes undone.
fn quoted(input: &str) -> PResult<'_, String> {
    let double = delimited(
        char('"'),
        many0(alt((
            preceded(char('\\'), nom::character::complete::anychar),
            nom::character::complete::none_of("\"\\"),
        ))),
        context("a closing `\"`", char('"')),
    )
    .map(|cs: Vec<char>| cs.into_iter().collect::<String>());
    let single = delimited(
        char('\''),
        many0(alt((
            tag("''").map(|_| '\''),
            nom::character::complete::none_of("'"),
        ))),
        context("a closing `'`", char('\'')),
    )
    .map(|cs: Vec<char>| cs.into_iter().collect::<String>());
    alt((double, single)).parse(input)
}

/// `value := quoted | [^#]*` then an optional comment and the end of the line.
fn value(input: &str) -> PResult<'_, String> {
    let (rest, v) = alt((
        quoted,
        opt(is_not("#")).map(|s: Option<&str>| s.unwrap_or("").trim().to_owned()),
    ))
    .parse(input)?;
    let (rest, ()) = line_end(rest)?;
    Ok((rest, v))
}

/// `ws* comment? EOL`
fn line_end(input: &str) -> PResult<'_, ()> {
    context(
        "the end of the line (or a `#` comment)",
        (space0, opt(preceded(char('#'), nom::combinator::rest)), eof),
    )
    .map(|_| ())
    .parse(input)
}

/// `entry := key ws* ":" ws* value`
fn entry(input: &str) -> PResult<'_, (&str, String)> {
    let (rest, k) = key(input)?;
    let (rest, _) = (space0, context("`:` after the key", char(':')), space0).parse(rest)?;
    let (rest, v) = value(rest)?;
    Ok((rest, (k, v)))
}

/// `column := ws+ name ws* ":" ws* target` — the name and its offset in the line.
fn column(input: &str) -> PResult<'_, (String, usize, usize, String, usize)> {
    let (after_ws, _) = space1(input)?;
    let start = input.len() - after_ws.len();
    let (rest, name) = context(
        "a column name",
        alt((quoted, is_not(":#").map(|s: &str| s.trim_end().to_owned()))),
    )
    .parse(after_ws)?;
    let len = after_ws.len() - rest.len();
    let (rest, _) = (
        space0,
        context("`:` after the column name", char(':')),
        space0,
    )
        .parse(rest)?;
    let target_start = input.len() - rest.len();
    let (rest, target) = value(rest)?;
    Ok((rest, (name, start, len, target, target_start)))
}

/// A dialect error at `offset` of the dialect text.
fn error(
    origin: &str,
    text: &str,
    offset: usize,
    len: usize,
    message: impl Into<String>,
) -> ReadError {
    ReadError::text(
        ReadErrorKind::Syntax,
        ID,
        origin,
        text,
        offset,
        len,
        message,
    )
}

/// Parses a dialect description; errors name the dialect file, line and column.
// One arm per key: a table of settings reads best as one match.
#[allow(clippy::too_many_lines)]
pub(crate) fn parse(text: &str, origin: &str) -> Result<Dialect, ReadError> {
    let mut d = Dialect::default();
    let mut in_columns = false;
    let mut offset = 0;
    for raw in text.split_inclusive('\n') {
        let line = raw.trim_end_matches(['\n', '\r']);
        let at = offset;
        offset += raw.len();
        let trimmed = line.trim_start();
        if trimmed.is_empty() || trimmed.starts_with('#') || trimmed == "---" {
            continue;
        }
        let rule_error = |e: nom::Err<crate::error::TableError<'_>>| match e {
            nom::Err::Error(e) | nom::Err::Failure(e) => {
                let col = line.len() - e.rest.len();
                let what = if e.expected.is_empty() {
                    "a `key: value` line"
                } else {
                    e.expected
                };
                error(origin, text, at + col, 1, format!("expected {what}"))
            }
            nom::Err::Incomplete(_) => error(origin, text, at, 0, "expected a `key: value` line"),
        };
        if line.starts_with([' ', '\t']) {
            if !in_columns {
                return Err(error(
                    origin,
                    text,
                    at,
                    line.len(),
                    "expected a key at the start of the line (only `columns:` has indented entries)",
                ));
            }
            let (_, (name, start, len, target, target_start)) = column(line).map_err(rule_error)?;
            let target_at = at + target_start;
            let target = parse_target(&target).ok_or_else(|| {
                error(
                    origin,
                    text,
                    target_at,
                    target.len(),
                    format!(
                        "expected a column target (`S1.x`, `S1.qw`, `S1.az`, `time`, `frame`, `sensor`, `valid`, `ignore`), found `{target}`"
                    ),
                )
            })?;
            d.columns.push(Mapping {
                name,
                offset: at + start,
                len,
                target,
            });
            continue;
        }
        in_columns = false;
        let (_, (k, v)) = entry(line).map_err(rule_error)?;
        let colon = line.find(':').map_or(0, |i| i + 1);
        let after = &line[colon..];
        let value_at = at + colon + (after.len() - after.trim_start().len());
        let bad = |what: &str| {
            error(
                origin,
                text,
                value_at,
                v.len().max(1),
                format!("`{k}`: expected {what}, found `{v}`"),
            )
        };
        match k {
            "columns" => {
                if !v.is_empty() {
                    return Err(bad(
                        "nothing after `columns:` (its entries go on indented lines)",
                    ));
                }
                in_columns = true;
            }
            "name" | "description" => {}
            "delimiter" => {
                d.delimiter = Some(match v.as_str() {
                    "," | "comma" => Delimiter::Byte(b','),
                    ";" | "semicolon" => Delimiter::Byte(b';'),
                    "|" | "pipe" => Delimiter::Byte(b'|'),
                    "\t" | "tab" | "\\t" => Delimiter::Byte(b'\t'),
                    "space" | "spaces" | "whitespace" | " " => Delimiter::Whitespace,
                    _ => return Err(bad("`,`, `;`, `|`, `tab` or `whitespace`")),
                });
            }
            "comment" => d.comment = Some(v.clone()).filter(|c| !c.is_empty()),
            "skip_rows" => d.skip_rows = v.parse().map_err(|_| bad("a whole number"))?,
            "header" => d.header = Some(boolean(&v).ok_or_else(|| bad("`true` or `false`"))?),
            "duplicates" => {
                d.duplicates = Some(match v.as_str() {
                    "flag" => true,
                    "keep" => false,
                    _ => return Err(bad("`flag` or `keep`")),
                });
            }
            "units" => d.units = Some(unit(&v).ok_or_else(|| bad("mm, cm, m, in or ft"))?),
            "angles" => {
                d.radians = Some(match v.as_str() {
                    "deg" | "degrees" => false,
                    "rad" | "radians" => true,
                    _ => return Err(bad("`deg` or `rad`")),
                });
            }
            "angle_order" => {
                d.angle_order =
                    Some(euler_order(&v).ok_or_else(|| bad("zyx, zxy, yxz, yzx, xyz or xzy"))?);
            }
            "up" => d.axes = Some(up_axis(&v).ok_or_else(|| bad("x, -x, y, -y, z or -z"))?),
            "axes" => {
                d.axes = Some(
                    axes(&v).ok_or_else(|| bad("`tracker` or three signed axes (`+z -x -y`)"))?,
                );
            }
            "rate" => {
                d.rate = Some(
                    v.parse::<f64>()
                        .ok()
                        .filter(|r| r.is_finite() && *r > 0.0)
                        .ok_or_else(|| bad("a frame rate in hertz"))?,
                );
            }
            _ => {
                return Err(error(
                    origin,
                    text,
                    at,
                    k.len(),
                    format!(
                        "unknown key `{k}` (expected delimiter, comment, skip_rows, header, units, angles, angle_order, up, axes, rate, duplicates or columns)"
                    ),
                ));
            }
        }
    }
    Ok(d)
}

fn boolean(v: &str) -> Option<bool> {
    match v {
        "true" | "yes" | "on" => Some(true),
        "false" | "no" | "off" => Some(false),
        _ => None,
    }
}

/// A length unit word.
pub(crate) fn unit(v: &str) -> Option<LengthUnit> {
    Some(match v.to_ascii_lowercase().as_str() {
        "mm" | "millimeters" | "millimetres" => LengthUnit::Millimetres,
        "cm" | "centimeters" | "centimetres" => LengthUnit::Centimetres,
        "m" | "meters" | "metres" => LengthUnit::Metres,
        "in" | "inch" | "inches" => LengthUnit::Inches,
        "ft" | "feet" => LengthUnit::Feet,
        _ => return None,
    })
}

/// An Euler order word (`zyx`).
pub(crate) fn euler_order(v: &str) -> Option<EulerOrder> {
    Some(match v.to_ascii_lowercase().as_str() {
        "zyx" => EulerOrder::Zyx,
        "zxy" => EulerOrder::Zxy,
        "yxz" => EulerOrder::Yxz,
        "yzx" => EulerOrder::Yzx,
        "xyz" => EulerOrder::Xyz,
        "xzy" => EulerOrder::Xzy,
        _ => return None,
    })
}

/// The right-handed convention with file axis `v` up (`z` is the model's `Z_UP`).
pub(crate) fn up_axis(v: &str) -> Option<AxisConvention> {
    use kokkaku_model::Axis;
    let up: SignedAxis = v.parse().ok()?;
    let s = SignedAxis::new;
    let images = match (up.axis, up.negative) {
        (Axis::Y, false) => return Some(AxisConvention::Y_UP),
        (Axis::Z, false) => return Some(AxisConvention::Z_UP),
        (Axis::Y, true) => [s(Axis::X, false), s(Axis::Y, true), s(Axis::Z, true)],
        (Axis::Z, true) => [s(Axis::X, false), s(Axis::Z, false), s(Axis::Y, true)],
        (Axis::X, false) => [s(Axis::Y, false), s(Axis::X, true), s(Axis::Z, false)],
        (Axis::X, true) => [s(Axis::Y, true), s(Axis::X, false), s(Axis::Z, false)],
    };
    Some(AxisConvention { images })
}

/// `tracker` (x forward, y right, z down) or the canonical images of the file's x, y, z
/// (`+z -x -y`, commas allowed).
pub(crate) fn axes(v: &str) -> Option<AxisConvention> {
    if v.eq_ignore_ascii_case("tracker") {
        return Some(AxisConvention::TRACKER_Z_DOWN);
    }
    let mut images = [SignedAxis::new(kokkaku_model::Axis::X, false); 3];
    let mut n = 0;
    for word in v.split([' ', ',', '\t']).filter(|w| !w.is_empty()) {
        if n == 3 {
            return None;
        }
        images[n] = word.parse().ok()?;
        n += 1;
    }
    let c = AxisConvention { images };
    (n == 3 && c.is_valid()).then_some(c)
}

/// `target := "time" | "time_ms" | "frame" | "sensor" | "valid" | "ignore" | [sensor "."] channel`
fn parse_target(t: &str) -> Option<Target> {
    let t = t.trim();
    Some(match t.to_ascii_lowercase().as_str() {
        "time" | "time_s" => Target::Time(TimeUnit::Seconds),
        "time_ms" => Target::Time(TimeUnit::Millis),
        "frame" => Target::Frame,
        "sensor" => Target::Sensor,
        "valid" => Target::Valid,
        "ignore" => Target::Ignore,
        _ => {
            let (sensor, word) = t.rsplit_once('.').unwrap_or(("", t));
            let channel = match crate::columns::channel_word(word)? {
                Channel::W => Channel::Qw,
                c => c,
            };
            Target::Value {
                sensor: sensor.to_owned(),
                channel,
            }
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rules() {
        assert_eq!(key("skip_rows: 2"), Ok((": 2", "skip_rows")));
        assert!(key("2x").is_err());
        assert_eq!(quoted("\"a\\\"b\" rest"), Ok((" rest", "a\"b".to_owned())));
        assert_eq!(quoted("'it''s'"), Ok(("", "it's".to_owned())));
        assert_eq!(
            entry("units: mm  # millimetres").map(|r| r.1),
            Ok(("units", "mm".to_owned()))
        );
        assert!(entry("units mm").is_err());
        let (_, (name, start, _, target, at)) = column("  \"x (mm)\": S1.x").unwrap();
        assert_eq!(at, 12);
        assert_eq!(
            (name.as_str(), start, target.as_str()),
            ("x (mm)", 2, "S1.x")
        );
    }

    #[test]
    fn a_whole_dialect() {
        let text = "# LIBERTY lab log\ndelimiter: ','\nunits: cm\naxes: tracker\nskip_rows: 1\ncolumns:\n  Time: time\n  w1: 1.qw\n  loc1_x: 1.x\n";
        let d = parse(text, "d.yaml").unwrap();
        assert_eq!(d.delimiter, Some(Delimiter::Byte(b',')));
        assert_eq!(d.units, Some(LengthUnit::Centimetres));
        assert_eq!(d.axes, Some(AxisConvention::TRACKER_Z_DOWN));
        assert_eq!(d.skip_rows, 1);
        assert_eq!(d.columns.len(), 3);
        assert_eq!(
            d.columns[1].target,
            Target::Value {
                sensor: "1".into(),
                channel: Channel::Qw
            }
        );
        assert_eq!(
            &text[d.columns[2].offset..d.columns[2].offset + 6],
            "loc1_x"
        );
    }

    #[test]
    fn errors_are_located() {
        let e = parse("units: mm\nbogus: 1\n", "d.yaml").unwrap_err();
        assert_eq!(
            e.to_string(),
            "d.yaml:2:1: unknown key `bogus` (expected delimiter, comment, skip_rows, header, units, angles, angle_order, up, axes, rate, duplicates or columns)"
        );
        let e = parse("units: furlong\n", "d.yaml").unwrap_err();
        assert!(
            e.to_string().starts_with("d.yaml:1:8: `units`: expected"),
            "{e}"
        );
        let e = parse("columns:\n  a: S1.banana\n", "d.yaml").unwrap_err();
        assert!(e.to_string().starts_with("d.yaml:2:6:"), "{e}");
        // The target is located after the colon even when the name contains its text.
        let e = parse("columns:\n  bogus: bogus\n", "d.yaml").unwrap_err();
        assert!(e.to_string().starts_with("d.yaml:2:10:"), "{e}");
    }

    #[test]
    fn axes_words() {
        assert_eq!(axes("+z -x -y"), Some(AxisConvention::TRACKER_Z_DOWN));
        assert_eq!(axes("+x,+y,+z"), Some(AxisConvention::Y_UP));
        assert_eq!(axes("+x +x +z"), None);
        for a in SignedAxis::ALL {
            let c = up_axis(&a.to_string()).unwrap();
            assert!(c.is_right_handed());
            assert_eq!(c.file_up(), a);
        }
    }
}
