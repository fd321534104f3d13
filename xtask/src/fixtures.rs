//! `cargo xtask fixtures`: writes the synthetic performer's takes (issue 3) and the CMU
//! real-motion takes through every dialect that has a writer, each with its truth file.
//!
//! - `cargo xtask fixtures` regenerates `fixtures/scenes/<format-id>/<stem>.<ext>` and
//!   `<stem>.truth.yaml` from [`kokkaku_synth::catalogue`], plus `fixtures/scenes/README.md`,
//!   and removes stale files there. Every fixture goes into the primary dialect (`bva`); the
//!   ones marked `everywhere` (the paper's shuffled 11/13/15-sensor shapes) into every
//!   dialect with a writer, to keep the repository small.
//! - `--check` regenerates in memory and fails if any committed file differs, is missing, or
//!   is a stale extra; the test at the bottom runs it in CI.
//! - `--full` writes the long takes of [`kokkaku_synth::full_catalogue`] to `scratch/full/`
//!   (gitignored), for benchmarks.
//!
//! Every written take is read back through its own reader, so a writer/reader mismatch
//! fails here rather than in a snapshot.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use kokkaku_model::{FormatReader, LengthUnit, ReadOptions, WriteError, WriteOptions};
use kokkaku_synth::{FixtureKind, FixtureSpec, PRIMARY_DIALECT, axes_token, generate_fixture};

/// Where the committed scenes live, relative to the project root.
const SCENES: &str = "fixtures/scenes";
/// Where the CMU source clips live, relative to the project root.
const SOURCES: &str = "fixtures/sources";
/// Where `--full` writes, relative to the project root.
const FULL: &str = "scratch/full";

/// Runs the task: regenerate, check, or write the full-length takes.
pub(crate) fn run(full: bool, check: bool) -> anyhow::Result<()> {
    let root = crate::project_root();
    if full {
        let files = render(&root, &kokkaku_synth::full_catalogue(), false)?;
        let dir = root.join(FULL);
        write_all(&dir, &files)?;
        report(&files, &dir);
        return Ok(());
    }
    let files = render(&root, &kokkaku_synth::catalogue(), true)?;
    let dir = root.join(SCENES);
    if check {
        let problems = compare(&dir, &files)?;
        if !problems.is_empty() {
            bail!(
                "fixtures/scenes is out of date (run `cargo xtask fixtures`):\n  {}",
                problems.join("\n  ")
            );
        }
        println!("fixtures/scenes: {} files up to date", files.len());
        return Ok(());
    }
    for stale in compare(&dir, &files)?
        .iter()
        .filter_map(|p| p.strip_prefix("stale: "))
    {
        std::fs::remove_file(dir.join(stale)).with_context(|| format!("removing {stale}"))?;
    }
    write_all(&dir, &files)?;
    report(&files, &dir);
    Ok(())
}

/// The readers that can write, in id order.
fn writers() -> Vec<&'static dyn FormatReader> {
    kokkaku_formats::registry()
        .iter()
        .filter(|r| r.has_writer())
        .collect()
}

