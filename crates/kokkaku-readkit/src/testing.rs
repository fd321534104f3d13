//! The test kit of the reader crates (feature `testing`, for dev-dependencies only): fixture
//! snapshots, the robustness properties and random takes, so that every crate's
//! `tests/fixtures.rs` and `tests/robustness.rs` is just the calls.
//!
//! A fixture lives at `fixtures/<id>/{ok,err}/<name>`; its reader options come from its name
//! ([`fixture_options`]). The `insta::glob!` call stays in each test file (its path is relative
//! to the file), and so do the `assert_*snapshot!` calls (the snapshot records the file that
//! asserts it); this kit gives what they assert and the [`snapshot_settings`] they run under.
//!
//! ```text
//! insta::glob!("../../../fixtures/bva", "ok/*", |path| {
//!     let rec = read_ok_fixture(&BvaReader, path, &fixture_options(path));
//!     snapshot_settings(path).bind(|| insta::assert_yaml_snapshot!(rec.summary()));
//! });
//! ```

#![allow(
    clippy::missing_panics_doc,
    reason = "the kit's functions are assertions: a panic is how a test fails"
)]

use std::path::{Path, PathBuf};

use glam::{DQuat, DVec3};
use kokkaku_model::{FormatReader, ReadError, ReadOptions, Recording, Sensor, SourceFrame};
use proptest::prelude::*;
use proptest::sample::Index;

use crate::contract::{HeapBound, check_contract};

/// Lets glibc keep the memory a program frees, as `kokkaku convert` does before bulk work
/// (`keep_freed_memory` in kokkaku-cli's `bulk` module), for the readers' benches and
/// measuring examples: their second measurement is the reader's own cost.
///
/// Otherwise glibc hands a read's freed arrays back to the kernel (those above its mmap
/// threshold at once, the heap's free top above its trim threshold), and the next read
/// faults its output in afresh, which is the kernel clearing pages, not the reader. Freeing
/// one untouched block mapped above the threshold raises the threshold to the block's size,
/// up to 32 MiB, and the trim threshold to twice that (mallopt(3), "dynamic mmap
/// threshold"); no page is touched. It changes the allocator for the rest of the process,
/// so a bench measures fresh memory first and calls this before its kept-memory
/// measurement. Other allocators simply allocate and free one block.
pub fn keep_freed_memory() {
    let block: Vec<u8> = Vec::with_capacity(31 << 20);
    drop(std::hint::black_box(block));
}

/// A fixture's file name.
fn file_name(path: &Path) -> String {
    path.file_name()
        .unwrap_or_default()
        .to_string_lossy()
        .into_owned()
}

/// The origin a fixture is read under, as diagnostics show it: `fixtures/<id>/<name>`, where
/// `<id>` is the folder above `ok/` or `err/`.
///
/// ```
/// use kokkaku_readkit::testing::fixture_origin;
///
/// let p = std::path::Path::new("/w/fixtures/bva/err/0001_x.bva");
/// assert_eq!(fixture_origin(p), "fixtures/bva/0001_x.bva");
/// ```
pub fn fixture_origin(path: &Path) -> String {
    let id = path
        .parent()
        .and_then(Path::parent)
        .and_then(Path::file_name)
        .unwrap_or_default()
        .to_string_lossy();
    format!("fixtures/{id}/{}", file_name(path))
}

/// The reader options a fixture's name asks for: strict when the name contains `strict`
/// (`0004_damaged_record_strict.txt`, `0004_damaged_record.strict.fob`), and a parameter for
/// each dot-separated `key=value` word between the stem and the ending
/// (`0005_angles.mode=angles.fob`).
///
/// ```
/// use kokkaku_readkit::testing::fixture_options;
///
/// let o = fixture_options(std::path::Path::new("err/0002_cut.mode=angles.strict.fob"));
/// assert!(o.strict);
/// assert_eq!(o.params["mode"], "angles");
/// assert!(!fixture_options(std::path::Path::new("ok/0001_plain.txt")).strict);
/// ```
pub fn fixture_options(path: &Path) -> ReadOptions {
    let name = file_name(path);
    let mut opts = ReadOptions {
        strict: name.contains("strict"),
        ..ReadOptions::default()
    };
    let parts: Vec<&str> = name.split('.').collect();
    for word in &parts[1..parts.len().saturating_sub(1)] {
        if let Some((k, v)) = word.split_once('=') {
            opts.params.insert(k.to_owned(), v.to_owned());
        }
    }
    opts
}

