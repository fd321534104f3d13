//! `kokkaku inspect FILE`: what the reader found — dialect, sensors, frames, rate, units, up
//! axis, dropouts.

use serde::Serialize;

use kokkaku_model::RecordingSummary;

use crate::Outcome;
use crate::args::InspectArgs;

#[derive(Serialize)]
struct Inspection<'a> {
    source: String,
    format: &'static str,
    #[serde(flatten)]
    summary: &'a RecordingSummary,
}

pub(crate) fn run(args: &InspectArgs) -> miette::Result<Outcome> {
    let loaded = crate::input::load(&args.file, &args.read)?;
    let summary = loaded.recording.summary();
    let inspection = Inspection {
        source: crate::input::shown(&args.file),
        format: loaded.reader.info().id,
        summary: &summary,
    };
    if args.yaml {
        print!("{}", crate::report::to_yaml(&inspection)?);
    } else {
        print!("{}", human(&inspection));
    }
    Ok(Outcome::Success)
}

fn human(i: &Inspection<'_>) -> String {
    use std::fmt::Write as _;
    let s = i.summary;
    let mut out = String::new();
    let rate = s
        .frame_rate_hz
        .map_or_else(|| "unknown rate".to_owned(), |r| format!("{r} Hz"));
    let _ = writeln!(out, "{}: {}", i.source, i.format);
    let _ = writeln!(
        out,
        "  {} sensors × {} frames at {rate}, {}",
        s.sensor_count,
        s.frames,
        if s.orientations {
            "position and orientation"
        } else {
            "positions only"
        }
    );
    let _ = writeln!(
        out,
        "  units {} ({}), axes {}, up {} in the file",
        s.unit, s.frame_source, s.axes, s.up
    );
    let name_width = s
        .sensors
        .iter()
        .map(|x| x.name.chars().count())
        .max()
        .unwrap_or(0);
    for sensor in &s.sensors {
        let _ = writeln!(
            out,
            "  {:>3}  {:name_width$}  {} dropouts",
            sensor.index, sensor.name, sensor.dropouts
        );
    }
    for note in &s.notes {
        let _ = writeln!(out, "  note: {note}");
    }
    out
}
