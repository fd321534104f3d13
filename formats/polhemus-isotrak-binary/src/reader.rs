//! [`PolhemusIsotrakBinaryReader`]: ISOTRAK / 3SPACE 16-bit binary records to a
//! [`Recording`] in the canonical frame, resynchronising on the sync bit after damage.

use kokkaku_model::{
    Confidence, FormatInfo, FormatReader, LengthUnit, ReadError, ReadErrorKind, ReadOptions,
    Recording, WriteError, WriteOptions,
};
use nom::Finish;

use crate::assemble::Assembly;
use crate::error::ID;
use crate::parse::{Record, WIRE, decode, logical_record, unpack, wire_record};

/// The Polhemus ISOTRAK / 3SPACE 16-bit binary reader and writer.
pub struct PolhemusIsotrakBinaryReader;

static INFO: FormatInfo = FormatInfo {
    id: ID,
    name: "Polhemus ISOTRAK / 3SPACE 16-bit binary",
    description: "Polhemus ISOTRAK, ISOTRAK II and 3SPACE 16-bit binary records: 20 bytes, 7+1 high-bit packing, sync bit",
    extensions: &["bin", "isb"],
    orientations: true,
};

impl FormatReader for PolhemusIsotrakBinaryReader {
    fn info(&self) -> &'static FormatInfo {
        &INFO
    }

    fn sniff(&self, head: &[u8]) -> Option<Confidence> {
        crate::sniff::sniff(head)
    }

    fn read(&self, input: &[u8], origin: &str, opts: &ReadOptions) -> Result<Recording, ReadError> {
        read(input, origin, opts)
    }

    fn has_writer(&self) -> bool {
        true
    }

    fn write(&self, recording: &Recording, opts: &WriteOptions) -> Result<Vec<u8>, WriteError> {
        crate::writer::write(recording, opts)
    }
}

/// Which device scale the counts follow.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Device {
    /// ISOTRAK II in metric mode: ±32767 counts = ±166.32 cm.
    Isotrak2,
    /// 3SPACE Tracker: ±32768 counts = ±65.48 in.
    Space3,
}

impl Device {
    /// The unit positions are given in, and its size of one count.
    pub(crate) fn scale(self) -> (LengthUnit, f64) {
        match self {
            Device::Isotrak2 => (LengthUnit::Centimetres, 166.32 / 32767.0),
            Device::Space3 => (LengthUnit::Inches, 65.48 / 32768.0),
        }
    }
}

fn bad_option(origin: &str, message: String) -> ReadError {
    ReadError::file(ReadErrorKind::Unsupported, ID, origin, message)
        .with_help("see the reader options in formats/polhemus-isotrak-binary/README.md")
}

/// The next byte with bit 7 set at or after `from`: the next candidate record start.
fn next_sync(input: &[u8], from: usize) -> Option<usize> {
    input
        .get(from..)?
        .iter()
        .position(|b| b & 0x80 != 0)
        .map(|i| from + i)
}

/// `true` for a status byte that flags a fault: a letter (as FASTRAK's BIT error codes);
/// space, `@` and `*` (the stylus states vrpn knows) and digits are not.
#[inline]
pub(crate) fn fault(status: u8) -> bool {
    // `is_ascii_alphabetic` without its branches: setting bit 5 maps `A`-`Z` onto `a`-`z`
    // and nothing else there.
    (status | 0x20).wrapping_sub(b'a') < 26
}

/// The state of one pass over the records: the frames so far and the damage met.
struct Pass<'a> {
    input: &'a [u8],
    origin: &'a str,
    opts: &'a ReadOptions,
    frames: Assembly,
    notes: Vec<String>,
    first_damage: Option<ReadError>,
    resyncs: usize,
    skipped: usize,
    flagged: usize,
    records: usize,
}

/// What the damage path says to do next.
enum Next {
    /// Go on reading at this offset.
    At(usize),
    /// Nothing more to read.
    Stop,
}

