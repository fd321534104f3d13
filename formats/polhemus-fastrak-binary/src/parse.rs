//! The FASTRAK IEEE binary record grammar ("format f"), one function per rule.
//!
//! `record := "0" station error item*`: the same 3-byte ASCII header as the ASCII records,
//! then every number of the output list as a 4-byte little-endian IEEE single; space and
//! CR LF items still emit their bytes.

use glam::{DMat3, DQuat, DVec3};
use kokkaku_readkit::polhemus::{Item, ListItem, lists_for_count, sane_orientation};
use kokkaku_readkit::rotation::quat_from_euler_zyx_deg;
use nom::Parser;
use nom::bytes::complete::take;
use nom::combinator::verify;
use nom::error::context;
use nom::number::complete::{le_f32, u8 as byte};

use crate::error::PResult;

/// Longest record the detector considers (32 items of at most 16 bytes, with room).
pub(crate) const MAX_PERIOD: usize = 3 + 120;

/// A station character: `1`–`9`, then `A`–`F` for 10–15 (as the ASCII records number them).
pub(crate) fn station_number(c: u8) -> Option<u8> {
    match c {
        b'1'..=b'9' => Some(c - b'0'),
        b'A'..=b'F' => Some(c - b'A' + 10),
        b'a'..=b'f' => Some(c - b'a' + 10),
        _ => None,
    }
}

/// The station character of a station number.
pub(crate) fn station_char(n: u8) -> Option<u8> {
    match n {
        1..=9 => Some(b'0' + n),
        10..=15 => Some(b'A' + n - 10),
        _ => None,
    }
}

/// `true` for an error byte: a space or a printable ASCII character.
pub(crate) fn error_byte(b: u8) -> bool {
    (0x20..0x7f).contains(&b)
}

/// `header := "0" station error`
pub(crate) fn header(input: &[u8]) -> PResult<'_, (u8, u8)> {
    let (rest, (_, s, e)) = (
        context(
            "a record starting with `0` (0x30)",
            verify(byte, |b| *b == b'0'),
        ),
        context(
            "a station number `1`-`9` or `A`-`F`",
            verify(byte, |b| station_number(*b).is_some()),
        ),
        context(
            "an error byte (a printable character)",
            verify(byte, |b| error_byte(*b)),
        ),
    )
        .parse(input)?;
    Ok((rest, (station_number(s).unwrap_or(1), e)))
}

/// The fast path of [`header`] for a good header: `(body, (station, error))`, `None` where
/// the rule would fail (and the rule then names the fault).
pub(crate) fn quick_header(input: &[u8]) -> Option<(&[u8], (u8, u8))> {
    match input {
        [b'0', s, e, body @ ..] if error_byte(*e) => Some((body, (station_number(*s)?, *e))),
        _ => None,
    }
}

/// A station's record layout: its output list (a trailing CR LF included).
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct Layout {
    pub(crate) items: Vec<ListItem>,
}

/// Bytes an item takes.
fn item_width(i: ListItem) -> usize {
    match i.item {
        Item::Space | Item::Stylus => 1,
        Item::Crlf => 2,
        item => 4 * item.values(),
    }
}

/// What one record says, in the device's frame.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Values {
    pub(crate) position: DVec3,
    pub(crate) orientation: Option<DQuat>,
    /// `false` for a non-finite number or a degenerate quaternion.
    pub(crate) sane: bool,
}

impl Layout {
    /// The layout of an explicit output list.
    pub(crate) fn from_list(list: &[ListItem]) -> Result<Layout, String> {
        if !list.iter().any(|i| i.item == Item::Position) {
            return Err("the output list has no position item (2 or 52)".into());
        }
        Ok(Layout {
            items: list.to_vec(),
        })
    }

    /// Bytes of a record after its header.
    pub(crate) fn width(&self) -> usize {
        self.items.iter().map(|i| item_width(*i)).sum()
    }

