//! The LIBERTY / PATRIOT binary record grammar, one function per rule.
//!
//! `record := header payload`, the header 8 bytes (preamble, station, command, error,
//! reserved, size), the payload the items of the station's output list as little-endian
//! IEEE floats and unsigned integers.

use glam::{DQuat, DVec3};
use kokkaku_readkit::polhemus::sane_orientation;
use kokkaku_readkit::rotation::quat_from_euler_zyx_deg;
use nom::Parser;
use nom::bytes::complete::take;
use nom::combinator::verify;
use nom::error::context;
use nom::number::complete::{le_f32, le_u16, le_u32, u8 as byte};

use crate::error::PResult;

/// The two-letter preambles: LIBERTY, PATRIOT, LIBERTY LATUS, MINUTEMAN, PATRIOT LATUS,
/// and FASTRAK through the PDI library.
pub(crate) const PREAMBLES: [&[u8; 2]; 6] = [b"LY", b"PA", b"LU", b"MM", b"PL", b"FT"];

/// Highest station number accepted (LIBERTY 240/16).
pub(crate) const MAX_STATION: u8 = 16;

/// The 8-byte record header.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Header {
    pub(crate) preamble: [u8; 2],
    pub(crate) station: u8,
    pub(crate) command: u8,
    pub(crate) error: u8,
    pub(crate) size: u16,
}

/// `header := preamble station command error reserved size:u16le`
pub(crate) fn header(input: &[u8]) -> PResult<'_, Header> {
    let preamble = context(
        "a preamble LY, PA, LU, MM, PL or FT",
        verify(take(2usize), |p: &[u8]| {
            PREAMBLES.iter().any(|q| q[..] == *p)
        }),
    );
    let station = context(
        "a station number 1-16",
        verify(byte, |s| (1..=MAX_STATION).contains(s)),
    );
    let (rest, (p, station, command, error, _, size)) = (
        preamble,
        station,
        context("a command byte", byte),
        context("an error byte", byte),
        context("a reserved byte", byte),
        context("a response size", le_u16),
    )
        .parse(input)?;
    Ok((
        rest,
        Header {
            preamble: [p[0], p[1]],
            station,
            command,
            error,
            size,
        },
    ))
}

/// The fast path of [`header`] for a good header (`None` where the rule would fail, and the
/// rule then names the fault): a long take is nearly all good headers.
pub(crate) fn quick_header(input: &[u8]) -> Option<Header> {
    let h: &[u8; 8] = input.get(..8)?.try_into().ok()?;
    let preamble = [h[0], h[1]];
    (PREAMBLES.contains(&&preamble) && (1..=MAX_STATION).contains(&h[2])).then_some(Header {
        preamble,
        station: h[2],
        command: h[3],
        error: h[4],
        size: u16::from_le_bytes([h[6], h[7]]),
    })
}

/// One output-list item of the payload.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Item {
    /// 0: one space (a record-end check).
    Space,
    /// 1: CR LF.
    Crlf,
    /// 2: x, y, z position, 3 floats.
    Position,
    /// 4: azimuth, elevation, roll in degrees, 3 floats (**UNCONFIRMED** code on LIBERTY).
    Euler,
    /// 7: quaternion w, x, y, z, 4 floats.
    Quaternion,
    /// 8: timestamp, milliseconds, u32.
    Timestamp,
    /// 10: stylus buttons, u32.
    Buttons,
}

impl Item {
    /// The item of an output-list code.
    pub(crate) fn from_code(code: u32) -> Option<Item> {
        Some(match code {
            0 => Item::Space,
            1 => Item::Crlf,
            2 => Item::Position,
            4 => Item::Euler,
            7 => Item::Quaternion,
            8 => Item::Timestamp,
            10 => Item::Buttons,
            _ => return None,
        })
    }

    /// Its code.
    pub(crate) fn code(self) -> u32 {
        match self {
            Item::Space => 0,
            Item::Crlf => 1,
            Item::Position => 2,
            Item::Euler => 4,
            Item::Quaternion => 7,
            Item::Timestamp => 8,
            Item::Buttons => 10,
        }
    }

