//! The command line, as `shared/spec/cli.md` fixes it.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

/// kokkaku (骨格, "skeleton"): rescue legacy motion-capture takes — read every tracker
/// dialect, label each sensor with its body part, write modern formats.
#[derive(Debug, Parser)]
#[command(name = "kokkaku", version, about, long_about = None)]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Command,
}

#[derive(Debug, Subcommand)]
pub(crate) enum Command {
    /// List the dialects this build reads.
    Formats(FormatsArgs),
    /// Show what a reader finds in a file: sensors, frames, rate, units, dropouts.
    Inspect(InspectArgs),
    /// Label every sensor of a take with its body part; print the YAML report.
    Label(LabelCommandArgs),
    /// Convert takes (files or whole folders) to BVH, labelled CSV or the YAML report.
    Convert(ConvertArgs),
    /// Draw the labelled skeleton (front and top views) as SVG; `--steps` for the labelling
    /// graph after each step.
    Render(RenderArgs),
}

#[derive(Debug, Args)]
pub(crate) struct FormatsArgs {
    /// Print as YAML.
    #[arg(long)]
    pub(crate) yaml: bool,
}

/// How to read an input file.
#[derive(Debug, Args, Clone)]
pub(crate) struct ReadArgs {
    /// Use this reader instead of detecting the dialect (`kokkaku formats` lists the ids).
    #[arg(long, value_name = "ID")]
    pub(crate) format: Option<String>,
    /// Fail on any deviation instead of repairing historical quirks.
    #[arg(long)]
    pub(crate) strict: bool,
    /// A dialect-specific reader setting, `KEY=VALUE` (each reader's README lists its keys).
    #[arg(long = "reader-opt", value_name = "KEY=VALUE")]
    pub(crate) reader_opts: Vec<String>,
    /// A YAML description of a delimited table's layout (columns, units, axes, delimiter);
    /// implies `--format table` (see `formats/table/README.md`).
    #[arg(long, value_name = "FILE.yaml")]
    pub(crate) dialect: Option<PathBuf>,
}

impl ReadArgs {
    /// The reader to use without sniffing: `--format`, or `table` when `--dialect` is given.
    pub(crate) fn format_id(&self) -> Option<String> {
        self.format
            .clone()
            .or_else(|| self.dialect.as_ref().map(|_| "table".to_owned()))
    }
}

#[derive(Debug, Args)]
pub(crate) struct InspectArgs {
    /// The file to inspect.
    pub(crate) file: PathBuf,
    #[command(flatten)]
    pub(crate) read: ReadArgs,
    /// Print as YAML.
    #[arg(long)]
    pub(crate) yaml: bool,
}

/// The labelling method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum MethodArg {
    /// Joint fits, plan search, hinge sense: right where the paper breaks (default).
    Robust,
    /// The paper's nine steps exactly.
    Paper,
}

/// The handedness of the file's frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum HandednessArg {
    /// Right-handed (every dialect we know).
    Right,
    /// Written by software that mirrored an axis.
    Left,
}

/// How to label a take (shared by `label` and `convert`).
#[derive(Debug, Args, Clone)]
pub(crate) struct LabelArgs {
    /// Labelling method.
    #[arg(long, value_enum, default_value = "robust")]
    pub(crate) method: MethodArg,
    /// Up axis: `auto` (the data decide, the file's declared frame as prior) or one of
    /// x, -x, y, -y, z, -z (axes of the canonical frame the reader produced).
    #[arg(long, default_value = "auto", allow_hyphen_values = true)]
    pub(crate) up: String,
    /// Handedness of the file's frame (default: what the reader declares, right).
    #[arg(long, value_enum)]
    pub(crate) handedness: Option<HandednessArg>,
    /// Use only this frame range, `A..B` (e.g. `0..100`).
    #[arg(long, value_name = "A..B")]
    pub(crate) frames: Option<String>,
}

#[derive(Debug, Args)]
pub(crate) struct LabelCommandArgs {
    /// The take to label.
    pub(crate) file: PathBuf,
    #[command(flatten)]
    pub(crate) read: ReadArgs,
    #[command(flatten)]
    pub(crate) label: LabelArgs,
    /// Add the graph after each labelling step to the report.
    #[arg(long)]
    pub(crate) trace: bool,
    /// Write the report here (atomically) instead of stdout.
    #[arg(short = 'o', long = "output", value_name = "REPORT.yaml")]
    pub(crate) output: Option<PathBuf>,
}