    /// Which item gives the orientation: quaternion, Euler angles, or the attitude matrix.
    pub(crate) fn orientation_source(&self) -> Option<Item> {
        let has = |x: Item| self.items.iter().any(|i| i.item == x);
        if has(Item::Quaternion) {
            Some(Item::Quaternion)
        } else if has(Item::Euler) {
            Some(Item::Euler)
        } else if (0..3).all(|r| has(Item::Cosines(r))) {
            Some(Item::Cosines(0))
        } else {
            None
        }
    }

    /// `body := item*` for this layout.
    pub(crate) fn body<'a>(&self, input: &'a [u8]) -> PResult<'a, Values> {
        let mut rest = input;
        let mut pos = [0.0; 3];
        let mut euler = [0.0; 3];
        let mut quat = [1.0, 0.0, 0.0, 0.0];
        let mut rows = [[0.0; 3]; 3];
        for li in &self.items {
            match li.item {
                Item::Space | Item::Stylus => {
                    rest = context("one byte", take(1usize)).parse(rest)?.0;
                }
                Item::Crlf => {
                    rest = context("CR LF", verify(take(2usize), |b: &[u8]| b == b"\r\n"))
                        .parse(rest)?
                        .0;
                }
                item => {
                    let mut vals = [0.0; 4];
                    for v in vals.iter_mut().take(item.values()) {
                        let (r, x) = context("a float", le_f32).parse(rest)?;
                        *v = f64::from(x);
                        rest = r;
                    }
                    match item {
                        Item::Position => pos = [vals[0], vals[1], vals[2]],
                        Item::Euler => euler = [vals[0], vals[1], vals[2]],
                        Item::Quaternion => quat = vals,
                        Item::Cosines(r) => rows[usize::from(r)] = [vals[0], vals[1], vals[2]],
                        _ => {}
                    }
                }
            }
        }
        let position = DVec3::from_array(pos);
        let orientation = match self.orientation_source() {
            Some(Item::Quaternion) => Some(DQuat::from_xyzw(quat[1], quat[2], quat[3], quat[0])),
            Some(Item::Euler) => Some(quat_from_euler_zyx_deg(euler[0], euler[1], euler[2])),
            Some(_) => Some(DQuat::from_mat3(
                &DMat3::from_cols_array_2d(&rows).transpose(),
            )),
            None => None,
        };
        let mut sane = position.is_finite();
        let orientation = orientation.map(|q| {
            let (q, ok) = sane_orientation(q);
            sane &= ok;
            q
        });
        Ok((
            rest,
            Values {
                position,
                orientation,
                sane,
            },
        ))
    }
}

/// A layout compiled to byte offsets: the body decoded at fixed places instead of walking
/// the items through the grammar, for long takes. Gives what [`Layout::body`] gives (a
/// test checks it on random bytes).
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct Plan {
    width: usize,
    position: Option<usize>,
    euler: Option<usize>,
    quaternion: Option<usize>,
    rows: [Option<usize>; 3],
    crlf: Vec<usize>,
    source: Option<Item>,
}

impl Plan {
    /// The offsets of a layout's items (the last of each kind wins, as in [`Layout::body`]).
    pub(crate) fn new(layout: &Layout) -> Plan {
        let mut plan = Plan {
            width: 0,
            position: None,
            euler: None,
            quaternion: None,
            rows: [None; 3],
            crlf: Vec::new(),
            source: layout.orientation_source(),
        };
        for li in &layout.items {
            let at = plan.width;
            match li.item {
                Item::Position => plan.position = Some(at),
                Item::Euler => plan.euler = Some(at),
                Item::Quaternion => plan.quaternion = Some(at),
                Item::Cosines(r) => plan.rows[usize::from(r)] = Some(at),
                Item::Crlf => plan.crlf.push(at),
                Item::Space | Item::Stylus | Item::Relative => {}
            }
            plan.width += item_width(*li);
        }
        plan
    }

