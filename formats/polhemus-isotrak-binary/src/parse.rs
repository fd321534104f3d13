//! The ISOTRAK / 3SPACE 16-bit binary record grammar, one function per rule.
//!
//! A record is 17 logical bytes sent as 20 wire bytes: groups of 7 data bytes with their
//! high bits stripped, each followed by one byte carrying those high bits (bit j for data
//! byte j), the last group 3 data bytes long. Only the first wire byte of a record has bit 7
//! set: the sync marker.

use nom::Parser;
use nom::bytes::complete::take;
use nom::combinator::verify;
use nom::error::context;
use nom::number::complete::{le_i16, u8 as byte};

use crate::error::PResult;

/// Bytes of a record on the wire.
pub(crate) const WIRE: usize = 20;
/// Bytes of a record after unpacking.
pub(crate) const LOGICAL: usize = 17;

/// A station character: `1`–`9`, then `A`–`F` for 10–15.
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

/// `wire_record := sync_byte seven_bit_byte{19}`: the 20 wire bytes of one record.
pub(crate) fn wire_record(input: &[u8]) -> PResult<'_, &[u8]> {
    let (rest, (_, tail)) = (
        context("a sync byte (bit 7 set)", verify(byte, |b| b & 0x80 != 0)),
        context(
            "19 bytes with bit 7 clear",
            verify(take(WIRE - 1), |t: &[u8]| t.iter().all(|b| b & 0x80 == 0)),
        ),
    )
        .parse(input)?;
    let _ = tail;
    Ok((rest, &input[..WIRE]))
}

/// The 17 logical bytes of 20 wire bytes: each data byte gets back its high bit from the
/// group's last byte (the sync bit of byte 0 is dropped, it is not data).
pub(crate) fn unpack(wire: &[u8]) -> [u8; LOGICAL] {
    if let Some(w) = wire.first_chunk::<WIRE>() {
        return unpack_wire(w);
    }
    let mut out = [0u8; LOGICAL];
    let mut k = 0;
    for group in wire.chunks(8) {
        let (data, hi) = group.split_at(group.len() - 1);
        for (j, d) in data.iter().enumerate() {
            if k < LOGICAL {
                out[k] = (d & 0x7f) | (((hi[0] >> j) & 1) << 7);
                k += 1;
            }
        }
    }
    out
}

/// [`unpack`] of a whole wire record, eight bytes at a time (the hot loop of the reader): a
/// group's 7 data bytes keep their low 7 bits, and one multiplication spreads the group's
/// high-bit byte so that its bit j lands on bit 7 of data byte j. The products of the
/// multiplication fall on distinct bits (j + 7k + 7 = 8m + 7 only for k = j), so nothing
/// carries.
#[inline]
fn unpack_wire(w: &[u8; WIRE]) -> [u8; LOGICAL] {
    let (a, b, c) = unpack_groups(w);
    let mut out = [0u8; LOGICAL];
    out[..7].copy_from_slice(&a.to_le_bytes()[..7]);
    out[7..14].copy_from_slice(&b.to_le_bytes()[..7]);
    out[14..].copy_from_slice(&c.to_le_bytes()[..3]);
    out
}

/// The logical bytes 0..7, 7..14 and 14..17 of a wire record as little-endian integers.
#[inline]
fn unpack_groups(w: &[u8; WIRE]) -> (u64, u64, u32) {
    const SPREAD: u64 = 0x2_0408_1020_4080; // Σ 2^(7k+7), k = 0..6
    const LOW7: u64 = 0x007f_7f7f_7f7f_7f7f;
    const BIT7: u64 = 0x0080_8080_8080_8080;
    let group = |g: u64| (g & LOW7) | (((g >> 56) & 0x7f).wrapping_mul(SPREAD) & BIT7);
    let [a, b] = [0, 8].map(|at| {
        let mut bytes = [0u8; 8];
        bytes.copy_from_slice(&w[at..at + 8]);
        group(u64::from_le_bytes(bytes))
    });
    let t = u32::from_le_bytes([w[16], w[17], w[18], w[19]]);
    // The last group: 3 data bytes and their high-bit byte, the same spread over 3 bits.
    let c = (t & 0x007f_7f7f) | (((t >> 24) & 0x07).wrapping_mul(0x0020_4080) & 0x0080_8080);
    (a, b, c)
}

/// The 20 wire bytes of 17 logical bytes (the inverse of [`unpack`], sync bit set).
pub(crate) fn pack(logical: &[u8; LOGICAL]) -> [u8; WIRE] {
    let mut out = [0u8; WIRE];
    let mut w = 0;
    for group in logical.chunks(7) {
        let mut hi = 0u8;
        for (j, d) in group.iter().enumerate() {
            out[w] = d & 0x7f;
            hi |= (d >> 7) << j;
            w += 1;
        }
        out[w] = hi;
        w += 1;
    }
    out[0] |= 0x80;
    out
}