impl Pass<'_> {
    /// Adds one good record at byte `at`.
    fn push(&mut self, r: &Record, at: usize) -> Result<(), ReadError> {
        self.records += 1;
        match self.frames.push(r) {
            Ok(bad) => {
                self.flagged += usize::from(bad);
                Ok(())
            }
            Err(limit) => Err(ReadError::binary(
                ReadErrorKind::Limit,
                ID,
                self.origin,
                at,
                limit.message(self.opts),
            )),
        }
    }

    /// The record at `at` is not a good one (or the rules read it after all): the rules say
    /// where and why, and the damage policy says where to go on.
    #[cold]
    #[inline(never)]
    fn damaged(&mut self, at: usize) -> Result<Next, ReadError> {
        let (input, origin, opts) = (self.input, self.origin, self.opts);
        let parsed = (|| {
            let (_, wire) = wire_record(&input[at..]).finish()?;
            let logical = unpack(wire);
            logical_record(&logical)
                .finish()
                .map(|(_, r)| r)
                .map_err(|e| crate::error::RecordError {
                    // Point at the wire record's start: the logical bytes have no offset.
                    rest: &input[at..],
                    expected: e.expected,
                })
        })();
        let e = match parsed {
            Ok(r) => {
                // The fast decoder agrees with the rules (unit tests), so this is not reached;
                // if it were, the record is read as the rules read it.
                self.push(&r, at)?;
                return Ok(Next::At(at + WIRE));
            }
            Err(e) => e,
        };
        let err_at = input.len() - e.rest.len();
        let remaining = input.len() - at;
        let truncated = remaining < WIRE
            && input[at] & 0x80 != 0
            && input[at + 1..].iter().all(|b| b & 0x80 == 0);
        let err = if truncated {
            ReadError::binary(
                ReadErrorKind::Truncated,
                ID,
                origin,
                at,
                format!("record needs {WIRE} bytes, the file ends after {remaining}"),
            )
        } else {
            let found = input
                .get(err_at)
                .map_or("the end of the file".to_owned(), |b| format!("0x{b:02x}"));
            let expected = if e.expected.is_empty() {
                "a record"
            } else {
                e.expected
            };
            ReadError::binary(
                ReadErrorKind::Syntax,
                ID,
                origin,
                err_at,
                format!("expected {expected}, found {found}"),
            )
        };
        if opts.strict {
            return Err(err);
        }
        if self.records == 0 && next_sync(input, at + 1).is_none() {
            return Err(self.first_damage.take().unwrap_or(err));
        }
        if truncated {
            self.notes.push(format!(
                "last record truncated at byte {at}: {remaining} bytes dropped"
            ));
            return Ok(Next::Stop);
        }
        self.first_damage.get_or_insert(err);
        self.resyncs += 1;
        if let Some(next) = next_sync(input, at + 1) {
            self.skipped += next - at;
            return Ok(Next::At(next));
        }
        self.skipped += remaining;
        Ok(Next::Stop)
    }

    /// The recording the pass read, with its notes, or the error when no record was good.
    fn into_recording(self, device: Device) -> Result<Recording, ReadError> {
        let Pass {
            origin,
            opts,
            frames,
            notes,
            first_damage,
            resyncs,
            skipped,
            flagged,
            records,
            ..
        } = self;
        let (unit, _) = device.scale();
        if records == 0 {
            return Err(first_damage.unwrap_or_else(|| {
                ReadError::file(
                    ReadErrorKind::Empty,
                    ID,
                    origin,
                    "expected at least one record, found none",
                )
            }));
        }
        let mut front = vec![match device {
            Device::Isotrak2 => "counts scaled as ISOTRAK II metric: 166.32 cm / 32767 (`--reader-opt device=3space` for 65.48 in / 32768)".to_owned(),
            Device::Space3 => "counts scaled as 3SPACE: 65.48 in / 32768".to_owned(),
        }];
        if resyncs > 0 {
            let first = first_damage
                .map(|e| e.location.to_string())
                .unwrap_or_default();
            front.push(format!(
                "resynchronised {resyncs} time(s) on the sync bit, skipping {skipped} bytes; the first fault at {first}"
            ));
        }
        if flagged > 0 {
            front.push(format!(
                "{flagged} record(s) carry a fault status: kept as invalid samples"
            ));
        }
        front.extend(notes);
        let mut recording = Recording::new(kokkaku_readkit::polhemus::source_frame(unit, false));
        recording.frame_rate = kokkaku_readkit::polhemus::rate_option(&opts.params)
            .map_err(|m| bad_option(origin, m))?;
        recording.sensors = frames.finish();
        recording.reader_notes = front;
        Ok(recording)
    }
}