    /// Decodes a body of at least the layout's width; the error is the offset of a CR LF item
    /// that is not CR LF, or of the body's end when it is short.
    /// Inlined into the record loop: returned through memory, the values were stored as
    /// scalars and reloaded as vectors, a store-forwarding stall on every record.
    #[inline]
    pub(crate) fn decode(&self, body: &[u8]) -> Result<Values, usize> {
        if body.len() < self.width {
            return Err(body.len());
        }
        if let Some(&at) = self.crlf.iter().find(|&&at| &body[at..at + 2] != b"\r\n") {
            return Err(at);
        }
        // Plain byte reads: nom's number parsers are not inlined across the crate boundary
        // and cost more than the rest of a record together; the width was checked above.
        // `[u8; 4]` from a sub-slice of known length: one 4-byte load, no per-byte gather.
        let f = |at: usize| -> f64 {
            body.get(at..)
                .and_then(|b| b.first_chunk::<4>())
                .map_or(f64::NAN, |b| f64::from(f32::from_le_bytes(*b)))
        };
        let v3 = |at: Option<usize>| at.map_or([0.0; 3], |at| [f(at), f(at + 4), f(at + 8)]);
        let position = DVec3::from_array(v3(self.position));
        let orientation = match self.source {
            Some(Item::Quaternion) => self
                .quaternion
                .map(|at| DQuat::from_xyzw(f(at + 4), f(at + 8), f(at + 12), f(at))),
            Some(Item::Euler) => {
                let [az, el, roll] = v3(self.euler);
                Some(quat_from_euler_zyx_deg(az, el, roll))
            }
            Some(_) => {
                let rows = [v3(self.rows[0]), v3(self.rows[1]), v3(self.rows[2])];
                Some(DQuat::from_mat3(
                    &DMat3::from_cols_array_2d(&rows).transpose(),
                ))
            }
            None => None,
        };
        let mut sane = position.is_finite();
        let orientation = orientation.map(|q| {
            let (q, ok) = sane_orientation(q);
            sane &= ok;
            q
        });
        Ok(Values {
            position,
            orientation,
            sane,
        })
    }
}

/// Where a record's orientation sits, for the clean-stream fast path.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Orientation {
    /// The list has none.
    None,
    /// A quaternion q0 (scalar), q1, q2, q3 at this offset.
    Quaternion(usize),
    /// Azimuth, elevation, roll in degrees at this offset.
    Euler(usize),
}

/// Where the clean-stream fast path finds a record body's numbers and CR LF items.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct Places {
    pub(crate) position: Option<usize>,
    pub(crate) orientation: Orientation,
    pub(crate) crlf: Vec<usize>,
}

impl Plan {
    /// The places of [`decode`](Self::decode)'s numbers, `None` for a matrix list (left to
    /// `decode`, record by record).
    pub(crate) fn places(&self) -> Option<Places> {
        let orientation = match self.source {
            Some(Item::Quaternion) => Orientation::Quaternion(self.quaternion?),
            Some(Item::Euler) => Orientation::Euler(self.euler?),
            Some(_) => return None,
            None => Orientation::None,
        };
        Some(Places {
            position: self.position,
            orientation,
            crlf: self.crlf.clone(),
        })
    }
}

/// `true` when a record of `period` bytes starts at `at`.
pub(crate) fn starts_record(input: &[u8], at: usize, period: usize) -> bool {
    at + period <= input.len() && header(&input[at..]).is_ok()
}

/// Every plausible record period, the best first: the periods at which records chain from
/// the start, ordered by how many bytes (up to 16 records) the chain covers, then shortest.
/// A float that happens to look like a header makes a short false period; its chain breaks
/// soon, the true one's does not.
pub(crate) fn period_candidates(input: &[u8]) -> Vec<usize> {
    let mut out: Vec<(usize, usize)> = (3 + 12..=MAX_PERIOD.min(input.len()))
        .filter_map(|p| {
            let k = (0..16)
                .take_while(|k| starts_record(input, k * p, p))
                .count();
            let whole = k >= 2 || input.len() == p;
            (k >= 1 && whole).then_some((k * p, p))
        })
        .collect();
    out.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)));
    out.into_iter().map(|(_, p)| p).collect()
}