    /// Bytes in the payload.
    pub(crate) fn width(self) -> usize {
        match self {
            Item::Space => 1,
            Item::Crlf => 2,
            Item::Position | Item::Euler => 12,
            Item::Quaternion => 16,
            Item::Timestamp | Item::Buttons => 4,
        }
    }
}

/// Parses `2,7,8,0`.
pub(crate) fn parse_list(text: &str) -> Result<Vec<Item>, String> {
    let mut out = Vec::new();
    for w in text.split([',', ' ', ';']).filter(|w| !w.is_empty()) {
        let code: u32 = w
            .parse()
            .map_err(|_| format!("output list item `{w}` is not a number"))?;
        out.push(
            Item::from_code(code)
                .ok_or_else(|| format!("output list item {code} is not one this reader knows"))?,
        );
    }
    if !out.contains(&Item::Position) {
        return Err("the output list has no position item (2)".into());
    }
    Ok(out)
}

/// The list as text.
pub(crate) fn list_text(list: &[Item]) -> String {
    list.iter()
        .map(|i| i.code().to_string())
        .collect::<Vec<_>>()
        .join(",")
}

/// Bytes a list takes.
pub(crate) fn list_width(list: &[Item]) -> usize {
    list.iter().map(|i| i.width()).sum()
}

/// What one payload says, in the device's frame.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Payload {
    pub(crate) position: DVec3,
    pub(crate) orientation: Option<DQuat>,
    pub(crate) timestamp: Option<u32>,
    /// `false` for a non-finite number or a degenerate quaternion.
    pub(crate) sane: bool,
}

/// Three little-endian floats.
fn vec3(input: &[u8]) -> PResult<'_, DVec3> {
    let (rest, (x, y, z)) = (le_f32, le_f32, le_f32).parse(input)?;
    Ok((rest, DVec3::new(f64::from(x), f64::from(y), f64::from(z))))
}

/// `payload := item*` for the station's list.
pub(crate) fn payload<'a>(list: &[Item], input: &'a [u8]) -> PResult<'a, Payload> {
    let mut rest = input;
    let mut out = Payload {
        position: DVec3::ZERO,
        orientation: None,
        timestamp: None,
        sane: true,
    };
    for item in list {
        match item {
            Item::Position => {
                let (r, p) = context("a position (3 floats)", vec3).parse(rest)?;
                out.position = p;
                rest = r;
            }
            Item::Euler => {
                let (r, a) = context("Euler angles (3 floats)", vec3).parse(rest)?;
                if out.orientation.is_none() {
                    out.orientation = Some(quat_from_euler_zyx_deg(a.x, a.y, a.z));
                }
                rest = r;
            }
            Item::Quaternion => {
                let (r, (w, x, y, z)) =
                    context("a quaternion (4 floats)", (le_f32, le_f32, le_f32, le_f32))
                        .parse(rest)?;
                let q = DQuat::from_xyzw(f64::from(x), f64::from(y), f64::from(z), f64::from(w));
                out.orientation = Some(q);
                rest = r;
            }
            Item::Timestamp => {
                let (r, t) = context("a timestamp (u32)", le_u32).parse(rest)?;
                out.timestamp = Some(t);
                rest = r;
            }
            Item::Buttons => {
                let (r, _) = context("stylus buttons (u32)", le_u32).parse(rest)?;
                rest = r;
            }
            Item::Space | Item::Crlf => {
                let (r, _) = context("a record end", take(item.width())).parse(rest)?;
                rest = r;
            }
        }
    }
    out.sane = out.position.is_finite();
    if let Some(q) = out.orientation {
        let (q, ok) = sane_orientation(q);
        out.orientation = Some(q);
        out.sane &= ok;
    }
    Ok((rest, out))
}

/// A list compiled to byte offsets: the payload decoded at fixed places instead of walking
/// the items through the grammar, for long takes. Gives what [`payload`] gives (a test
/// checks it on random bytes).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Plan {
    width: usize,
    pub(crate) position: Option<usize>,
    pub(crate) quaternion: Option<usize>,
    pub(crate) euler: Option<usize>,
    pub(crate) timestamp: Option<usize>,
}