/// Every fixture (`fixtures/<id>/{ok,err}/`) and scene (`fixtures/scenes/<id>/`) of dialect
/// `id` under the workspace `root`, in name order, with its bytes and the reader options its
/// name asks for ([`fixture_options`]); truth files (`.yaml`) left out. What a test holding a
/// rewritten reader to the one it replaced reads through both.
pub fn dialect_files(root: &Path, id: &str) -> Vec<(PathBuf, Vec<u8>, ReadOptions)> {
    let mut paths: Vec<PathBuf> = Vec::new();
    for dir in [
        format!("fixtures/{id}/ok"),
        format!("fixtures/{id}/err"),
        format!("fixtures/scenes/{id}"),
    ] {
        let dir = root.join(dir);
        let entries = std::fs::read_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
        paths.extend(
            entries
                .map(|e| {
                    e.unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
                        .path()
                })
                .filter(|p| !p.to_string_lossy().ends_with(".yaml")),
        );
    }
    paths.sort();
    paths
        .into_iter()
        .map(|path| {
            let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            let opts = fixture_options(&path);
            (path, bytes, opts)
        })
        .collect()
}

/// The settings a fixture's snapshot is asserted under: no module prefix, no expression, the
/// fixture's file name as the suffix (`fixtures__ok_fixtures_read@<name>.snap`). Call it
/// inside the `insta::glob!` closure, whose settings it extends.
pub fn snapshot_settings(path: &Path) -> insta::Settings {
    let mut settings = insta::Settings::clone_current();
    settings.set_prepend_module_to_snapshot(false);
    settings.set_omit_expression(true);
    settings.set_snapshot_suffix(file_name(path));
    settings
}

/// Reads an `ok/` fixture with `opts` under its [`fixture_origin`]; panics with the
/// diagnostic when it fails and when the recording breaks the model's invariants.
pub fn read_ok_fixture(reader: &dyn FormatReader, path: &Path, opts: &ReadOptions) -> Recording {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let rec = reader
        .read(&bytes, &fixture_origin(path), opts)
        .unwrap_or_else(|e| panic!("{e}"));
    if let Err(e) = rec.check_invariants() {
        panic!("{}: {e}", path.display());
    }
    rec
}

/// Reads an `err/` fixture with `opts` under its [`fixture_origin`], which must fail, and
/// gives the text its snapshot pins ([`render_error`]).
pub fn render_err_fixture(reader: &dyn FormatReader, path: &Path, opts: &ReadOptions) -> String {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let err = reader
        .read(&bytes, &fixture_origin(path), opts)
        .expect_err("an err/ fixture must fail");
    render_error(&err)
}

/// A read error as the snapshots pin it: its message, a blank line, then the diagnostic as
/// miette renders it (unicode, no colour, 100 columns).
pub fn render_error(err: &ReadError) -> String {
    let mut rendered = String::new();
    miette::GraphicalReportHandler::new_themed(miette::GraphicalTheme::unicode_nocolor())
        .with_width(100)
        .render_report(&mut rendered, err)
        .unwrap_or_else(|e| panic!("rendering failed: {e}"));
    format!("{err}\n\n{rendered}")
}

/// Reads `bytes` with `opts` and panics unless the reader keeps the contract
/// ([`check_contract`]) within `bound`: a clean error, or a recording within the invariants
/// whose heap use is bounded by the input.
pub fn check_read(reader: &dyn FormatReader, bytes: &[u8], opts: &ReadOptions, bound: HeapBound) {
    if let Err(violation) = check_contract(reader, bytes, opts, bound) {
        panic!("{violation}");
    }
}

/// Random inputs of up to 2 KiB.
pub fn random_bytes() -> impl Strategy<Value = Vec<u8>> {
    proptest::collection::vec(any::<u8>(), 0..2048)
}