/// The bodies of the records that follow each other from the start at `period`, at most 16.
pub(crate) fn leading_bodies(input: &[u8], period: usize) -> Vec<&[u8]> {
    (0..16)
        .take_while(|k| starts_record(input, k * period, period))
        .map(|k| &input[k * period + 3..(k + 1) * period])
        .collect()
}

/// The layout found past damage: [`period_candidates`] and [`leading_bodies`] look only at
/// the records from the first byte, so a damaged stretch among the first sixteen (or a
/// front cut mid-record) hides the layout. Here, at eight anchors spread through the file,
/// the first offset where four records chain at a period gives up to sixteen sample bodies;
/// the shortest period one of whose samples gives a layout that parses most of every
/// anchor's sampled bodies wins (a damaged record whose header survived spoils its own
/// sample, not the others). `None` when no period does.
pub(crate) fn detect_past_damage(input: &[u8]) -> Option<Layout> {
    const ANCHORS: usize = 8;
    const CHAIN: usize = 4;
    for period in 3 + 12..=MAX_PERIOD {
        let mut samples: Vec<Vec<&[u8]>> = Vec::new();
        for i in 0..ANCHORS {
            let from = input.len() * i / ANCHORS;
            // Two records' worth of offsets: past the anchor's own damage, not through the file.
            let to = (from + 2 * MAX_PERIOD).min(input.len());
            let start = (from..to)
                .find(|&s| (0..CHAIN).all(|k| starts_record(input, s + k * period, period)));
            if let Some(s) = start {
                samples.push(leading_bodies(&input[s..], period));
            }
        }
        let total: usize = samples.iter().map(Vec::len).sum();
        for sample in &samples {
            let Some(layout) = detect_layout(sample) else {
                continue;
            };
            let parsed = samples
                .iter()
                .flatten()
                .filter(|b| layout.body(b).is_ok())
                .count();
            if 2 * parsed > total {
                return Some(layout);
            }
        }
    }
    None
}

/// A float read from 4 bytes.
fn f32_at(b: &[u8], at: usize) -> Option<f32> {
    let w = b.get(at..at + 4)?;
    Some(f32::from_le_bytes([w[0], w[1], w[2], w[3]]))
}