fn read(input: &[u8], origin: &str, opts: &ReadOptions) -> Result<Recording, ReadError> {
    if input.is_empty() {
        return Err(ReadError::file(
            ReadErrorKind::Empty,
            ID,
            origin,
            "expected 20-byte records starting with a sync byte, found an empty file",
        ));
    }
    let device = match opts
        .params
        .get("device")
        .map(|d| d.trim().to_ascii_lowercase())
    {
        None => Device::Isotrak2,
        Some(d) if d == "isotrak2" || d == "isotrak" => Device::Isotrak2,
        Some(d) if d == "3space" => Device::Space3,
        Some(d) => {
            return Err(bad_option(
                origin,
                format!("reader option device={d}: expected `isotrak2` or `3space`"),
            ));
        }
    };
    let (unit, per_count) = device.scale();
    let mut pass = Pass {
        input,
        origin,
        opts,
        frames: Assembly::new(
            opts.max_sensors,
            opts.max_frames,
            input.len() / WIRE,
            per_count * unit.metres(),
        ),
        notes: Vec::new(),
        first_damage: None,
        resyncs: 0,
        skipped: 0,
        flagged: 0,
        records: 0,
    };
    let mut at = 0;
    if !opts.strict && input[0] & 0x80 == 0 {
        // A serial capture may start in the middle of a record.
        if let Some(first) = next_sync(input, 0) {
            pass.notes.push(format!(
                "skipped {first} bytes before the first sync byte (the capture starts mid-record)"
            ));
            at = first;
        }
    }
    while at < input.len() {
        // Whole frames in the order of the last one, while they come.
        let fast = pass.frames.fast_frames(&input[at..]);
        at += fast.bytes;
        pass.records += fast.bytes / WIRE;
        pass.flagged += fast.flagged;
        if fast.frames > 0 && !fast.stopped {
            continue;
        }
        if at >= input.len() {
            break;
        }
        // One record as it comes.
        match decode(&input[at..]) {
            Some(r) => {
                pass.push(&r, at)?;
                at += WIRE;
            }
            None => match pass.damaged(at)? {
                Next::At(next) => at = next,
                Next::Stop => break,
            },
        }
    }
    pass.into_recording(device)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fault_is_a_letter() {
        for b in 0..=u8::MAX {
            assert_eq!(fault(b), b.is_ascii_alphabetic(), "{b}");
        }
    }
    use crate::parse::{LOGICAL, pack, station_char};
    use proptest::prelude::*;

    use kokkaku_readkit::testing::read_outcome as outcome;

    /// A stream of records from `seed`: `stations` stations in an order that now and then
    /// changes, stations now and then missing, fault letters and stylus states, zero and
    /// tiny quaternions; then damage: bits flipped, bytes inserted and deleted, the front or
    /// the end cut.
    fn stream(seed: u64, stations: u8, frames: usize, damage: usize) -> Vec<u8> {
        let mut x = seed | 1;
        let mut next = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        let mut order: Vec<u8> = (1..=stations).collect();
        let mut out = Vec::new();
        for _ in 0..frames {
            if next() % 16 == 0 {
                let (i, j) = (next() as usize % order.len(), next() as usize % order.len());
                order.swap(i, j);
            }
            for &station in &order {
                if next() % 32 == 0 {
                    continue;
                }
                let mut l = [0u8; LOGICAL];
                l[0] = b'0';
                l[1] = station_char(station).unwrap_or(b'1');
                if next() % 8 == 0 {
                    l[1] = l[1].to_ascii_lowercase();
                }
                l[2] = match next() % 16 {
                    0 => b'D',
                    1 => b'@',
                    2 => b'*',
                    _ => b' ',
                };
                for b in &mut l[3..] {
                    *b = next() as u8;
                }
                match next() % 16 {
                    0 => l[9..].fill(0),
                    1 => l[9..].copy_from_slice(&[5, 0, 0, 0, 3, 0, 0, 0]),
                    _ => {}
                }
                out.extend_from_slice(&pack(&l));
            }
        }
        kokkaku_readkit::testing::damage_stream(&mut out, damage, 25, &mut next);
        out
    }

    /// Every fixture and scene of the dialect (options from the fixture's name), strict and
    /// lenient, reads as the reference reads it.
    #[test]
    fn every_fixture_and_scene_reads_as_before() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        kokkaku_readkit::testing::assert_every_file_reads_as_before(
            &root,
            "polhemus-isotrak-binary",
            read,
            crate::reference::read,
        );
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(400))]

        /// The reader and the record-by-record reader built on readkit's `Tracks` (as it was
        /// before whole frames went at once) give the same recording or the same error, on
        /// streams damaged or not, under every option that changes the path taken.
        #[test]
        fn whole_frames_read_as_record_by_record(
            seed in any::<u64>(),
            stations in 1u8..=15,
            frames in 0usize..120,
            damage in prop_oneof![Just(0usize), 0usize..6],
            strict in any::<bool>(),
            max_frames in prop_oneof![Just(10_000_000usize), 0usize..80],
            max_sensors in prop_oneof![Just(1024usize), 1usize..16],
            space in any::<bool>(),
        ) {
            let bytes = stream(seed, stations, frames, damage);
            let mut opts = ReadOptions { strict, max_frames, max_sensors, ..ReadOptions::default() };
            if space {
                opts.params.insert("device".into(), "3space".into());
            }
            let fast = read(&bytes, "p", &opts);
            let reference = crate::reference::read(&bytes, "p", &opts);
            prop_assert_eq!(outcome(&fast), outcome(&reference));
        }
    }

    #[test]
    fn long_clean_streams_take_the_fast_path_and_read_the_same() {
        // Longer than a block, so that blocks follow blocks; and the bench's shape.
        for (seed, stations, frames) in [(7, 15, 400), (8, 2, 700), (9, 1, 300), (10, 4, 61)] {
            let bytes = stream(seed, stations, frames, 0);
            let opts = ReadOptions::default();
            let fast = read(&bytes, "p", &opts);
            assert!(fast.is_ok());
            assert_eq!(
                outcome(&fast),
                outcome(&crate::reference::read(&bytes, "p", &opts))
            );
        }
    }
}
