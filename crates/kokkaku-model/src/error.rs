//! The errors of reading, probing and writing: diagnostics that name the file, the place
//! (line and column for text, byte offset for binary) and what was expected.

use std::fmt;

use miette::{Diagnostic, LabeledSpan, NamedSource, SourceCode, SourceSpan};

/// Where in a file an error is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Location {
    /// A text position, both 1-based, with the byte offset it came from.
    Line {
        /// 1-based line.
        line: usize,
        /// 1-based column, counted in characters.
        column: usize,
        /// 0-based byte offset.
        offset: usize,
    },
    /// A 0-based byte offset into a binary file.
    Byte(usize),
    /// The file as a whole (empty file, nothing recognisable).
    File,
}

impl Location {
    /// The text position of a byte offset in `text`.
    ///
    /// ```
    /// use kokkaku_model::Location;
    /// assert_eq!(
    ///     Location::in_text("ab\ncd", 4),
    ///     Location::Line { line: 2, column: 2, offset: 4 }
    /// );
    /// ```
    pub fn in_text(text: &str, offset: usize) -> Location {
        let offset = offset.min(text.len());
        let before = &text.as_bytes()[..offset];
        let line = before.split(|b| *b == b'\n').count();
        let line_start = before
            .iter()
            .rposition(|b| *b == b'\n')
            .map_or(0, |i| i + 1);
        let column = String::from_utf8_lossy(&before[line_start..])
            .chars()
            .count()
            + 1;
        Location::Line {
            line,
            column,
            offset,
        }
    }
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::Line { line, column, .. } => write!(f, "{line}:{column}"),
            Location::Byte(b) => write!(f, "byte {b}"),
            Location::File => Ok(()),
        }
    }
}

/// The kind of a read failure; part of the diagnostic code `kokkaku::format::<id>::<kind>`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReadErrorKind {
    /// The bytes do not follow the dialect's grammar.
    Syntax,
    /// The file ends before a record or block is complete.
    Truncated,
    /// The parts parse but disagree (a frame count that does not match the rows).
    Inconsistent,
    /// A valid feature this reader does not support.
    Unsupported,
    /// A declared size beyond the reader limits.
    Limit,
    /// Nothing to read.
    Empty,
}

impl ReadErrorKind {
    fn code(self) -> &'static str {
        match self {
            ReadErrorKind::Syntax => "syntax",
            ReadErrorKind::Truncated => "truncated",
            ReadErrorKind::Inconsistent => "inconsistent",
            ReadErrorKind::Unsupported => "unsupported",
            ReadErrorKind::Limit => "limit",
            ReadErrorKind::Empty => "empty",
        }
    }
}

/// A reader's failure: a diagnostic naming the file, where, and what was expected.
///
/// Its `Display` is one line, `file:line:column: message` (text) or `file: byte N: message`
/// (binary), fit for a batch log; through miette it renders with the offending line.
#[derive(Debug)]
pub struct ReadError {
    /// What went wrong, broadly.
    pub kind: ReadErrorKind,
    /// Reader id (`bva`).
    pub format: &'static str,
    /// The file as the user named it.
    pub origin: String,
    /// Where in the file.
    pub location: Location,
    /// What was expected and what was found, lower case, no trailing period.
    pub message: String,
    /// An optional hint for the user.
    pub help: Option<String>,
    /// The text around the fault, for rendering (text dialects only).
    source_text: Option<NamedSource<String>>,
    span: Option<SourceSpan>,
}

/// How much text after the fault a diagnostic keeps, so an error in a huge file stays small.
const SOURCE_TAIL: usize = 400;

impl ReadError {
    /// An error at a byte offset of a text file; line and column are computed from `text`.
    pub fn text(
        kind: ReadErrorKind,
        format: &'static str,
        origin: &str,
        text: &str,
        offset: usize,
        len: usize,
        message: impl Into<String>,
    ) -> Self {
        let offset = offset.min(text.len());
        let mut end = (offset + len.max(1) + SOURCE_TAIL).min(text.len());
        while !text.is_char_boundary(end) {
            end -= 1;
        }
        let mut span_len = len.min(end - offset);
        while !text.is_char_boundary(offset + span_len) {
            span_len -= 1;
        }
        ReadError {
            kind,
            format,
            origin: origin.to_owned(),
            location: Location::in_text(text, offset),
            message: message.into(),
            help: None,
            source_text: Some(NamedSource::new(origin, text[..end].to_owned())),
            span: Some(SourceSpan::new(offset.into(), span_len)),
        }
    }

    /// An error at a byte offset of a binary file.
    pub fn binary(
        kind: ReadErrorKind,
        format: &'static str,
        origin: &str,
        offset: usize,
        message: impl Into<String>,
    ) -> Self {
        ReadError {
            kind,
            format,
            origin: origin.to_owned(),
            location: Location::Byte(offset),
            message: message.into(),
            help: None,
            source_text: None,
            span: None,
        }
    }