/// Damage to a real file: 1 to 15 bytes overwritten, then the end cut off (keeping at least
/// half).
#[derive(Clone, Debug)]
pub struct Mutation {
    /// Where to write which byte.
    pub edits: Vec<(Index, u8)>,
    /// Where to cut.
    pub cut: Index,
}

impl Mutation {
    /// The damaged copy of `real`.
    pub fn apply(&self, real: &[u8]) -> Vec<u8> {
        let mut bytes = real.to_vec();
        for (at, b) in &self.edits {
            let i = at.index(bytes.len());
            bytes[i] = *b;
        }
        let keep = self.cut.index(bytes.len() + 1);
        bytes.truncate(keep.max(bytes.len() / 2));
        bytes
    }
}

/// Random [`Mutation`]s.
pub fn mutation() -> impl Strategy<Value = Mutation> {
    (
        proptest::collection::vec((any::<Index>(), any::<u8>()), 1..16),
        any::<Index>(),
    )
        .prop_map(|(edits, cut)| Mutation { edits, cut })
}

/// The xorshift generator of the random takes: deterministic from a seed.
#[derive(Clone, Debug)]
pub struct Xorshift(u64);

impl Xorshift {
    /// A generator from `seed` (any value, zero included).
    pub fn new(seed: u64) -> Self {
        Xorshift(seed | 1)
    }

    /// The next number in [-1, 1), in steps of 10⁻⁴.
    ///
    /// ```
    /// use kokkaku_readkit::testing::Xorshift;
    ///
    /// let mut r = Xorshift::new(7);
    /// assert!((0..100).map(|_| r.next_signed()).all(|x| (-1.0..1.0).contains(&x)));
    /// ```
    pub fn next_signed(&mut self) -> f64 {
        let x = &mut self.0;
        *x ^= *x << 13;
        *x ^= *x >> 7;
        *x ^= *x << 17;
        (*x % 20_000) as f64 / 10_000.0 - 1.0
    }
}

/// A random oriented take of `sensors` × `frames` in the canonical frame: sensor `s` named
/// `name(s)`, each sample at a random point of the box `offset ± scale`, then turned by up to
/// 3 rad about a random axis.
///
/// ```
/// use glam::DVec3;
/// use kokkaku_readkit::testing::random_take;
///
/// let rec = random_take(2, 5, 42, |s| format!("S{s}"), DVec3::ONE, DVec3::Y);
/// assert_eq!((rec.sensors.len(), rec.frame_count()), (2, 5));
/// assert!(rec.sensors[1].positions.iter().all(|p| p.y >= 0.0));
/// ```
pub fn random_take(
    sensors: usize,
    frames: usize,
    seed: u64,
    name: impl Fn(usize) -> String,
    scale: DVec3,
    offset: DVec3,
) -> Recording {
    let mut rec = Recording::new(SourceFrame::canonical());
    let mut rng = Xorshift::new(seed);
    for s in 0..sensors {
        let mut sensor = Sensor::new(name(s), frames, true);
        let mut orientations = vec![DQuat::IDENTITY; frames];
        for (f, q) in orientations.iter_mut().enumerate() {
            let unit = DVec3::new(rng.next_signed(), rng.next_signed(), rng.next_signed());
            sensor.positions[f] = unit * scale + offset;
            let axis = DVec3::new(
                rng.next_signed(),
                rng.next_signed(),
                rng.next_signed() + 0.01,
            )
            .normalize();
            *q = DQuat::from_axis_angle(axis, rng.next_signed() * 3.0);
        }
        sensor.orientations = Some(orientations);
        rec.sensors.push(sensor);
    }
    rec
}