/// Every file of a fixture set, by path relative to its folder, with its bytes.
fn render(
    root: &Path,
    specs: &[FixtureSpec],
    with_readme: bool,
) -> anyhow::Result<BTreeMap<String, Vec<u8>>> {
    let writers = writers();
    if writers.is_empty() {
        bail!("no reader with a writer is linked into xtask");
    }
    let sources = root.join(SOURCES);
    let mut files = BTreeMap::new();
    let mut rows = Vec::new();
    for spec in specs {
        let take = generate_fixture(spec, &sources).map_err(anyhow::Error::msg)?;
        let mut dialects = Vec::new();
        for reader in &writers {
            let info = reader.info();
            if !(spec.everywhere || info.id == PRIMARY_DIALECT) {
                continue;
            }
            // A writer that cannot express the fixture's frame or unit (a device protocol that
            // knows only inches) gets the take in its own convention, named accordingly; the
            // primary dialect must take every variant.
            let (written, bytes) = match write_one(*reader, spec, &take) {
                Ok(bytes) => (spec.clone(), bytes),
                Err(WriteError::Unsupported { .. })
                    if info.id != PRIMARY_DIALECT
                        && (spec.unit.is_some() || spec.axes.is_some()) =>
                {
                    let own = spec.in_dialect_convention();
                    let bytes = write_one(*reader, &own, &take)
                        .with_context(|| format!("writing {}/{}", info.id, own.stem))?;
                    (own, bytes)
                }
                Err(e) => {
                    return Err(e).with_context(|| format!("writing {}/{}", info.id, spec.stem));
                }
            };
            let ext = info.extensions.first().copied().unwrap_or("txt");
            let name = format!("{}/{}.{ext}", info.id, written.stem);
            let back = reader
                .read(&bytes, &name, &ReadOptions::default())
                .map_err(|e| anyhow::anyhow!("{name} does not read back: {e}"))?;
            if back.sensors.len() != take.recording.sensors.len()
                || back.frame_count() != take.recording.frame_count()
            {
                bail!("{name} reads back with a different shape");
            }
            let mut truth = take.truth.clone();
            // Names as this dialect's reader gives them (a device protocol may only number
            // its stations).
            for (t, s) in truth.sensors.iter_mut().zip(&back.sensors) {
                t.name.clone_from(&s.name);
            }
            truth.info.insert("format".into(), info.id.into());
            truth.info.insert(
                "written_unit".into(),
                written
                    .unit
                    .map_or_else(|| "dialect default".into(), LengthUnit::short_name),
            );
            truth.info.insert(
                "written_axes".into(),
                written.axes.map_or_else(
                    || "dialect default".into(),
                    |a| format!("{} ({a})", axes_token(a)),
                ),
            );
            files.insert(name, bytes);
            files.insert(
                format!("{}/{}.truth.yaml", info.id, written.stem),
                truth.to_yaml().into_bytes(),
            );
            dialects.push(info.id);
        }
        rows.push(readme_row(spec, &take, &dialects));
    }
    if with_readme {
        files.insert("README.md".into(), readme(&rows).into_bytes());
    }
    Ok(files)
}

/// One take in one dialect, in the fixture's unit and axes.
fn write_one(
    reader: &dyn FormatReader,
    spec: &FixtureSpec,
    take: &kokkaku_synth::Take,
) -> Result<Vec<u8>, WriteError> {
    let opts = WriteOptions {
        unit: spec.unit,
        axes: spec.axes,
        ..WriteOptions::default()
    };
    reader.write(&take.recording, &opts)
}

fn readme_row(spec: &FixtureSpec, take: &kokkaku_synth::Take, dialects: &[&str]) -> String {
    let (what, height, seed) = match &spec.kind {
        FixtureKind::Synthetic(t) => (
            t.motion.slug().to_owned(),
            format!("{:.2} m", t.height_m),
            t.seed,
        ),
        FixtureKind::Cmu(c) => (format!("CMU {}", c.clip), "real".to_owned(), c.seed),
    };
    let rate = take.recording.frame_rate.unwrap_or(0.0);
    let written = format!(
        "{} {}",
        spec.axes.map_or_else(|| "default".into(), axes_token),
        spec.unit
            .map_or_else(|| "default".into(), LengthUnit::short_name)
    );
    format!(
        "| `{}` | {what} | {} | {} @ {rate} Hz | {height} | {seed} | {written} | {} |",
        spec.stem,
        take.recording.sensors.len(),
        take.recording.frame_count(),
        dialects.join(", ")
    )
}

/// The head of `fixtures/scenes/README.md`; the table of takes follows.
const README_HEAD: &str = r"# Scenes: generated takes with known truth

Generated by `cargo xtask fixtures`: do not edit. `cargo xtask fixtures --check` (also a
test of `xtask`) fails when these files differ from a fresh generation.

The generator is `kokkaku-synth`: a kinematic performer (segment lengths from
anthropometric proportions of its height) doing scripted joint-angle motions, with 6-DOF
sensors strapped part-way along its segments, off the bone axis, in random mounting
rotations; or, for `cmu-*`, virtual sensors on the bones of the CMU clips in
`../sources/cmu/` (see its README for the attribution). Each take is a pure function of
the seed in the table below.

`<format-id>/<stem>.<ext>` is the take in that dialect. `<stem>.truth.yaml` beside it is
the right answer: every sensor's part; its segment's joints in the sensor's own frame; the
joint centres for a subsample of frames (metres, rounded to 0.1 mm, in the generator's
canonical frame: right-handed, y up, origin at the transmitter); the floor height; and the
artefact bursts. `info.written_axes` and `info.written_unit` say how the file was written.
Read a truth file with `kokkaku_synth::read_truth`.

