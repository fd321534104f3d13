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
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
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
    fn every_logical_record_round_trips() {
        let mut l = LOGICAL_SPEC;
        for (i, b) in l.iter_mut().enumerate().skip(3) {
            *b = (i as u8).wrapping_mul(37) | 0x80;
        }
        assert_eq!(unpack(&pack(&l)), l);
    }
}
