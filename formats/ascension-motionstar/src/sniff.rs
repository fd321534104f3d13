//! Recognising a BirdNet packet log from its first bytes: a 16-byte big-endian header with
//! protocol byte 3 and a known packet type, whose data blocks fill its size exactly.

use kokkaku_model::Confidence;

use crate::parse::{self, HEADER_LEN};

/// How sure we are that `head` starts a BirdNet packet log.
///
/// A header with protocol 3 and a data type whose blocks fill the packet, followed by a second
/// such packet, is as sure as a binary dialect without magic gets; one whole packet is likely;
/// a good header whose packet runs past the head is possible. A damaged stretch (a packet
/// whose header or blocks do not parse) is looked past once: the log is likely when, further
/// into the head, two data packets parse one after the other, a structure no other dialect's
/// bytes show by chance. Allocation-free: blocks are checked one by one without being kept.
pub(crate) fn sniff(head: &[u8]) -> Option<Confidence> {
    let mut pos = 0;
    let mut whole = 0;
    let mut data = 0;
    let mut resynced = false;
    while pos + HEADER_LEN <= head.len() && whole < 4 {
        match packet(head, pos) {
            Packet::Whole { len, data: d } => {
                data += usize::from(d);
                whole += 1;
                pos += len;
            }
            Packet::Cut => break,
            Packet::Bad if resynced => return None,
            Packet::Bad => {
                pos = resync(head, pos + 1)?;
                resynced = true;
            }
        }
    }
    if resynced {
        // `resync` found two whole data packets; the damage keeps it from more.
        return Some(Confidence::LIKELY);
    }
    match (whole, data) {
        (0, _) => {
            // A lone header cut by the head: possible, if it is a data header.
            let (_, h) = parse::header(head).ok()?;
            h.is_data().then_some(Confidence::POSSIBLE)
        }
        (_, 0) => Some(Confidence::POSSIBLE),
        (1, _) => Some(Confidence::LIKELY),
        _ => Some(Confidence(230)),
    }
}

/// What starts at an offset of the head.
enum Packet {
    /// A packet that parses, `len` bytes with its header; `data` for a data packet.
    Whole { len: usize, data: bool },
    /// A good header whose packet runs past the head.
    Cut,
    /// A header or a block that does not parse.
    Bad,
}

fn packet(head: &[u8], pos: usize) -> Packet {
    let Some(Ok((rest, h))) = head.get(pos..).map(parse::header) else {
        return Packet::Bad;
    };
    let size = usize::from(h.size);
    let Some(mut body) = rest.get(..size) else {
        return Packet::Cut;
    };
    if h.is_data() {
        while !body.is_empty() {
            match parse::block(body) {
                Ok((r, _)) => body = r,
                Err(_) => return Packet::Bad,
            }
        }
    }
    Packet::Whole {
        len: HEADER_LEN + size,
        data: h.is_data(),
    }
}

/// The first offset from `from` where two whole data packets follow each other.
fn resync(head: &[u8], from: usize) -> Option<usize> {
    let data_len = |at: usize| match packet(head, at) {
        Packet::Whole { len, data: true } => Some(len),
        _ => None,
    };
    (from..head.len().saturating_sub(HEADER_LEN))
        .find(|&at| data_len(at).is_some_and(|len| data_len(at + len).is_some()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn packet(seq: u8) -> Vec<u8> {
        let mut p = vec![0, seq, 0, 10, 0, 0, 0, 1, 210, 0, 3, 0, 0, 0, 0, 8];
        p.extend_from_slice(&[0x01, 0x13, 0, 1, 0, 2, 0, 3]);
        p
    }

    #[test]
    fn claims_packet_logs() {
        let mut two = packet(0);
        two.extend(packet(1));
        assert_eq!(sniff(&two), Some(Confidence(230)));
        assert_eq!(sniff(&packet(0)), Some(Confidence::LIKELY));
    }

    #[test]
    fn refuses_other_bytes() {
        assert_eq!(sniff(b""), None);
        assert_eq!(sniff(b"Segment: Hips\nFrames: 2\nFrame Time: 0.1\n"), None);
        let mut bad = packet(0);
        bad[17] = 0x44; // no such format/count pair
        assert_eq!(sniff(&bad), None);
        // A damaged first packet with nothing good after it is not looked past.
        let mut more = bad.clone();
        more.extend(packet(1));
        assert_eq!(sniff(&more), None);
    }

    #[test]
    fn looks_past_a_damaged_first_packet() {
        let mut log = packet(0);
        log[17] = 0x44;
        for seq in 1..4 {
            log.extend(packet(seq));
        }
        assert_eq!(sniff(&log), Some(Confidence::LIKELY));
        // Damage again in the third packet: no two good packets follow each other.
        log[2 * 24 + 17] = 0x44;
        assert_eq!(sniff(&log), None);
    }
}