    /// An error about the file as a whole.
    pub fn file(
        kind: ReadErrorKind,
        format: &'static str,
        origin: &str,
        message: impl Into<String>,
    ) -> Self {
        ReadError {
            kind,
            format,
            origin: origin.to_owned(),
            location: Location::File,
            message: message.into(),
            help: None,
            source_text: None,
            span: None,
        }
    }

    /// The same error with a hint.
    #[must_use]
    pub fn with_help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }

    /// The diagnostic code, `kokkaku::format::<id>::<kind>`.
    pub fn code_string(&self) -> String {
        format!("kokkaku::format::{}::{}", self.format, self.kind.code())
    }
}

impl fmt::Display for ReadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.location {
            Location::File => write!(f, "{}: {}", self.origin, self.message),
            Location::Line { .. } => {
                write!(f, "{}:{}: {}", self.origin, self.location, self.message)
            }
            Location::Byte(_) => write!(f, "{}: {}: {}", self.origin, self.location, self.message),
        }
    }
}

impl std::error::Error for ReadError {}

impl Diagnostic for ReadError {
    fn code<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        Some(Box::new(self.code_string()))
    }

    fn help<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        self.help
            .as_ref()
            .map(|h| Box::new(h) as Box<dyn fmt::Display>)
    }

    fn source_code(&self) -> Option<&dyn SourceCode> {
        self.source_text.as_ref().map(|s| s as &dyn SourceCode)
    }

    fn labels(&self) -> Option<Box<dyn Iterator<Item = LabeledSpan> + '_>> {
        let span = self.span?;
        let label = LabeledSpan::new_with_span(Some("here".to_owned()), span);
        Some(Box::new(std::iter::once(label)))
    }
}

/// Why no reader could be chosen for a file.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error, Diagnostic)]
pub enum ProbeError {
    /// No reader claimed the file.
    #[error("{origin}: no reader recognises this file (it starts with {head})")]
    #[diagnostic(
        code(kokkaku::probe::unrecognized),
        help("`kokkaku formats` lists the dialects; `--format ID` forces one")
    )]
    Unrecognized {
        /// The file.
        origin: String,
        /// Its first bytes, escaped.
        head: String,
    },
    /// Several readers claimed the file with the same confidence.
    #[error("{origin}: ambiguous dialect, equally likely: {}", candidates.join(", "))]
    #[diagnostic(code(kokkaku::probe::ambiguous), help("choose one with `--format ID`"))]
    Ambiguous {
        /// The file.
        origin: String,
        /// The tied reader ids, sorted.
        candidates: Vec<String>,
    },
    /// `--format` named a reader that does not exist.
    #[error("unknown format `{id}`")]
    #[diagnostic(
        code(kokkaku::probe::unknown_format),
        help("`kokkaku formats` lists the known ids")
    )]
    UnknownFormat {
        /// The id given.
        id: String,
    },
}

/// A writer's failure.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error, Diagnostic)]
pub enum WriteError {
    /// The dialect has no writer.
    #[error("the `{format}` dialect has no writer")]
    #[diagnostic(code(kokkaku::write::no_writer))]
    NoWriter {
        /// Reader id.
        format: &'static str,
    },
    /// The recording cannot be expressed in this dialect.
    #[error("cannot write as `{format}`: {what}")]
    #[diagnostic(code(kokkaku::write::unsupported))]
    Unsupported {
        /// Reader id.
        format: &'static str,
        /// What does not fit.
        what: String,
    },
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_error_names_file_line_and_column() {
        let text = "Segment: a\nFrames: x\n";
        let e = ReadError::text(
            ReadErrorKind::Syntax,
            "bva",
            "a.bva",
            text,
            19,
            1,
            "expected a frame count",
        );
        assert_eq!(e.to_string(), "a.bva:2:9: expected a frame count");
        assert_eq!(e.code_string(), "kokkaku::format::bva::syntax");
    }

    #[test]
    fn binary_error_names_the_offset() {
        let e = ReadError::binary(
            ReadErrorKind::Truncated,
            "x",
            "f.bin",
            37,
            "expected 12 more bytes",
        );
        assert_eq!(e.to_string(), "f.bin: byte 37: expected 12 more bytes");
    }

    #[test]
    fn text_error_span_stays_on_char_boundaries() {
        let text = "ééé\nabc";
        let e = ReadError::text(ReadErrorKind::Syntax, "x", "f", text, 2, 1, "m");
        assert!(e.span.is_some());
        assert_eq!(
            e.location,
            Location::Line {
                line: 1,
                column: 2,
                offset: 2
            }
        );
    }
}