/// The Ascension readers' test take: `sensors` × `frames` oriented samples from a xorshift
/// stream of `seed`, positions in a body-sized box (1 m × 1.8 m × 1 m about the origin),
/// orientations from random YXZ Euler angles; sensor `s` named `3s + 2` (birds' addresses
/// are not their order).
///
/// ```
/// let rec = kokkaku_readkit::testing::ascension_take(3, 4, 7);
/// assert_eq!((rec.sensors.len(), rec.frame_count()), (3, 4));
/// assert_eq!(rec.sensors[1].name, "5");
/// assert!(rec.sensors[0].positions.iter().all(|p| p.y.abs() <= 0.9));
/// ```
pub fn ascension_take(sensors: usize, frames: usize, seed: u64) -> Recording {
    let mut rec = Recording::new(SourceFrame::canonical());
    let mut x = seed | 1;
    let mut next = move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64
    };
    for s in 0..sensors {
        let mut sensor = Sensor::new((s * 3 + 2).to_string(), frames, true);
        for f in 0..frames {
            sensor.positions[f] = DVec3::new(next() - 0.5, next() * 1.8 - 0.9, next() - 0.5);
            sensor.orientations.as_mut().expect("oriented")[f] =
                DQuat::from_euler(glam::EulerRot::YXZ, next() * 6.3, next() * 3.1, next())
                    .normalize();
        }
        rec.sensors.push(sensor);
    }
    rec
}

/// [`ascension_take`] with its positions replaced by a body `size.0` metres across (the
/// sensors spread along y) before frame `switch` and `size.1` from there on: a take whose
/// full-scale choice (36, 72 or 144 in) changes part-way, for the Ascension readers' tests of
/// a first scale guess that the whole take overturns.
///
/// ```
/// let rec = kokkaku_readkit::testing::sized_take(3, 10, 1, (0.4, 1.6), 5);
/// let across = |f: usize| rec.sensors[2].positions[f].y - rec.sensors[0].positions[f].y;
/// assert!((across(0) - 0.4).abs() < 1e-12 && (across(9) - 1.6).abs() < 1e-12);
/// ```
pub fn sized_take(
    sensors: usize,
    frames: usize,
    seed: u64,
    size: (f64, f64),
    switch: usize,
) -> Recording {
    let mut rec = ascension_take(sensors, frames, seed);
    let last = (sensors - 1).max(1) as f64;
    for (k, s) in rec.sensors.iter_mut().enumerate() {
        for (f, p) in s.positions.iter_mut().enumerate() {
            let across = if f < switch { size.0 } else { size.1 };
            let t = f as f64 * 0.05;
            *p = DVec3::new(0.1 * t.sin(), across * (k as f64 / last - 0.5), 0.2);
        }
    }
    rec
}

/// How a bench take moves: the three takes the readers' benches and measuring examples have
/// always written, kept sample for sample so that the bytes they write (and every number
/// measured on them) stay what they were. [`motion_take`] builds each.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BenchMotion {
    /// The text readers' take ([`bench_take`]): `S1`..`S15` at 120 Hz, sensor `s` at
    /// `t = f/120 + s` on a circle of 0.3 m at height `1 + 0.05 s`, turned by `Ry(t)·Rx(t/2)`
    /// when `oriented`.
    Swing {
        /// Whether the sensors carry orientations.
        oriented: bool,
    },
    /// The Polhemus binary and ASCII readers' take: `S0`..`S14` at 120 Hz, sensor `s` at
    /// `a = f/120 + s` on a circle of 0.3 m at height `0.1 + 0.06 s`, turned by `a` about the
    /// fixed axis (0.3, 0.9, 0.1).
    Circle,
    /// The Ascension readers' take: `1`..`15` with no rate, sensor `k` at `t = f/100` swaying
    /// along x by `0.3 sin(t + k)`, at height `0.1 k - 0.7`, and along z by
    /// `0.5 + 0.2 cos(0.7 t)`, turned by `Ry(0.3 t + k)·Rx(0.2 sin t)`.
    Sway,
}

impl BenchMotion {
    /// Sensor `s`'s name.
    fn name(self, s: u32) -> String {
        match self {
            BenchMotion::Circle => format!("S{s}"),
            BenchMotion::Swing { .. } => format!("S{}", s + 1),
            BenchMotion::Sway => format!("{}", s + 1),
        }
    }

