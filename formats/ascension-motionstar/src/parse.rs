//! The BirdNet (protocol 3) packet grammar: a 16-byte big-endian header, then for data packets
//! one block per bird; a file is packets one after another, as a logger saves them.
//!
//! ```text
//! file    := packet*
//! packet  := header data{header.size}
//! header  := seq:u16 ms:u16 seconds:u32 type:u8 xtype:u8 protocol:u8(=3) error:u8
//!            ext_error:u16 size:u16                      ; big-endian
//! data    := block*                                      ; type 210 (multi) or 212 (single)
//! block   := addr:u8 nibbles:u8 word{count} buttons?     ; addr bit 7: 2 button bytes follow
//! word    := i16 big-endian                              ; no phasing bits
//! ```

use nom::Parser;
use nom::bytes::complete::take;
use nom::number::complete::{be_u8, be_u16, be_u32};

/// Header length.
pub(crate) const HEADER_LEN: usize = 16;
/// The BirdNet protocol version this grammar reads.
pub(crate) const PROTOCOL: u8 = 3;
/// Packet type of a data packet with several birds.
pub(crate) const DATA_MULTI: u8 = 210;
/// Packet type of a single data packet.
pub(crate) const DATA_SINGLE: u8 = 212;
/// The largest block: POSITION/MATRIX, 12 words.
pub(crate) const MAX_WORDS: usize = 12;

/// A grammar failure: the input where it failed and what was expected there.
pub(crate) type NetError<'a> = kokkaku_readkit::grammar::GrammarError<&'a [u8]>;

/// A grammar rule's result.
pub(crate) type PResult<'a, T> = kokkaku_readkit::grammar::PResult<&'a [u8], T>;

fn fail<'a, T>(rest: &'a [u8], expected: &'static str) -> PResult<'a, T> {
    Err(nom::Err::Error(NetError { rest, expected }))
}

/// The data formats a block may carry: BirdNet's format codes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Format {
    /// 0: no data.
    None,
    /// 1: X, Y, Z.
    Position,
    /// 2: Zang, Yang, Xang.
    Angles,
    /// 3: matrix, column by column.
    Matrix,
    /// 4: X, Y, Z, Zang, Yang, Xang.
    PositionAngles,
    /// 5: X, Y, Z, matrix.
    PositionMatrix,
    /// 7: q0..q3.
    Quaternion,
    /// 8: X, Y, Z, q0..q3.
    PositionQuaternion,
}

impl Format {
    /// The format of a code, if it is one.
    pub(crate) fn from_code(c: u8) -> Option<Format> {
        Some(match c {
            0 => Format::None,
            1 => Format::Position,
            2 => Format::Angles,
            3 => Format::Matrix,
            4 => Format::PositionAngles,
            5 => Format::PositionMatrix,
            7 => Format::Quaternion,
            8 => Format::PositionQuaternion,
            _ => return None,
        })
    }

    /// The format's code.
    pub(crate) fn code(self) -> u8 {
        match self {
            Format::None => 0,
            Format::Position => 1,
            Format::Angles => 2,
            Format::Matrix => 3,
            Format::PositionAngles => 4,
            Format::PositionMatrix => 5,
            Format::Quaternion => 7,
            Format::PositionQuaternion => 8,
        }
    }

    /// Words in a block of this format.
    pub(crate) fn words(self) -> usize {
        match self {
            Format::None => 0,
            Format::Position | Format::Angles => 3,
            Format::Matrix => 9,
            Format::PositionAngles => 6,
            Format::PositionMatrix => 12,
            Format::Quaternion => 4,
            Format::PositionQuaternion => 7,
        }
    }

    /// `true` when the block starts with X, Y, Z.
    pub(crate) fn has_position(self) -> bool {
        matches!(
            self,
            Format::Position
                | Format::PositionAngles
                | Format::PositionMatrix
                | Format::PositionQuaternion
        )
    }

    /// `true` when the block carries an orientation.
    pub(crate) fn has_orientation(self) -> bool {
        !matches!(self, Format::None | Format::Position)
    }