/// One unpacked record.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct Record {
    pub(crate) station: u8,
    pub(crate) status: u8,
    /// x, y, z in counts.
    pub(crate) position: [i16; 3],
    /// q0 (scalar), q1, q2, q3 in counts.
    pub(crate) quaternion: [i16; 4],
}

/// `logical_record := "0" station status x:i16le y z q0 q1 q2 q3`
pub(crate) fn logical_record(input: &[u8]) -> PResult<'_, Record> {
    let (rest, (_, station, status, x, y, z, q0, q1, q2, q3)) = (
        context("record type `0`", verify(byte, |b| *b == b'0')),
        context(
            "a station `1`-`9` or `A`-`F`",
            verify(byte, |b| station_number(*b).is_some()),
        ),
        context("a status byte", byte),
        le_i16,
        le_i16,
        le_i16,
        le_i16,
        le_i16,
        le_i16,
        le_i16,
    )
        .parse(input)?;
    Ok((
        rest,
        Record {
            station: station_number(station).unwrap_or(1),
            status,
            position: [x, y, z],
            quaternion: [q0, q1, q2, q3],
        },
    ))
}

/// The fast path of [`wire_record`] + [`unpack`] + [`logical_record`] for a good record:
/// `None` when any rule would fail, and the rules then name the fault. Checks the high bits
/// eight bytes at a time; a long take is nearly all good records.
#[inline]
pub(crate) fn decode(input: &[u8]) -> Option<Record> {
    let w: &[u8; WIRE] = input.get(..WIRE)?.try_into().ok()?;
    let word = |i: usize| {
        u64::from_le_bytes([
            w[i],
            w[i + 1],
            w[i + 2],
            w[i + 3],
            w[i + 4],
            w[i + 5],
            w[i + 6],
            w[i + 7],
        ])
    };
    let high = 0x8080_8080_8080_8080u64;
    let tail = u32::from_le_bytes([w[16], w[17], w[18], w[19]]);
    if word(0) & high != 0x80 || word(8) & high != 0 || tail & 0x8080_8080 != 0 {
        return None;
    }
    // The fields straight from the unpacked integers: going through a byte array, the
    // record's bytes were stored one by one and reloaded as words, a store-forwarding stall.
    let (a, b, c) = unpack_groups(w);
    if a as u8 != b'0' {
        return None;
    }
    let station = station_number((a >> 8) as u8)?;
    let i = |v: u64| (v as u16).cast_signed();
    Some(Record {
        station,
        status: (a >> 16) as u8,
        position: [i(a >> 24), i(a >> 40), i(b)],
        quaternion: [
            i(b >> 16),
            i(b >> 32),
            i((b >> 48) & 0xff | u64::from(c & 0xff) << 8),
            i(u64::from(c >> 8)),
        ],
    })
}

/// The first two logical bytes of a record of `station` as [`decode_expecting`] wants them:
/// `0` and the station's (upper-case) character.
pub(crate) fn head(station: u8) -> Option<u16> {
    station_char(station).map(|c| u16::from_le_bytes([b'0', c]))
}

