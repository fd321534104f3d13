//! `kokkaku convert INPUT... (--out-dir DIR | -o FILE) [--to bvh|csv|yaml]`: one file, or a
//! whole collection through [`crate::bulk`].

use std::path::Path;

use kokkaku_model::ProbeError;

use crate::Outcome;
use crate::args::{ConvertArgs, OutputKind};
use crate::bulk::{BulkOptions, Converted, FileFailure};
use crate::input::LoadError;

/// Everything needed to convert one file's bytes; shared by all workers.
pub(crate) struct Converter {
    pub(crate) read: kokkaku_model::ReadOptions,
    pub(crate) format: Option<String>,
    pub(crate) label: kokkaku_engine::LabelOptions,
    pub(crate) to: OutputKind,
    /// Length unit of BVH output.
    pub(crate) bvh_unit: kokkaku_export::BvhUnit,
    /// Missing segments in BVH output: absent or virtual joints.
    pub(crate) bvh_missing: kokkaku_export::MissingParts,
}

impl Converter {
    /// Reads, labels and renders one input. Deterministic: the same bytes give the same output.
    pub(crate) fn convert(&self, bytes: &[u8], origin: &str) -> Result<Converted, FileFailure> {
        // Said plainly: the probe's "it starts with \"\"" leaves an archivist to work out that a
        // zero-byte file (a copy that never finished, a placeholder) holds nothing.
        if bytes.is_empty() && self.format.is_none() {
            return Err(FileFailure::Unclaimed(format!(
                "{origin}: the file is empty (0 bytes)"
            )));
        }
        let loaded =
            match crate::input::load_bytes(bytes, origin, self.format.as_deref(), &self.read) {
                Ok(l) => l,
                Err(LoadError::Probe(e @ ProbeError::Unrecognized { .. })) => {
                    return Err(FileFailure::Unclaimed(e.to_string()));
                }
                Err(e) => {
                    return Err(FileFailure::Failed {
                        dialect: None,
                        reason: e.to_string(),
                    });
                }
            };
        let dialect = loaded.reader.info().id;
        let fail = |reason: String| FileFailure::Failed {
            dialect: Some(dialect),
            reason: format!("{origin}: {reason}"),
        };
        let fitted = crate::export::fit(&loaded.recording, &self.label).map_err(fail)?;
        let mut report =
            crate::report::LabelReport::new(origin, dialect, &loaded.recording, &fitted.outcome);
        let bytes = match self.to {
            OutputKind::Yaml => {
                report.joints = fitted
                    .skeleton
                    .as_ref()
                    .ok()
                    .map(|s| crate::export::joint_lines(s, self.bvh_missing));
                if let Ok(s) = &fitted.skeleton {
                    report.warnings.extend(
                        s.warnings
                            .iter()
                            .cloned()
                            .chain(crate::export::virtual_warnings(s, self.bvh_missing))
                            .map(|w| format!("skeleton: {w}")),
                    );
                }
                crate::report::to_yaml(&report)
                    .map_err(|e| fail(e.to_string()))?
                    .into_bytes()
            }
            OutputKind::Bvh => {
                let (text, warnings) =
                    crate::export::bvh(&fitted, self.bvh_unit, self.bvh_missing).map_err(fail)?;
                report
                    .warnings
                    .extend(warnings.into_iter().map(|w| format!("skeleton: {w}")));
                text
            }
            OutputKind::Csv => crate::export::csv(&fitted).into_bytes(),
        };
        Ok(Converted {
            dialect,
            sensors: loaded.recording.sensors.len(),
            frames: loaded.recording.frame_count(),
            confidence: report.min_confidence,
            unlabelled: report.sensors.iter().filter(|s| s.part.is_none()).count(),
            warnings: report.warnings,
            bytes,
        })
    }
}

pub(crate) fn run(args: &ConvertArgs) -> miette::Result<Outcome> {
    let converter = Converter {
        read: crate::input::read_options(&args.read)?,
        format: args.read.format_id(),
        label: crate::labelling::options(&args.label, false)?,
        to: args.to,
        bvh_unit: crate::export::bvh_unit(args.bvh_units),
        bvh_missing: crate::export::bvh_missing(args.bvh_missing),
    };
    if let Some(output) = &args.output {
        return convert_single(args, &converter, output);
    }
    let Some(out_dir) = &args.out_dir else {
        return Err(miette::miette!(
            code = "kokkaku::usage",
            help = "`--out-dir DIR` for a collection, `-o FILE` for one file",
            "convert needs somewhere to write"
        ));
    };
    let opts = BulkOptions {
        out_dir,
        ext: args.to.ext(),
        jobs: args.jobs,
        force: args.force,
        glob: args.glob.as_deref(),
        quiet: args.quiet,
        verbose: args.verbose,
    };
    let summary = crate::bulk::run(&args.inputs, &opts, &|bytes, origin| {
        converter.convert(bytes, origin)
    })?;
    crate::bulk::report(&summary, out_dir, args.review);
    if summary.totals.failed > 0 {
        Ok(Outcome::SomeFailed)
    } else {
        Ok(Outcome::Success)
    }
}

fn convert_single(
    args: &ConvertArgs,
    converter: &Converter,
    output: &Path,
) -> miette::Result<Outcome> {
    let [input] = &args.inputs[..] else {
        return Err(miette::miette!(
            code = "kokkaku::usage",
            "-o FILE takes one input; use --out-dir for several"
        ));
    };
    if output.exists() && !args.force {
        return Err(miette::miette!(
            code = "kokkaku::convert::exists",
            help = "use --force to overwrite",
            "{}: the output exists",
            output.display()
        ));
    }
    let bytes = crate::input::read_bytes(input).map_err(miette::Report::new)?;
    let origin = crate::input::shown(input);
    match converter.convert(&bytes, &origin) {
        Ok(c) => {
            crate::input::write_atomically(output, &c.bytes).map_err(|e| {
                miette::miette!(
                    code = "kokkaku::convert::io",
                    "{}: cannot write: {e}",
                    output.display()
                )
            })?;
            Ok(Outcome::Success)
        }
        Err(FileFailure::Unclaimed(reason) | FileFailure::Failed { reason, .. }) => Err(
            miette::miette!(code = "kokkaku::convert::failed", "{reason}"),
        ),
    }
}
