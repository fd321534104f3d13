//! `kokkaku label FILE`: detect, read, label, and write the YAML report.

use crate::Outcome;
use crate::args::LabelCommandArgs;

pub(crate) fn run(args: &LabelCommandArgs) -> miette::Result<Outcome> {
    let loaded = crate::input::load(&args.file, &args.read)?;
    let opts = crate::labelling::options(&args.label, args.trace)?;
    let outcome = kokkaku_engine::label(&loaded.recording, &opts).map_err(|e| {
        miette::miette!(
            code = "kokkaku::engine",
            "{}: cannot label: {e}",
            args.file.display()
        )
    })?;
    let report = crate::report::LabelReport::new(
        &crate::input::shown(&args.file),
        loaded.reader.info().id,
        &loaded.recording,
        &outcome,
    );
    crate::input::emit(&crate::report::to_yaml(&report)?, args.output.as_deref())?;
    Ok(Outcome::Success)
}