/// [`decode`] for a record expected to start with `head` (see [`head`]): `Some` only for a
/// good record of that station written with that character, and then exactly what
/// [`decode`] gives. One branch for the high bits and one for the two header bytes, for the
/// reader's whole-frame path, which knows the station to come; anything else (a lower-case
/// station letter included) is left to [`decode`] and the rules.
#[inline]
pub(crate) fn decode_expecting(w: &[u8; WIRE], head: u16) -> Option<Record> {
    let word = |i: usize| {
        let mut b = [0u8; 8];
        b.copy_from_slice(&w[i..i + 8]);
        u64::from_le_bytes(b)
    };
    let high = 0x8080_8080_8080_8080u64;
    let tail = u32::from_le_bytes([w[16], w[17], w[18], w[19]]);
    if ((word(0) & high) ^ 0x80) | (word(8) & high) | u64::from(tail & 0x8080_8080) != 0 {
        return None;
    }
    let (a, b, c) = unpack_groups(w);
    if a as u16 != head {
        return None;
    }
    let i = |v: u64| (v as u16).cast_signed();
    Some(Record {
        station: station_number((a >> 8) as u8).unwrap_or(0),
        status: (a >> 16) as u8,
        position: [i(a >> 24), i(a >> 40), i(b)],
        quaternion: [
            i(b >> 16),
            i(b >> 32),
            i((b >> 48) & 0xff | u64::from(c & 0xff) << 8),
            i(u64::from(c >> 8)),
        ],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The constructed example of formats.md §1.1.b.
    const WIRE_SPEC: [u8; 20] = [
        0xB0, 0x31, 0x20, 0x16, 0x17, 0x4E, 0x78, 0x40, 0x64, 0x0F, 0x7F, 0x7F, 0x00, 0x00, 0x00,
        0x04, 0x00, 0x00, 0x00, 0x00,
    ];
    const LOGICAL_SPEC: [u8; 17] = [
        0x30, 0x31, 0x20, 0x16, 0x17, 0x4E, 0xF8, 0x64, 0x0F, 0xFF, 0x7F, 0x00, 0x00, 0x00, 0x00,
        0x00, 0x00,
    ];

    #[test]
    fn the_spec_record_unpacks_and_packs() {
        let (rest, w) = wire_record(&WIRE_SPEC).unwrap();
        assert!(rest.is_empty());
        assert_eq!(unpack(w), LOGICAL_SPEC);
        assert_eq!(pack(&LOGICAL_SPEC), WIRE_SPEC);
        let (_, r) = logical_record(&LOGICAL_SPEC).unwrap();
        assert_eq!(r.station, 1);
        assert_eq!(r.position, [5910, -1970, 3940]);
        assert_eq!(r.quaternion, [32767, 0, 0, 0]);
    }

    #[test]
    fn wire_records_need_the_sync_bit_alone() {
        assert!(wire_record(&WIRE_SPEC[1..]).is_err());
        let mut bad = WIRE_SPEC;
        bad[5] |= 0x80;
        assert!(wire_record(&bad).is_err());
        assert!(wire_record(&WIRE_SPEC[..19]).is_err());
    }

    #[test]
    fn the_fast_path_agrees_with_the_rules() {
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        for n in 0..2000 {
            let mut l = LOGICAL_SPEC;
            for b in l.iter_mut().skip(if n % 3 == 0 { 0 } else { 3 }) {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                *b = x as u8;
            }
            let mut w = pack(&l);
            if n % 5 == 0 {
                w[(x % 20) as usize] ^= 0x80;
            }
            let by_rules = wire_record(&w)
                .ok()
                .and_then(|(_, w)| logical_record(&unpack(w)).ok().map(|(_, r)| r));
            assert_eq!(decode(&w), by_rules, "{w:02x?}");
        }
    }

    #[test]
    fn decode_expecting_a_station_is_decode_of_that_station() {
        let mut x = 0x2545_f491_4f6c_dd1du64;
        let mut taken = 0;
        for n in 0..40_000 {
            let mut logical = [0u8; LOGICAL];
            for b in &mut logical {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                *b = (x >> 29) as u8;
            }
            logical[0] = if x.is_multiple_of(11) { b'1' } else { b'0' };
            logical[1] = b"123456789ABCDEFabcdefx"[(x >> 50) as usize % 22];
            let mut wire = pack(&logical);
            if n % 7 == 0 {
                wire[(x >> 40) as usize % WIRE] ^= 0x80;
            }
            let expected = (x >> 20) as u8 % 16 + u8::from(n % 3 == 0);
            let Some(h) = head(expected) else { continue };
            let fast = decode_expecting(&wire, h);
            let general = decode(&wire).filter(|r| r.station == expected);
            if let Some(r) = fast {
                taken += 1;
                assert_eq!(Some(r), general, "{logical:02x?}");
            } else {
                // Refused only what decode refuses, or a lower-case letter.
                assert!(general.is_none() || logical[1].is_ascii_lowercase());
            }
        }
        assert!(taken > 1000, "{taken}");
    }

    #[test]
    fn every_logical_record_round_trips() {
        let mut l = LOGICAL_SPEC;
        for (i, b) in l.iter_mut().enumerate().skip(3) {
            *b = (i as u8).wrapping_mul(37) | 0x80;
        }
        assert_eq!(unpack(&pack(&l)), l);
    }

    #[test]
    fn the_unrolled_unpack_agrees_with_the_group_walk() {
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        for _ in 0..2000 {
            let mut w = [0u8; WIRE];
            for b in &mut w {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                *b = (x >> 24) as u8;
            }
            let mut walked = [0u8; LOGICAL];
            let mut k = 0;
            for group in w.chunks(8) {
                let (data, hi) = group.split_at(group.len() - 1);
                for (j, d) in data.iter().enumerate() {
                    walked[k] = (d & 0x7f) | (((hi[0] >> j) & 1) << 7);
                    k += 1;
                }
            }
            assert_eq!(unpack_wire(&w), walked);
            assert_eq!(unpack(&w), walked);
        }
    }

    #[test]
    fn decode_reads_what_the_rules_read() {
        let mut x = 0x5851_f42d_4c95_7f2du64;
        let mut good = 0;
        for _ in 0..20_000 {
            let mut logical = [0u8; LOGICAL];
            for b in &mut logical {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                *b = (x >> 29) as u8;
            }
            logical[0] = if x.is_multiple_of(9) { b'1' } else { b'0' };
            logical[1] = b"123456789ABCDEFx"[(x >> 50) as usize % 16];
            let wire = pack(&logical);
            let rule = wire_record(&wire).ok().and_then(|(_, w)| {
                let l = unpack(w);
                logical_record(&l).ok().map(|(_, r)| r)
            });
            good += usize::from(rule.is_some());
            assert_eq!(decode(&wire), rule, "{logical:02x?}");
        }
        assert!(good > 10_000, "{good}");
    }
}
