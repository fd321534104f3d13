//! `kokkaku formats`: the registered readers, one line each (or YAML).

use kokkaku_model::Registry;
use serde::Serialize;

use crate::Outcome;
use crate::args::FormatsArgs;

#[derive(Serialize)]
struct FormatLine {
    id: &'static str,
    name: &'static str,
    extensions: Vec<&'static str>,
    orientations: bool,
    writer: bool,
    description: &'static str,
}

pub(crate) fn run(args: &FormatsArgs) -> miette::Result<Outcome> {
    let lines: Vec<FormatLine> = Registry::global()
        .iter()
        .map(|r| FormatLine {
            id: r.info().id,
            name: r.info().name,
            extensions: r.info().extensions.to_vec(),
            orientations: r.info().orientations,
            writer: r.has_writer(),
            description: r.info().description,
        })
        .collect();
    if args.yaml {
        print!("{}", crate::report::to_yaml(&lines)?);
        return Ok(Outcome::Success);
    }
    let id_width = lines.iter().map(|l| l.id.len()).max().unwrap_or(0);
    let ext_width = lines
        .iter()
        .map(|l| extensions(&l.extensions).len())
        .max()
        .unwrap_or(0);
    for l in &lines {
        println!(
            "{:id_width$}  {:ext_width$}  {}",
            l.id,
            extensions(&l.extensions),
            l.description
        );
    }
    Ok(Outcome::Success)
}

fn extensions(exts: &[&str]) -> String {
    exts.iter()
        .map(|e| format!(".{e}"))
        .collect::<Vec<_>>()
        .join(" ")
}