    /// The format's name, as the `mode` parameter spells it.
    pub(crate) fn name(self) -> &'static str {
        match self {
            Format::None => "none",
            Format::Position => "position",
            Format::Angles => "angles",
            Format::Matrix => "matrix",
            Format::PositionAngles => "position-angles",
            Format::PositionMatrix => "position-matrix",
            Format::Quaternion => "quaternion",
            Format::PositionQuaternion => "position-quaternion",
        }
    }

    /// The format a `mode` parameter names.
    pub(crate) fn from_name(s: &str) -> Option<Format> {
        [
            Format::Position,
            Format::Angles,
            Format::Matrix,
            Format::PositionAngles,
            Format::PositionMatrix,
            Format::Quaternion,
            Format::PositionQuaternion,
        ]
        .into_iter()
        .find(|f| f.name() == s.trim())
    }
}

/// Which nibble of a block's second byte holds the format code.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Nibbles {
    /// Format in the high nibble, word count in the low (how VESS parses data packets).
    FormatHigh,
    /// Word count in the high nibble, format in the low (how VESS writes setup packets).
    CountHigh,
}

impl Nibbles {
    /// The byte for a format in this order.
    pub(crate) fn byte(self, f: Format) -> u8 {
        let (code, count) = (f.code(), f.words() as u8);
        match self {
            Nibbles::FormatHigh => (code << 4) | count,
            Nibbles::CountHigh => (count << 4) | code,
        }
    }
}

/// The 16-byte packet header.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Header {
    /// Sequence number.
    pub(crate) sequence: u16,
    /// Milliseconds part of the time.
    pub(crate) milliseconds: u16,
    /// Seconds part of the time.
    pub(crate) seconds: u32,
    /// Packet type (210 data multi, 212 data single, others commands and responses).
    pub(crate) kind: u8,
    /// Extended type.
    pub(crate) xtype: u8,
    /// Protocol version (3).
    pub(crate) protocol: u8,
    /// Error code.
    pub(crate) error: u8,
    /// Extended error code.
    pub(crate) ext_error: u16,
    /// Bytes of data after the header.
    pub(crate) size: u16,
}

impl Header {
    /// `true` for a data packet.
    pub(crate) fn is_data(&self) -> bool {
        matches!(self.kind, DATA_MULTI | DATA_SINGLE)
    }

    /// The packet time in seconds.
    pub(crate) fn time(&self) -> f64 {
        f64::from(self.seconds) + f64::from(self.milliseconds) / 1000.0
    }
}

/// Packet types the reader knows besides data: wake-up, status, run and stop commands and
/// their responses, the data acknowledgement.
fn known_kind(k: u8) -> bool {
    matches!(k, 10..=30 | 100..=120 | 200..=215)
}

/// `header := seq ms seconds type xtype protocol error ext_error size` (big-endian), with the
/// protocol byte and the packet type checked.
pub(crate) fn header(input: &[u8]) -> PResult<'_, Header> {
    let (rest, (sequence, milliseconds, seconds, kind, xtype, protocol, error, ext_error, size)) =
        (
            be_u16, be_u16, be_u32, be_u8, be_u8, be_u8, be_u8, be_u16, be_u16,
        )
            .parse(input)?;
    if protocol != PROTOCOL {
        return fail(&input[10..], "protocol byte 3 (BirdNet v3)");
    }
    if !known_kind(kind) {
        return fail(&input[8..], "a BirdNet packet type (210 or 212 for data)");
    }
    Ok((
        rest,
        Header {
            sequence,
            milliseconds,
            seconds,
            kind,
            xtype,
            protocol,
            error,
            ext_error,
            size,
        },
    ))
}

/// One bird's data.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Block {
    /// FBB address.
    pub(crate) address: u8,
    /// Data format.
    pub(crate) format: Format,
    /// Which nibble held the format.
    pub(crate) nibbles: Nibbles,
    /// Words in counts.
    pub(crate) words: [i16; MAX_WORDS],
    /// Button bytes (0 when absent).
    pub(crate) buttons: [u8; 2],
}

