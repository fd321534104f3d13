//! The files `cargo xtask new-format` writes. Placeholders: `{{id}}` (reader id), `{{crate}}`
//! (Rust crate name), `{{package}}` (package name), `{{Type}}` (reader type), `{{ext}}`.
//!
//! The crate reads a tiny placeholder dialect (a `# <id>` line, then `frame sensor x y z` rows
//! in metres) so that it builds, registers and passes its tests from the first minute.

/// Files of the reader crate, relative to `formats/<id>`.
pub(super) const CRATE_FILES: &[(&str, &str)] = &[
    ("Cargo.toml", CARGO_TOML),
    ("README.md", README),
    ("src/lib.rs", LIB_RS),
    ("src/reader.rs", READER_RS),
    ("src/sniff.rs", SNIFF_RS),
    ("src/parse.rs", PARSE_RS),
    ("src/error.rs", ERROR_RS),
    ("tests/fixtures.rs", FIXTURES_RS),
];

/// Files of the fixture folder, relative to `fixtures/<id>` (names are filled too).
pub(super) const FIXTURE_FILES: &[(&str, &str)] = &[
    ("README.md", FIXTURE_README),
    ("ok/0001_example.{{ext}}", FIXTURE_OK),
    ("err/0001_text_in_number.{{ext}}", FIXTURE_ERR),
];

const CARGO_TOML: &str = r#"[package]
name = "{{package}}"
description = "{{id}}: describe the dialect in one line"
version.workspace = true
edition.workspace = true
rust-version.workspace = true
license.workspace = true
publish.workspace = true

[package.metadata.kokkaku]
id = "{{id}}"
name = "{{id}}"
extensions = ["{{ext}}"]

[dependencies]
glam.workspace = true
kokkaku-model.workspace = true
nom.workspace = true

[dev-dependencies]
insta.workspace = true
kokkaku-readkit = { workspace = true, features = ["testing"] }

[lints]
workspace = true
"#;

const README: &str = r##"# `{{id}}`

Where the dialect came from (device, software, years), with sources.

## Grammar

```text
file := "# {{id}}" EOL row*
row  := frame ws sensor ws x ws y ws z EOL      ; metres, y up (placeholder: replace)
```

## Choices where the sources are silent (UNCONFIRMED)

List each hypothesis and what the reader accepts there.

## Fixtures

See `fixtures/{{id}}/README.md`.
"##;

const LIB_RS: &str = r"//! {{id}}: describe the dialect here, with a sample.
//!
//! ```text
//! # {{id}}
//! 0 S1 0.0 1.0 0.0
//! 0 S2 0.1 1.5 0.0
//! ```

mod error;
mod parse;
mod reader;
mod sniff;

pub use reader::{{Type}};

kokkaku_model::register_format!({{Type}});
";

const READER_RS: &str = r#"//! [`{{Type}}`]: parsed rows to a [`Recording`] in the canonical frame.

use kokkaku_model::{
    AxisConvention, Confidence, FormatInfo, FormatReader, LengthUnit, ReadError, ReadErrorKind,
    ReadOptions, Recording, Sensor, SourceFrame,
};

use crate::error::ID;

/// The {{id}} reader.
pub struct {{Type}};

static INFO: FormatInfo = FormatInfo {
    id: ID,
    name: "{{id}}",
    description: "{{id}}: describe the dialect in one line",
    extensions: &["{{ext}}"],
    orientations: false,
};

impl FormatReader for {{Type}} {
    fn info(&self) -> &'static FormatInfo {
        &INFO
    }

    fn sniff(&self, head: &[u8]) -> Option<Confidence> {
        crate::sniff::sniff(head)
    }

    fn read(&self, input: &[u8], origin: &str, opts: &ReadOptions) -> Result<Recording, ReadError> {
        let text = std::str::from_utf8(input).map_err(|e| {
            ReadError::binary(ReadErrorKind::Syntax, ID, origin, e.valid_up_to(), "expected text")
        })?;
        let rows = crate::parse::file(text, origin)?;
        let mut names: Vec<&str> = Vec::new();
        for r in &rows {
            if !names.contains(&r.sensor) {
                if names.len() >= opts.max_sensors {
                    return Err(ReadError::file(ReadErrorKind::Limit, ID, origin, "too many sensors"));
                }
                names.push(r.sensor);
            }
        }
        let frames = rows.iter().map(|r| r.frame + 1).max().unwrap_or(0);
        if frames > opts.max_frames || frames > rows.len() {
            return Err(ReadError::file(ReadErrorKind::Limit, ID, origin, "frame numbers beyond the rows"));
        }
        let mut recording = Recording::new(SourceFrame {
            unit: LengthUnit::Metres,
            axes: AxisConvention::Y_UP,
            declared: false,
            description: "right-handed, y up (placeholder)".into(),
        });
        for name in &names {
            let mut s = Sensor::new(*name, frames, false);
            s.valid.iter_mut().for_each(|v| *v = false);
            recording.sensors.push(s);
        }
        for r in &rows {
            let i = names.iter().position(|n| *n == r.sensor).unwrap_or(0);
            let s = &mut recording.sensors[i];
            s.positions[r.frame] = recording.source.axes.position_to_canonical(r.position, recording.source.unit);
            s.valid[r.frame] = true;
        }
        Ok(recording)
    }
}
"#;