Every fixture is in `bva`; the three paper-shaped takes (15, 13 and 11 sensors, shuffled,
missing limb segments) are in every dialect that has a writer, in the fixture's frame and
unit where the writer can express them and in the dialect's own otherwise (the name then
drops the frame and unit). Sensor names in a truth file are the names that dialect's reader
gives. A reader crate that gains a writer joins automatically: run `cargo xtask fixtures`
and accept the new `scene@…` snapshots of `kokkaku-formats`.

## What a name says

    <motion>_n<sensors>[_shuffled][_anonymous][_no-<part>...][_facing-away]
            [_<artefact>...][_<rate>hz][_<axes>][_<unit>]

- motion: `bon-odori`, `kata`, `walk-back-forth`, `walk-circle`, `turn-in-place`, `idle`,
  `lie-down`, `arms-behind`, or `cmu-<clip>` (real motion);
- `n15`, `n13`, `n11`: the sensor count; `no-<part>` names each missing segment;
- `shuffled`: the sensor order is not the body plan's; `anonymous`: channel-style names with
  gaps (`ch03`), otherwise `S1..Sn` in file order (never the part);
- `facing-away`: the performer starts facing away from the transmitter (otherwise towards
  it);
- artefacts: `noise-<mm>mm` (position noise), `angle-noise-<deg>deg`, `zero-records`
  (dropout bursts of zero position and orientation), `frozen` (repeated samples), `flips`
  (hemisphere flips: positions negated about the transmitter), `drift-<cm>cm` (field
  distortion: the error at 1 m from the transmitter, growing with range squared). Every
  artefact sample stays marked valid, as a reader cannot tell them;
- the rate, when outside 30-120 Hz;
- the axes the file is written in: `z-down` (the trackers' native x forward, y right, z
  down), `z-up`, `y-up`; the unit: `in`, `cm`, `m`. Without them: the dialect's own.

## The takes

| stem | motion | sensors | frames | height | seed | written in | dialects |
| --- | --- | --- | --- | --- | --- | --- | --- |
";

fn readme(rows: &[String]) -> String {
    let mut s = String::from(README_HEAD);
    for r in rows {
        let _ = writeln!(s, "{r}");
    }
    s
}

/// Differences between the files on disk under `dir` and `files`: `missing: …`,
/// `differs: …`, `stale: …` (on disk, not generated), sorted.
fn compare(dir: &Path, files: &BTreeMap<String, Vec<u8>>) -> anyhow::Result<Vec<String>> {
    let mut problems = Vec::new();
    for (name, bytes) in files {
        match std::fs::read(dir.join(name)) {
            Ok(disk) if disk == *bytes => {}
            Ok(_) => problems.push(format!("differs: {name}")),
            Err(_) => problems.push(format!("missing: {name}")),
        }
    }
    for name in list(dir)? {
        if !files.contains_key(&name) && name != ".gitattributes" {
            problems.push(format!("stale: {name}"));
        }
    }
    problems.sort();
    Ok(problems)
}

/// Every file under `dir`, as `/`-separated paths relative to it.
fn list(dir: &Path) -> anyhow::Result<Vec<String>> {
    let mut out = Vec::new();
    let mut stack: Vec<PathBuf> = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries {
            let path = e?.path();
            if path.is_dir() {
                stack.push(path);
            } else if let Ok(rel) = path.strip_prefix(dir) {
                let parts: Vec<String> = rel
                    .components()
                    .map(|c| c.as_os_str().to_string_lossy().into_owned())
                    .collect();
                out.push(parts.join("/"));
            }
        }
    }
    out.sort();
    Ok(out)
}

fn write_all(dir: &Path, files: &BTreeMap<String, Vec<u8>>) -> anyhow::Result<()> {
    for (name, bytes) in files {
        let path = dir.join(name);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent)
                .with_context(|| format!("creating {}", parent.display()))?;
        }
        if std::fs::read(&path).ok().as_deref() != Some(bytes.as_slice()) {
            std::fs::write(&path, bytes).with_context(|| format!("writing {}", path.display()))?;
        }
    }
    Ok(())
}