/// The format and order of a block's second byte: the nibble pair whose format code has that
/// many words. Both orders are tried; they never both fit.
fn nibbles(b: u8) -> Option<(Format, Nibbles)> {
    let (hi, lo) = (b >> 4, b & 0x0f);
    if let Some(f) = Format::from_code(hi).filter(|f| f.words() == usize::from(lo)) {
        return Some((f, Nibbles::FormatHigh));
    }
    Format::from_code(lo)
        .filter(|f| f.words() == usize::from(hi))
        .map(|f| (f, Nibbles::CountHigh))
}

/// [`block`] without nom's bookkeeping, for the common case: `Some` exactly when the rule
/// succeeds, with the same block (a test holds them equal); the rule then names any fault.
#[inline]
fn quick_block(input: &[u8]) -> Option<(&[u8], Block)> {
    let [addr, fmt, rest @ ..] = input else {
        return None;
    };
    let (format, order) = nibbles(*fmt)?;
    let n = format.words();
    let buttons = usize::from(addr & 0x80 != 0) * 2;
    if rest.len() < 2 * n + buttons {
        return None;
    }
    let mut words = [0i16; MAX_WORDS];
    for (w, pair) in words.iter_mut().zip(rest[..2 * n].chunks_exact(2)) {
        *w = i16::from_be_bytes([pair[0], pair[1]]);
    }
    let b = if buttons == 2 {
        [rest[2 * n], rest[2 * n + 1]]
    } else {
        [0; 2]
    };
    Some((
        &rest[2 * n + buttons..],
        Block {
            address: addr & 0x7f,
            format,
            nibbles: order,
            words,
            buttons: b,
        },
    ))
}

/// `block := addr nibbles word{count} buttons?`: the quick decoder, or the rule where it
/// declines (which says what is wrong).
pub(crate) fn block(input: &[u8]) -> PResult<'_, Block> {
    quick_block(input).map_or_else(|| block_rule(input), Ok)
}

/// `block := addr nibbles word{count} buttons?`, the grammar rule.
fn block_rule(input: &[u8]) -> PResult<'_, Block> {
    let (rest, (addr, fmt)) = (be_u8, be_u8).parse(input)?;
    let Some((format, order)) = nibbles(fmt) else {
        return fail(
            &input[1..],
            "a format code and its word count (1/3, 2/3, 3/9, 4/6, 5/12, 7/4 or 8/7, in either \
             nibble order)",
        );
    };
    let (mut rest, data) = take(format.words() * 2).parse(rest)?;
    let mut words = [0i16; MAX_WORDS];
    for (w, pair) in words.iter_mut().zip(data.chunks_exact(2)) {
        *w = i16::from_be_bytes([pair[0], pair[1]]);
    }
    let mut buttons = [0; 2];
    if addr & 0x80 != 0 {
        let (r, b) = take(2usize).parse(rest)?;
        buttons = [b[0], b[1]];
        rest = r;
    }
    Ok((
        rest,
        Block {
            address: addr & 0x7f,
            format,
            nibbles: order,
            words,
            buttons,
        },
    ))
}