/// What `convert` writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum OutputKind {
    /// The labelled skeleton as BVH.
    Bvh,
    /// Long-format labelled CSV in the canonical frame.
    Csv,
    /// The label report, as `kokkaku label` writes it.
    Yaml,
}

impl OutputKind {
    /// The file ending (and the name in summaries).
    pub(crate) fn ext(self) -> &'static str {
        match self {
            OutputKind::Bvh => "bvh",
            OutputKind::Csv => "csv",
            OutputKind::Yaml => "yaml",
        }
    }
}

/// Length unit of BVH offsets and positions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum BvhUnits {
    /// Centimetres (default).
    Cm,
    /// Metres.
    M,
    /// Inches.
    In,
}

/// What a BVH makes of a segment without a sensor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum BvhMissing {
    /// Absent: the child part hangs off the parent by one joint (default).
    Absent,
    /// A virtual joint named by the missing part, swinging from the parent's end to the
    /// child's joint (6-DOF takes; positions-only takes keep missing parts absent).
    Virtual,
}

#[derive(Debug, Args)]
#[allow(
    clippy::struct_excessive_bools,
    reason = "each bool is an independent command-line flag"
)]
pub(crate) struct ConvertArgs {
    /// Files or folders (walked recursively; outputs mirror the tree below a folder).
    #[arg(required = true)]
    pub(crate) inputs: Vec<PathBuf>,
    /// Output folder; the summary `kokkaku-summary.yaml` is written there.
    #[arg(long, value_name = "DIR", conflicts_with = "output")]
    pub(crate) out_dir: Option<PathBuf>,
    /// Output file, for a single input file instead of `--out-dir`.
    #[arg(short = 'o', long = "output", value_name = "FILE")]
    pub(crate) output: Option<PathBuf>,
    /// What to write.
    #[arg(long, value_enum, default_value = "bvh")]
    pub(crate) to: OutputKind,
    /// Length unit of BVH output.
    #[arg(long, value_enum, default_value = "cm")]
    pub(crate) bvh_units: BvhUnits,
    /// Missing segments in BVH output: absent (the parent links to the next present part) or
    /// a virtual joint for each.
    #[arg(long, value_enum, default_value = "absent")]
    pub(crate) bvh_missing: BvhMissing,
    /// Worker threads (default: all cores).
    #[arg(long, value_name = "N")]
    pub(crate) jobs: Option<usize>,
    /// Overwrite existing outputs (without it, an existing output is skipped and said so).
    #[arg(long)]
    pub(crate) force: bool,
    /// Only files whose path below the folder given matches this glob (e.g. `**/*.bva`).
    #[arg(long, value_name = "PATTERN")]
    pub(crate) glob: Option<String>,
    /// List the takes whose labelling is ambiguous (low confidence) at the end.
    #[arg(long)]
    pub(crate) review: bool,
    /// Print nothing but failures and the closing summary.
    #[arg(long, short = 'q', conflicts_with = "verbose")]
    pub(crate) quiet: bool,
    /// A line per file even on a terminal.
    #[arg(long, short = 'v')]
    pub(crate) verbose: bool,
    #[command(flatten)]
    pub(crate) read: ReadArgs,
    #[command(flatten)]
    pub(crate) label: LabelArgs,
}

#[derive(Debug, Args)]
pub(crate) struct RenderArgs {
    /// The take to draw.
    pub(crate) file: PathBuf,
    /// The picture to write (SVG).
    #[arg(short = 'o', long = "output", value_name = "PICTURE.svg")]
    pub(crate) output: PathBuf,
    /// The frame to draw (default: the first upright frame).
    #[arg(long, value_name = "N")]
    pub(crate) frame: Option<usize>,
    /// Also write one picture per labelling step into this folder.
    #[arg(long, value_name = "DIR")]
    pub(crate) steps: Option<PathBuf>,
    #[command(flatten)]
    pub(crate) read: ReadArgs,
    #[command(flatten)]
    pub(crate) label: LabelArgs,
}