fn report(files: &BTreeMap<String, Vec<u8>>, dir: &Path) {
    let mut total = 0;
    for (name, bytes) in files {
        total += bytes.len();
        println!("{:>10}  {name}", bytes.len());
    }
    println!(
        "{total:>10}  total, {} files in {}",
        files.len(),
        dir.display()
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn committed_fixtures_regenerate_byte_for_byte() {
        let root = crate::project_root();
        let files = render(&root, &kokkaku_synth::catalogue(), true).unwrap();
        let problems = compare(&root.join(SCENES), &files).unwrap();
        assert!(
            problems.is_empty(),
            "fixtures/scenes is out of date, run `cargo xtask fixtures`:\n{}",
            problems.join("\n")
        );
    }

    #[test]
    fn every_fixture_is_in_the_primary_dialect_and_the_core_ones_everywhere() {
        let root = crate::project_root();
        let files = render(&root, &kokkaku_synth::catalogue(), false).unwrap();
        for spec in kokkaku_synth::catalogue() {
            for reader in writers() {
                let info = reader.info();
                let ext = info.extensions.first().copied().unwrap_or("txt");
                let path = |stem: &str| format!("{}/{stem}.{ext}", info.id);
                let present = files.contains_key(&path(&spec.stem))
                    || (info.id != PRIMARY_DIALECT
                        && files.contains_key(&path(&spec.in_dialect_convention().stem)));
                let expected = spec.everywhere || info.id == PRIMARY_DIALECT;
                assert_eq!(present, expected, "{} {}", info.id, spec.stem);
            }
        }
        let takes = files.keys().filter(|k| !k.ends_with(".truth.yaml")).count();
        assert_eq!(takes * 2, files.len(), "every take has its truth file");
    }
    #[test]
    fn takes_in_the_dialect_convention_read_back_as_generated() {
        // The truth is in the generator's frame; a take written in its dialect's own
        // convention must read back into that same frame, or the truth would not apply.
        let root = crate::project_root();
        for spec in kokkaku_synth::catalogue() {
            let take = generate_fixture(&spec, &root.join(SOURCES)).unwrap();
            let own = spec.in_dialect_convention();
            for reader in writers() {
                if !(spec.everywhere || reader.info().id == PRIMARY_DIALECT) {
                    continue;
                }
                let bytes = write_one(reader, &own, &take).unwrap();
                let back = reader
                    .read(&bytes, &own.stem, &ReadOptions::default())
                    .unwrap();
                let id = reader.info().id;
                for (a, b) in take.recording.sensors.iter().zip(&back.sensors) {
                    for (f, (pa, pb)) in a.positions.iter().zip(&b.positions).enumerate() {
                        let d = (*pa - *pb).length();
                        assert!(
                            d < 5e-3,
                            "{id} {} sensor {} frame {f}: {pa} read back as {pb}",
                            own.stem,
                            a.name
                        );
                    }
                    if let (Some(oa), Some(ob)) = (&a.orientations, &b.orientations) {
                        for (f, (qa, qb)) in oa.iter().zip(ob).enumerate() {
                            let dot = qa.dot(*qb).abs();
                            assert!(dot > 0.9999, "{id} {} {} frame {f}", own.stem, a.name);
                        }
                    }
                }
            }
        }
    }
    #[test]
    fn compare_finds_missing_differing_and_stale_files() {
        let dir = std::env::temp_dir().join(format!("kokkaku-fixtures-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let files: BTreeMap<String, Vec<u8>> = [
            ("a/same.txt".to_owned(), b"same".to_vec()),
            ("a/changed.txt".to_owned(), b"new".to_vec()),
            ("b/missing.txt".to_owned(), b"x".to_vec()),
        ]
        .into();
        write_all(&dir, &files).unwrap();
        std::fs::remove_file(dir.join("b/missing.txt")).unwrap();
        std::fs::write(dir.join("a/changed.txt"), b"old").unwrap();
        std::fs::write(dir.join("a/extra.txt"), b"stale").unwrap();
        std::fs::write(dir.join(".gitattributes"), b"* -text").unwrap();
        let problems = compare(&dir, &files).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
        assert_eq!(
            problems,
            [
                "differs: a/changed.txt",
                "missing: b/missing.txt",
                "stale: a/extra.txt"
            ]
        );
    }
}
