//! Recognising ISOTRAK / 3SPACE 16-bit binary from the first bytes: 20-byte records that
//! start with the only byte having bit 7 set and unpack to `0` and a station.

use kokkaku_model::Confidence;

use crate::parse::{LOGICAL, WIRE, station_number, unpack, wire_record};

/// How sure we are that `head` starts an ISOTRAK binary stream.
///
/// The first sync byte must come within one record; from there, three or more consecutive
/// records that unpack to `0` and a station are very likely this dialect (Ascension's
/// phasing-bit records can share the 20-byte period but not the unpacked header); one or
/// two are likely.
pub(crate) fn sniff(head: &[u8]) -> Option<Confidence> {
    let start = head.iter().take(WIRE).position(|b| b & 0x80 != 0)?;
    let mut n = 0;
    let mut at = start;
    while n < 8 {
        let Some(rec) = head.get(at..) else { break };
        let Ok((_, wire)) = wire_record(rec) else {
            break;
        };
        let l: [u8; LOGICAL] = unpack(wire);
        if l[0] != b'0' || station_number(l[1]).is_none() {
            break;
        }
        n += 1;
        at += WIRE;
    }
    match n {
        0 => None,
        1 | 2 if at + WIRE <= head.len() && !trailing_ok(head, at) => None,
        1 | 2 => Some(Confidence::LIKELY),
        _ => Some(Confidence(230)),
    }
}

/// After the last good record: the end of the window, or a torn record's start.
fn trailing_ok(head: &[u8], at: usize) -> bool {
    head.get(at).is_none_or(|b| b & 0x80 != 0)
}

#[cfg(test)]
mod tests {
    use super::*;

    const WIRE_SPEC: [u8; 20] = [
        0xB0, 0x31, 0x20, 0x16, 0x17, 0x4E, 0x78, 0x40, 0x64, 0x0F, 0x7F, 0x7F, 0x00, 0x00, 0x00,
        0x04, 0x00, 0x00, 0x00, 0x00,
    ];

    #[test]
    fn claims_records() {
        assert_eq!(sniff(&WIRE_SPEC), Some(Confidence::LIKELY));
        let three: Vec<u8> = WIRE_SPEC.iter().cycle().take(60).copied().collect();
        assert_eq!(sniff(&three), Some(Confidence(230)));
    }

    #[test]
    fn refuses_other_bytes() {
        assert_eq!(sniff(b""), None);
        assert_eq!(sniff(b"01   10.25  -5.00   2.50\r\n"), None);
        let mut bad = WIRE_SPEC;
        bad[0] = 0x81;
        assert_eq!(sniff(&bad), None);
    }
}
