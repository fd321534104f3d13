//! `kokkaku render FILE -o PICTURE.svg [--frame N] [--steps DIR]`: the labelled skeleton as
//! a picture, and on request the labelling graph after each step. Written atomically.

use crate::Outcome;
use crate::args::RenderArgs;

pub(crate) fn run(args: &RenderArgs) -> miette::Result<Outcome> {
    let loaded = crate::input::load(&args.file, &args.read)?;
    let opts = crate::labelling::options(&args.label, args.steps.is_some())?;
    let fitted = crate::export::fit(&loaded.recording, &opts)
        .map_err(|e| miette::miette!(code = "kokkaku::engine", "{}: {e}", args.file.display()))?;
    let frames = fitted.recording.frame_count();
    if let Some(f) = args.frame
        && f >= frames
    {
        return Err(miette::miette!(
            code = "kokkaku::usage",
            "--frame {f}: the take has {frames} frames (0..{frames})"
        ));
    }
    let title = format!("kokkaku · {}", args.file.display());
    let write = |path: &std::path::Path, text: &str| {
        crate::input::write_atomically(path, text.as_bytes()).map_err(|e| {
            miette::miette!(
                code = "kokkaku::io",
                "{}: cannot write: {e}",
                path.display()
            )
        })
    };
    write(
        &args.output,
        &crate::export::picture(&fitted, args.frame, &title),
    )?;
    if let Some(dir) = &args.steps {
        for (stem, svg) in crate::export::step_pictures(&fitted, args.frame) {
            write(&dir.join(format!("{stem}.svg")), &svg)?;
        }
    }
    Ok(Outcome::Success)
}