const SNIFF_RS: &str = r##"//! Recognising the dialect from its first bytes.

use kokkaku_model::Confidence;

/// The placeholder dialect starts with `# {{id}}`.
pub(crate) fn sniff(head: &[u8]) -> Option<Confidence> {
    head.starts_with(b"# {{id}}").then_some(Confidence::CERTAIN)
}

#[cfg(test)]
mod tests {
    #[test]
    fn claims_its_signature_only() {
        assert!(super::sniff(b"# {{id}}\n0 S1 0 0 0\n").is_some());
        assert!(super::sniff(b"Segment: x").is_none());
    }
}
"##;

const PARSE_RS: &str = r##"//! The grammar, one function per rule.

use glam::DVec3;
use kokkaku_model::{ReadError, ReadErrorKind};
use nom::Parser;
use nom::bytes::complete::take_till1;
use nom::character::complete::{space0, space1, u64 as dec_u64};
use nom::combinator::all_consuming;
use nom::number::complete::double;

use crate::error::ID;

/// One row: a sample of one sensor.
pub(crate) struct Row<'a> {
    pub(crate) frame: usize,
    pub(crate) sensor: &'a str,
    pub(crate) position: DVec3,
}

type PResult<'a, T> = nom::IResult<&'a str, T>;

/// `row := frame ws sensor ws x ws y ws z`
fn row(input: &str) -> PResult<'_, Row<'_>> {
    let (rest, (_, frame, _, sensor, _, x, _, y, _, z, _)) = (
        space0,
        dec_u64,
        space1,
        take_till1(|c: char| c == ' ' || c == '\t'),
        space1,
        double,
        space1,
        double,
        space1,
        double,
        space0,
    )
        .parse(input)?;
    let frame = usize::try_from(frame).unwrap_or(usize::MAX);
    Ok((rest, Row { frame, sensor, position: DVec3::new(x, y, z) }))
}

/// `file := "# {{id}}" EOL row*`
pub(crate) fn file<'a>(text: &'a str, origin: &str) -> Result<Vec<Row<'a>>, ReadError> {
    let mut rows = Vec::new();
    let mut offset = 0;
    for (n, line) in text.split_inclusive('\n').enumerate() {
        let body = line.trim_end_matches(['\r', '\n']);
        if n > 0 && !body.trim().is_empty() {
            match all_consuming(row).parse(body) {
                Ok((_, r)) => rows.push(r),
                Err(nom::Err::Error(e) | nom::Err::Failure(e)) => {
                    let at = offset + body.len() - e.input.len();
                    return Err(ReadError::text(
                        ReadErrorKind::Syntax,
                        ID,
                        origin,
                        text,
                        at,
                        e.input.split([' ', '\t']).next().map_or(0, str::len),
                        "expected `frame sensor x y z`",
                    ));
                }
                Err(nom::Err::Incomplete(_)) => {}
            }
        }
        offset += line.len();
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows() {
        let (rest, r) = row("3 S1 0.5 1 -2").unwrap();
        assert_eq!((rest, r.frame, r.sensor), ("", 3, "S1"));
        assert!(row("x S1 0 0 0").is_err());
    }
}
"##;

const ERROR_RS: &str = r#"//! Error helpers of this reader.

/// The reader id, used in diagnostic codes.
pub(crate) const ID: &str = "{{id}}";
"#;

const FIXTURES_RS: &str = r#"//! Every fixture: `ok/` files read and their summaries are pinned; `err/` files fail and
//! their rendered diagnostics are pinned. Reader options come from the fixture's name
//! (`kokkaku_readkit::testing::fixture_options`).

use kokkaku_readkit::testing::{fixture_options, read_ok_fixture, render_err_fixture, snapshot_settings};
use {{crate}}::{{Type}};

#[test]
fn ok_fixtures_read() {
    insta::glob!("../../../fixtures/{{id}}", "ok/*", |path| {
        let rec = read_ok_fixture(&{{Type}}, path, &fixture_options(path));
        snapshot_settings(path).bind(|| insta::assert_yaml_snapshot!(rec.summary()));
    });
}

#[test]
fn err_fixtures_fail_with_a_located_diagnostic() {
    insta::glob!("../../../fixtures/{{id}}", "err/*", |path| {
        let text = render_err_fixture(&{{Type}}, path, &fixture_options(path));
        snapshot_settings(path).bind(|| insta::assert_snapshot!(text));
    });
}
"#;

const FIXTURE_README: &str = r"# `{{id}}` fixtures

`ok/` must read; `err/` must fail with a located diagnostic. Give every file's origin and
licence here; files of unclear origin stay out of the repository.

| file | what | from |
| --- | --- | --- |
| `ok/0001_example.{{ext}}` | placeholder example from the scaffold | constructed |
| `err/0001_text_in_number.{{ext}}` | placeholder error: text where a number belongs | constructed |
";

const FIXTURE_OK: &str =
    "# {{id}}\n0 S1 0.0 1.0 0.0\n0 S2 0.1 1.5 0.0\n1 S1 0.0 1.0 0.1\n1 S2 0.1 1.5 0.1\n";

const FIXTURE_ERR: &str = "# {{id}}\n0 S1 0.0 1.0 0.0\n0 S2 0.1 abc 0.0\n";