    /// Sensor `s`'s sample at frame `f`: position and orientation. The arithmetic is each
    /// original take's, operation for operation, so that every sample is the same to the bit.
    fn sample(self, s: u32, f: usize) -> (DVec3, DQuat) {
        let k = f64::from(s);
        match self {
            BenchMotion::Swing { .. } => {
                let t = f as f64 / 120.0 + k;
                (
                    DVec3::new(0.3 * t.sin(), 1.0 + 0.05 * k, 0.3 * t.cos()),
                    DQuat::from_rotation_y(t) * DQuat::from_rotation_x(0.5 * t),
                )
            }
            BenchMotion::Circle => {
                let a = f as f64 / 120.0 + k;
                (
                    DVec3::new(0.3 * a.sin(), 0.1 + 0.06 * k, 0.3 * a.cos()),
                    DQuat::from_axis_angle(DVec3::new(0.3, 0.9, 0.1).normalize(), a),
                )
            }
            BenchMotion::Sway => {
                let t = f as f64 / 100.0;
                (
                    DVec3::new(
                        0.3 * (t + k).sin(),
                        0.1 * k - 0.7,
                        0.5 + 0.2 * (t * 0.7).cos(),
                    ),
                    DQuat::from_rotation_y(t * 0.3 + k) * DQuat::from_rotation_x(0.2 * t.sin()),
                )
            }
        }
    }
}

/// The full-length take of the readers' benchmarks and measuring examples — the issue's
/// "5,000 frames × 15 sensors" in the canonical frame, smooth so that every writer takes it —
/// moving as `motion` says.
///
/// ```
/// use kokkaku_readkit::testing::{BenchMotion, motion_take};
///
/// let take = motion_take(BenchMotion::Sway);
/// assert_eq!((take.sensors.len(), take.frame_count()), (15, 5000));
/// assert_eq!((take.sensors[0].name.as_str(), take.frame_rate), ("1", None));
/// assert_eq!(motion_take(BenchMotion::Circle).sensors[0].name, "S0");
/// ```
pub fn motion_take(motion: BenchMotion) -> Recording {
    let frames = 5000;
    let mut rec = Recording::new(SourceFrame::canonical());
    rec.frame_rate = match motion {
        BenchMotion::Sway => None,
        BenchMotion::Swing { .. } | BenchMotion::Circle => Some(120.0),
    };
    let oriented = motion != BenchMotion::Swing { oriented: false };
    for s in 0..15u32 {
        let mut sensor = Sensor::new(motion.name(s), frames, oriented);
        for f in 0..frames {
            let (p, q) = motion.sample(s, f);
            sensor.positions[f] = p;
            if let Some(o) = sensor.orientations.as_mut() {
                o[f] = q;
            }
        }
        rec.sensors.push(sensor);
    }
    rec
}

/// The full-length take of the text readers' benchmarks: [`motion_take`] of
/// [`BenchMotion::Swing`].
///
/// ```
/// let take = kokkaku_readkit::testing::bench_take(false);
/// assert_eq!((take.sensors.len(), take.frame_count()), (15, 5000));
/// assert!(take.sensors[0].orientations.is_none());
/// ```
pub fn bench_take(oriented: bool) -> Recording {
    motion_take(BenchMotion::Swing { oriented })
}

/// The measuring examples' arguments `READS [fresh]` (what follows the program's own, such
/// as a mode): the number of reads, 1 when not given. Unless `fresh`, it first lets the
/// allocator keep freed memory ([`keep_freed_memory`]), as the benches do before their
/// second measurement and the CLI before bulk work; `fresh` leaves every read to fault its
/// output in afresh.
///
/// ```
/// use kokkaku_readkit::testing::read_loop_setup;
///
/// assert_eq!(read_loop_setup(&["4".to_owned(), "fresh".to_owned()]), 4);
/// assert_eq!(read_loop_setup(&[]), 1);
/// ```
pub fn read_loop_setup(args: &[String]) -> usize {
    if args.get(1).map(String::as_str) != Some("fresh") {
        keep_freed_memory();
    }
    args.first().and_then(|n| n.parse().ok()).unwrap_or(1)
}

/// The wall times of a measuring example's reads ([`read_loop`]); its `Display` is the
/// report the examples print: the input's size, the reads and the frames they gave, then the
/// best, the median and the mean time of one read (none when no read ran).
#[derive(Clone, Debug)]
pub struct ReadTimes {
    /// The input's size in bytes.
    pub bytes: usize,
    /// The frames all reads gave together.
    pub frames: usize,
    /// Each read's wall time in seconds, sorted.
    pub seconds: Vec<f64>,
}