/// `packet := header data{size}`; a data packet's blocks must fill its data exactly. Blocks
/// are appended to `blocks`.
pub(crate) fn packet<'a>(input: &'a [u8], blocks: &mut Vec<Block>) -> PResult<'a, Header> {
    let (rest, h) = header(input)?;
    let Ok((rest, mut data)) = take::<_, _, NetError<'a>>(usize::from(h.size)).parse(rest) else {
        return fail(rest, "as many data bytes as the header's size field");
    };
    if h.is_data() {
        let start = blocks.len();
        while !data.is_empty() {
            match block(data) {
                Ok((r, b)) => {
                    blocks.push(b);
                    data = r;
                }
                Err(e) => {
                    blocks.truncate(start);
                    return Err(e.map(|mut e| {
                        if e.expected.is_empty() {
                            e.expected = "a bird block that ends within the packet's data";
                        }
                        e
                    }));
                }
            }
        }
    }
    Ok((rest, h))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header_bytes(kind: u8, size: u16) -> Vec<u8> {
        let mut h = vec![0, 7, 0, 10, 0, 0, 0, 42, kind, 0, 3, 0, 0, 0];
        h.extend_from_slice(&size.to_be_bytes());
        h
    }

    #[test]
    fn header_reads_big_endian_fields() {
        let bytes = header_bytes(210, 16);
        let (rest, h) = header(&bytes).unwrap();
        assert!(rest.is_empty());
        assert_eq!(
            (h.sequence, h.milliseconds, h.seconds, h.size),
            (7, 10, 42, 16)
        );
        assert!((h.time() - 42.01).abs() < 1e-9);
        let mut bad = bytes.clone();
        bad[10] = 2;
        assert!(header(&bad).is_err());
    }

    #[test]
    fn nibbles_accept_both_orders_and_refuse_mismatches() {
        assert_eq!(nibbles(0x43), None); // position/angles needs 6 words
        assert_eq!(
            nibbles(0x46),
            Some((Format::PositionAngles, Nibbles::FormatHigh))
        );
        assert_eq!(
            nibbles(0x64),
            Some((Format::PositionAngles, Nibbles::CountHigh))
        );
        assert_eq!(
            nibbles(0x87),
            Some((Format::PositionQuaternion, Nibbles::FormatHigh))
        );
        assert_eq!(
            nibbles(0x78),
            Some((Format::PositionQuaternion, Nibbles::CountHigh))
        );
        assert_eq!(nibbles(0x00), Some((Format::None, Nibbles::FormatHigh)));
    }

    #[test]
    fn block_reads_words_and_buttons() {
        let bytes = [0x83, 0x13, 0x01, 0x00, 0xFF, 0xFF, 0x00, 0x02, 0x10, 0x00];
        let (rest, b) = block(&bytes).unwrap();
        assert!(rest.is_empty());
        assert_eq!(b.address, 3);
        assert_eq!(&b.words[..3], &[256, -1, 2]);
        assert_eq!(b.buttons, [0x10, 0]);
        assert!(block(&bytes[..6]).is_err());
    }

    #[test]
    fn packet_blocks_must_fill_the_data() {
        let mut bytes = header_bytes(210, 9);
        bytes.extend_from_slice(&[0x01, 0x13, 0, 1, 0, 2, 0, 3, 0xAA]);
        let mut blocks = Vec::new();
        assert!(packet(&bytes, &mut blocks).is_err());
        assert!(blocks.is_empty());
        let mut ok = header_bytes(210, 8);
        ok.extend_from_slice(&[0x01, 0x13, 0, 1, 0, 2, 0, 3]);
        let (rest, h) = packet(&ok, &mut blocks).unwrap();
        assert!(rest.is_empty() && h.is_data() && blocks.len() == 1);
    }

    #[test]
    fn the_quick_block_agrees_with_the_rule() {
        let mut x = 0x2545_f491_4f6c_dd1du64;
        let mut ok = 0;
        for _ in 0..20_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let len = (x % 30) as usize;
            let mut b: Vec<u8> = (0..len)
                .map(|i| (x >> (i % 8 * 8)) as u8 ^ i as u8)
                .collect();
            if len > 1 {
                // Mostly valid format bytes, both nibble orders.
                b[1] = [
                    0x13, 0x31, 0x23, 0x39, 0x46, 0x5c, 0x74, 0x87, 0x47, 0x78, b[1],
                ][(x >> 40) as usize % 11];
            }
            let quick = quick_block(&b);
            let rule = block_rule(&b).ok();
            ok += usize::from(rule.is_some());
            assert_eq!(quick, rule, "{b:02x?}");
        }
        assert!(ok > 2000, "{ok} blocks parsed");
    }
}