/// Guesses the output list from sample record bodies (all of `period - 3` bytes): a trailing
/// CR LF, at most one space byte, and a number count that fits a known list; quaternions
/// must have unit norm.
pub(crate) fn detect_layout(bodies: &[&[u8]]) -> Option<Layout> {
    let first = bodies.first()?;
    let crlf = bodies.iter().all(|b| b.ends_with(b"\r\n"));
    let len = first.len() - if crlf { 2 } else { 0 };
    let (n, space_at) = match len % 4 {
        0 => (len / 4, None),
        1 => {
            let n = len / 4;
            // The space sits between two numbers; try after each item boundary.
            let at = (0..=n).find(|k| bodies.iter().all(|b| b[4 * k] == b' '))?;
            (n, Some(at))
        }
        _ => return None,
    };
    let body_float = |b: &[u8], i: usize| -> Option<f32> {
        let off = 4 * i + usize::from(space_at.is_some_and(|k| i >= k));
        f32_at(b, off)
    };
    'candidates: for plan in lists_for_count(n) {
        let mut items = Vec::new();
        let mut index = 0;
        for item in *plan {
            if space_at == Some(index) {
                items.push(ListItem {
                    item: Item::Space,
                    extended: false,
                });
            }
            if *item == Item::Quaternion {
                for b in bodies {
                    let norm: f32 = (index..index + 4)
                        .filter_map(|i| body_float(b, i))
                        .map(|v| v * v)
                        .sum();
                    if !(0.9..1.1).contains(&norm) {
                        continue 'candidates;
                    }
                }
            }
            items.push(ListItem {
                item: *item,
                extended: false,
            });
            index += item.values();
        }
        if space_at == Some(index) {
            items.push(ListItem {
                item: Item::Space,
                extended: false,
            });
        }
        if crlf {
            items.push(ListItem {
                item: Item::Crlf,
                extended: false,
            });
        }
        let layout = Layout { items };
        // The guess must parse every sampled record by the grammar.
        if layout.width() == first.len() && bodies.iter().all(|b| layout.body(b).is_ok()) {
            return Some(layout);
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use kokkaku_model::{EulerOrder, quat_from_euler_deg};

    /// The constructed example of formats.md §1.2.b.
    const SPEC: [u8; 29] = [
        0x30, 0x31, 0x20, 0x00, 0x00, 0x20, 0x41, 0x00, 0x00, 0xA0, 0xC0, 0x00, 0x00, 0x20, 0x40,
        0x00, 0x00, 0x34, 0x42, 0x00, 0x00, 0x20, 0xC1, 0x00, 0x00, 0xB4, 0x42, 0x0D, 0x0A,
    ];

    #[test]
    fn the_spec_record_parses() {
        assert_eq!(period_candidates(&SPEC), vec![29]);
        let (body, (station, error)) = header(&SPEC).unwrap();
        assert_eq!((station, error), (1, b' '));
        let layout = detect_layout(&[body]).unwrap();
        assert_eq!(kokkaku_readkit::polhemus::list_text(&layout.items), "2,4,1");
        let (rest, v) = layout.body(body).unwrap();
        assert!(rest.is_empty());
        assert_eq!(v.position, DVec3::new(10.0, -5.0, 2.5));
        let q = quat_from_euler_deg(EulerOrder::Zyx, 45.0, -10.0, 90.0);
        assert!(v.orientation.unwrap().dot(q) > 1.0 - 1e-12);
    }

    #[test]
    fn the_plan_decodes_as_the_grammar_does() {
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        for list in ["2,4,1", "2,11", "2,0,4,1", "2,5,6,7,1", "52,61,16", "2"] {
            let layout =
                Layout::from_list(&kokkaku_readkit::polhemus::parse_list(list).unwrap()).unwrap();
            let plan = Plan::new(&layout);
            for _ in 0..200 {
                let mut body: Vec<u8> = (0..layout.width())
                    .map(|_| {
                        x ^= x << 13;
                        x ^= x >> 7;
                        x ^= x << 17;
                        if x.is_multiple_of(5) {
                            (x >> 8) as u8
                        } else {
                            [0x00, 0x3f, 0x40, 0xbf][(x % 4) as usize]
                        }
                    })
                    .collect();
                if list.ends_with(",1") && !x.is_multiple_of(7) {
                    let n = body.len();
                    body[n - 2..].copy_from_slice(b"\r\n");
                }
                match (layout.body(&body), plan.decode(&body)) {
                    (Ok((_, a)), Ok(b)) => assert_eq!(format!("{a:?}"), format!("{b:?}")),
                    (Err(_), Err(_)) => {}
                    (a, b) => panic!("{list}: grammar {a:?}, plan {b:?}"),
                }
            }
        }
    }

    #[test]
    fn the_quick_header_agrees_with_the_rule() {
        for a in [b'0', b'1', b'x'] {
            for s in 0..=255u8 {
                for e in [0u8, b' ', b'E', 0x7f, 0xff] {
                    let h = [a, s, e, 9];
                    assert_eq!(quick_header(&h), header(&h).ok(), "{h:02x?}");
                }
            }
        }
    }

    #[test]
    fn headers_refuse_other_bytes() {
        assert!(header(b"11 ").is_err());
        assert!(header(b"00 ").is_err());
        assert!(header(b"01\x01").is_err());
        assert_eq!(header(b"0AD").map(|r| r.1), Ok((10, b'D')));
    }

    #[test]
    fn a_space_item_is_found() {
        let mut rec = SPEC[..15].to_vec();
        rec.push(b' ');
        rec.extend_from_slice(&SPEC[15..]);
        assert_eq!(period_candidates(&rec), vec![30]);
        let layout = detect_layout(&[&rec[3..]]).unwrap();
        assert_eq!(
            kokkaku_readkit::polhemus::list_text(&layout.items),
            "2,0,4,1"
        );
    }
}