impl std::fmt::Display for ReadTimes {
    fn fmt(&self, out: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let reads = self.seconds.len();
        write!(
            out,
            "{} bytes, {reads} reads, {} frames",
            self.bytes, self.frames
        )?;
        // The best read is the one least disturbed by other processes; the median and the
        // mean (what criterion's estimate follows, waits for a core included) for scale.
        let mean = self.seconds.iter().sum::<f64>() / reads.max(1) as f64;
        let mib = self.bytes as f64 / f64::from(1 << 20);
        if let (Some(best), Some(median)) = (self.seconds.first(), self.seconds.get(reads / 2)) {
            write!(
                out,
                "\nbest {:.3} ms ({:.0} MiB/s), median {:.3} ms ({:.0} MiB/s), mean {:.3} ms ({:.0} MiB/s)",
                best * 1e3,
                mib / best,
                median * 1e3,
                mib / median,
                mean * 1e3,
                mib / mean
            )?;
        }
        Ok(())
    }
}

/// The measuring examples' loop: reads `bytes` with `opts` `reads` times under the origin
/// `bench`, each read timed alone and its recording dropped through `black_box`, so that a
/// run of `N` reads minus a run of 0 under callgrind counts `N` reads and nothing else.
pub fn read_loop(
    reader: &dyn FormatReader,
    bytes: &[u8],
    opts: &ReadOptions,
    reads: usize,
) -> ReadTimes {
    let mut frames = 0;
    let mut seconds = Vec::with_capacity(reads);
    for _ in 0..reads {
        let start = std::time::Instant::now();
        let rec = reader
            .read(std::hint::black_box(bytes), "bench", opts)
            .unwrap_or_else(|e| panic!("{e}"));
        seconds.push(start.elapsed().as_secs_f64());
        frames += rec.frame_count();
        drop(std::hint::black_box(rec));
    }
    seconds.sort_by(f64::total_cmp);
    ReadTimes {
        bytes: bytes.len(),
        frames,
        seconds,
    }
}

/// A generated stream's number in [-1, 1], in steps of 10⁻⁴, from a reader test's own
/// generator `next` (the binary Polhemus readers' streams: [`stream_position`],
/// [`stream_euler`], [`stream_quaternion`], [`push_stream_floats`]).
pub fn stream_unit(next: &mut dyn FnMut() -> u64) -> f32 {
    (next() % 20_001) as f32 / 10_000.0 - 1.0
}

/// A generated stream's position: three coordinates within `±reach`.
pub fn stream_position(next: &mut dyn FnMut() -> u64, reach: f64) -> Vec<f32> {
    (0..3).map(|_| stream_unit(next) * reach as f32).collect()
}

/// A generated stream's Euler angles in degrees: within a half turn, one in eight beyond
/// two turns.
pub fn stream_euler(next: &mut dyn FnMut() -> u64) -> Vec<f32> {
    (0..3)
        .map(|_| {
            stream_unit(next)
                * if next().is_multiple_of(8) {
                    900.0
                } else {
                    180.0
                }
        })
        .collect()
}

/// A generated stream's quaternion: of unit length, one in sixteen zero and one in sixteen
/// three times too long (short ones kept short by a floor on the length divided by).
pub fn stream_quaternion(next: &mut dyn FnMut() -> u64) -> Vec<f32> {
    let q: Vec<f32> = (0..4).map(|_| stream_unit(next)).collect();
    let len = q.iter().map(|v| v * v).sum::<f32>().sqrt().max(1e-3);
    let k = match next() % 16 {
        0 => 0.0,
        1 => 3.0,
        _ => 1.0 / len,
    };
    q.iter().map(|v| v * k).collect()
}