impl Plan {
    /// The offsets of a list's items.
    pub(crate) fn new(list: &[Item]) -> Plan {
        let mut plan = Plan {
            width: 0,
            position: None,
            quaternion: None,
            euler: None,
            timestamp: None,
        };
        for item in list {
            let at = Some(plan.width);
            // The same precedence as `payload`: the last position, quaternion and timestamp
            // win, the first Euler angles count only without a quaternion.
            match item {
                Item::Position => plan.position = at,
                Item::Quaternion => plan.quaternion = at,
                Item::Euler => plan.euler = plan.euler.or(at),
                Item::Timestamp => plan.timestamp = at,
                Item::Buttons | Item::Space | Item::Crlf => {}
            }
            plan.width += item.width();
        }
        plan
    }

    /// Bytes the list takes.
    pub(crate) fn width(&self) -> usize {
        self.width
    }

    /// Decodes a payload of at least [`width`](Self::width) bytes.
    /// Inlined into the record loop: returned through memory, the payload was stored as
    /// scalars and reloaded as vectors, a store-forwarding stall on every record.
    #[inline]
    pub(crate) fn decode(&self, body: &[u8]) -> Option<Payload> {
        if body.len() < self.width {
            return None;
        }
        // Plain byte reads: nom's number parsers are not inlined across the crate boundary
        // and cost more than the rest of a record together; the width was checked above.
        let f = |at: usize| -> Option<f64> {
            let b = body.get(at..at + 4)?;
            Some(f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])))
        };
        let v3 = |at: usize| -> Option<DVec3> { Some(DVec3::new(f(at)?, f(at + 4)?, f(at + 8)?)) };
        let position = match self.position {
            Some(at) => v3(at)?,
            None => DVec3::ZERO,
        };
        let orientation = match (self.quaternion, self.euler) {
            (Some(at), _) => Some(DQuat::from_xyzw(
                f(at + 4)?,
                f(at + 8)?,
                f(at + 12)?,
                f(at)?,
            )),
            (None, Some(at)) => {
                let a = v3(at)?;
                Some(quat_from_euler_zyx_deg(a.x, a.y, a.z))
            }
            (None, None) => None,
        };
        let timestamp = match self.timestamp {
            Some(at) => {
                let b = body.get(at..at + 4)?;
                Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            }
            None => None,
        };
        let mut out = Payload {
            position,
            orientation,
            timestamp,
            sane: position.is_finite(),
        };
        if let Some(q) = out.orientation {
            let (q, ok) = sane_orientation(q);
            out.orientation = Some(q);
            out.sane &= ok;
        }
        Some(out)
    }
}

