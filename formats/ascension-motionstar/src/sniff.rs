//! Recognising a BirdNet packet log from its first bytes: a 16-byte big-endian header with
//! protocol byte 3 and a known packet type, whose data blocks fill its size exactly.

use kokkaku_model::Confidence;

use crate::parse::{self, HEADER_LEN};

/// How sure we are that `head` starts a BirdNet packet log.
///
/// A header with protocol 3 and a data type whose blocks fill the packet, followed by a second
/// such packet, is as sure as a binary dialect without magic gets; one whole packet is likely;
/// a good header whose packet runs past the head is possible. Allocation-free: blocks are
/// checked one by one without being kept.
pub(crate) fn sniff(head: &[u8]) -> Option<Confidence> {
    let mut pos = 0;
    let mut whole = 0;
    let mut data = 0;
    while pos + HEADER_LEN <= head.len() && whole < 4 {
        let (rest, h) = parse::header(&head[pos..]).ok()?;
        let size = usize::from(h.size);
        let Some(mut body) = rest.get(..size) else {
            break;
        };
        if h.is_data() {
            while !body.is_empty() {
                body = parse::block(body).ok()?.0;
            }
            data += 1;
        }
        whole += 1;
        pos += HEADER_LEN + size;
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
    }
}
