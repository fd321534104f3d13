//! From the command line's labelling options to the engine's.

use kokkaku_engine::{Handedness, LabelOptions, Method, UpChoice};

use crate::args::{HandednessArg, LabelArgs, MethodArg};

/// The engine options for these arguments.
pub(crate) fn options(args: &LabelArgs, trace: bool) -> miette::Result<LabelOptions> {
    let up = match args.up.trim() {
        "auto" => UpChoice::Auto,
        axis => UpChoice::Axis(
            axis.parse()
                .map_err(|e| miette::miette!(code = "kokkaku::usage", "--up: {e}"))?,
        ),
    };
    let frames = args.frames.as_deref().map(parse_range).transpose()?;
    Ok(LabelOptions {
        method: match args.method {
            MethodArg::Robust => Method::Robust,
            MethodArg::Paper => Method::Paper,
        },
        up,
        handedness: match args.handedness {
            Some(HandednessArg::Left) => Handedness::Left,
            Some(HandednessArg::Right) | None => Handedness::Right,
        },
        frames,
        trace,
    })
}

/// `A..B` (either end may be left out: `..100`, `200..`).
fn parse_range(text: &str) -> miette::Result<std::ops::Range<usize>> {
    let bad = || {
        miette::miette!(
            code = "kokkaku::usage",
            "--frames `{text}`: expected A..B, e.g. 0..100"
        )
    };
    let (a, b) = text.split_once("..").ok_or_else(bad)?;
    let start = if a.trim().is_empty() {
        0
    } else {
        a.trim().parse().map_err(|_| bad())?
    };
    let end = if b.trim().is_empty() {
        usize::MAX
    } else {
        b.trim().parse().map_err(|_| bad())?
    };
    if end <= start {
        return Err(bad());
    }
    Ok(start..end)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges() {
        assert_eq!(parse_range("0..100").unwrap(), 0..100);
        assert_eq!(parse_range("..5").unwrap(), 0..5);
        assert_eq!(parse_range("7..").unwrap(), 7..usize::MAX);
        assert!(parse_range("5..5").is_err());
        assert!(parse_range("a..b").is_err());
        assert!(parse_range("12").is_err());
    }
}