/// Guesses the output list from a payload: position, then a quaternion if the next four
/// floats have unit norm or else Euler angles, then a timestamp and buttons (u32 each), then
/// a trailing space and CR LF.
pub(crate) fn detect_list(bytes: &[u8]) -> Option<Vec<Item>> {
    let mut end = bytes.len();
    let mut tail = Vec::new();
    if bytes[..end].ends_with(b"\r\n") {
        end -= 2;
        tail.push(Item::Crlf);
    }
    if bytes[..end].ends_with(b" ") {
        end -= 1;
        tail.push(Item::Space);
    }
    tail.reverse();
    let body = &bytes[..end];
    if body.len() < 12 {
        return None;
    }
    let mut list = vec![Item::Position];
    let mut rest = &body[12..];
    let floats = |b: &[u8], n: usize| -> Option<Vec<f32>> {
        (b.len() >= 4 * n).then(|| {
            (0..n)
                .map(|i| f32::from_le_bytes([b[4 * i], b[4 * i + 1], b[4 * i + 2], b[4 * i + 3]]))
                .collect()
        })
    };
    let unit = floats(rest, 4).is_some_and(|q| {
        let n: f32 = q.iter().map(|v| v * v).sum();
        (0.9..1.1).contains(&n)
    });
    if unit && matches!(rest.len(), 16 | 20 | 24) {
        list.push(Item::Quaternion);
        rest = &rest[16..];
    } else if matches!(rest.len(), 12 | 16 | 20) {
        list.push(Item::Euler);
        rest = &rest[12..];
    }
    match rest.len() {
        0 => {}
        4 => list.push(Item::Timestamp),
        8 => list.extend([Item::Timestamp, Item::Buttons]),
        _ => return None,
    }
    list.extend(tail);
    // The guess must parse the whole payload by the grammar.
    payload(&list, bytes)
        .ok()
        .filter(|(rest, _)| rest.is_empty())
        .map(|_| list)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The constructed example of formats.md §1.3.a.
    const SPEC: [u8; 37] = [
        0x4C, 0x59, 0x01, 0x50, 0x00, 0x00, 0x1D, 0x00, 0x00, 0x00, 0x48, 0x41, 0x00, 0x00, 0x50,
        0xC0, 0x00, 0x00, 0x00, 0x41, 0x00, 0x00, 0x80, 0x3F, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
        0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x20,
    ];

    #[test]
    fn the_spec_record_parses() {
        let (rest, h) = header(&SPEC).unwrap();
        assert_eq!(
            (h.preamble, h.station, h.command, h.error, h.size),
            (*b"LY", 1, b'P', 0, 29)
        );
        let list = detect_list(rest).unwrap();
        assert_eq!(list_text(&list), "2,7,0");
        let (left, p) = payload(&list, rest).unwrap();
        assert!(left.is_empty());
        assert_eq!(p.position, DVec3::new(12.5, -3.25, 8.0));
        assert_eq!(p.orientation, Some(DQuat::IDENTITY));
    }

    #[test]
    fn the_quick_header_agrees_with_the_rule() {
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        for n in 0..5000 {
            let mut h = SPEC[..8].to_vec();
            for b in h.iter_mut().skip(n % 4) {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                if x.is_multiple_of(3) {
                    *b = x as u8;
                }
            }
            assert_eq!(
                quick_header(&h),
                header(&h).ok().map(|(_, h)| h),
                "{h:02x?}"
            );
        }
        assert_eq!(quick_header(&SPEC[..7]), None);
    }

    #[test]
    fn headers_refuse_other_bytes() {
        assert!(header(b"XY\x01P\0\0\x1d\0").is_err());
        assert!(header(b"LY\x00P\0\0\x1d\0").is_err());
        assert!(header(b"LY\x11P\0\0\x1d\0").is_err());
        assert!(header(b"LY\x01P\0\0\x1d").is_err());
    }

    #[test]
    fn the_plan_decodes_as_the_grammar_does() {
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        for list in ["2,7,8,0", "2,4", "4,2,7,10,1", "7,2,4,8", "2"] {
            let list = parse_list(list).unwrap();
            let plan = Plan::new(&list);
            for _ in 0..200 {
                let body: Vec<u8> = (0..plan.width())
                    .map(|_| {
                        x ^= x << 13;
                        x ^= x >> 7;
                        x ^= x << 17;
                        // Mostly small floats, sometimes anything.
                        if x.is_multiple_of(5) {
                            (x >> 8) as u8
                        } else {
                            [0x00, 0x3f, 0x40, 0xbf][(x % 4) as usize]
                        }
                    })
                    .collect();
                let (_, a) = payload(&list, &body).unwrap();
                let b = plan.decode(&body).unwrap();
                assert_eq!(format!("{a:?}"), format!("{b:?}"));
            }
            assert!(plan.decode(&vec![0; plan.width() - 1]).is_none());
        }
    }

    #[test]
    fn lists_parse() {
        assert_eq!(list_text(&parse_list("2,7,8,0").unwrap()), "2,7,8,0");
        assert_eq!(list_width(&parse_list("2,7,8,0").unwrap()), 33);
        assert!(parse_list("7").is_err());
        assert!(parse_list("2,99").is_err());
    }
}