/// Appends an item's values as little-endian floats, one item in 64 with its first value
/// made NaN, infinite or a negative zero.
///
/// ```
/// use kokkaku_readkit::testing::push_stream_floats;
///
/// let mut out = Vec::new();
/// push_stream_floats(&mut out, vec![1.0, 2.0], &mut || 1);
/// assert_eq!(out[4..], 2.0f32.to_le_bytes());
/// ```
pub fn push_stream_floats(out: &mut Vec<u8>, mut vals: Vec<f32>, next: &mut dyn FnMut() -> u64) {
    if next().is_multiple_of(64)
        && let Some(first) = vals.first_mut()
    {
        *first = [f32::NAN, f32::INFINITY, -0.0][(next() % 3) as usize];
    }
    for v in vals {
        out.extend_from_slice(&v.to_le_bytes());
    }
}

/// Everything a read gives, as the tests that hold a rewritten reader to the one it replaced
/// compare it: the recording with floats by their bits (`{:?}` prints the shortest text that
/// reads back to the same bits, signed zeros included) and each array's capacity, or the error.
///
/// ```
/// use kokkaku_model::{Recording, Sensor, SourceFrame};
/// use kokkaku_readkit::testing::read_outcome;
///
/// let mut rec = Recording::new(SourceFrame::canonical());
/// rec.sensors.push(Sensor::new("1", 2, false));
/// assert!(read_outcome(&Ok(rec)).ends_with("[(2, None, 2, None)]"));
/// ```
pub fn read_outcome(r: &Result<Recording, ReadError>) -> String {
    match r {
        Ok(rec) => {
            let caps: Vec<_> = rec
                .sensors
                .iter()
                .map(|s| {
                    (
                        s.positions.capacity(),
                        s.orientations.as_ref().map(Vec::capacity),
                        s.valid.capacity(),
                        s.status.as_ref().map(Vec::capacity),
                    )
                })
                .collect();
            format!("{rec:?} {caps:?}")
        }
        Err(e) => format!("{e:?}"),
    }
}

/// Damages a generated stream `times` times with numbers from `next`: a bit flipped, a byte
/// inserted or deleted, or up to `cut - 1` bytes cut from the end or the front (each
/// dialect's `cut` about a record or two, so that a cut lands mid-record).
///
/// ```
/// use kokkaku_readkit::testing::damage_stream;
///
/// let mut x = 7u64;
/// let mut next = || {
///     x = x.wrapping_mul(6364136223846793005).wrapping_add(1);
///     x >> 33
/// };
/// let mut bytes = vec![0u8; 100];
/// damage_stream(&mut bytes, 5, 40, &mut next);
/// assert_ne!(bytes, vec![0u8; 100]);
/// ```
pub fn damage_stream(out: &mut Vec<u8>, times: usize, cut: usize, next: &mut impl FnMut() -> u64) {
    for _ in 0..times {
        if out.is_empty() {
            break;
        }
        let at = next() as usize % out.len();
        match next() % 5 {
            0 => out[at] ^= 1 << (next() % 8),
            1 => out.insert(at, next() as u8),
            2 => {
                out.remove(at);
            }
            3 => out.truncate(out.len() - (next() as usize % cut).min(out.len())),
            _ => {
                out.drain(..(next() as usize % cut).min(out.len()));
            }
        }
    }
}

/// Every fixture and scene of dialect `id` under the workspace `root` ([`dialect_files`],
/// options from each one's name), strict and lenient, reads with `now` as with `before`, by
/// [`read_outcome`]; and there are at least ten of them, so that the comparison compared
/// something. What a reader's rewrite is held to against the test-only copy of the old one.
pub fn assert_every_file_reads_as_before(
    root: &Path,
    id: &str,
    now: impl Fn(&[u8], &str, &ReadOptions) -> Result<Recording, ReadError>,
    before: impl Fn(&[u8], &str, &ReadOptions) -> Result<Recording, ReadError>,
) {
    let files = dialect_files(root, id);
    for (path, bytes, opts) in &files {
        for strict in [false, true] {
            let opts = ReadOptions {
                strict,
                ..opts.clone()
            };
            assert_eq!(
                read_outcome(&now(bytes, "f", &opts)),
                read_outcome(&before(bytes, "f", &opts)),
                "{}",
                path.display()
            );
        }
    }
    assert!(files.len() >= 10, "{} files", files.len());
}
