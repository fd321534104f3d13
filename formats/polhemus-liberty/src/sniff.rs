//! Recognising LIBERTY / PATRIOT binary records from the first bytes: a two-letter preamble,
//! a station 1–16, and the same preamble again where the size says the next record starts.

use kokkaku_model::Confidence;

use crate::parse::{MAX_STATION, PREAMBLES};

/// How sure we are that `head` starts a LIBERTY / PATRIOT binary stream.
///
/// Two or more chained records are certain (a preamble, a station, and a size that lands on
/// the same preamble); one record that fills the file is likely.
pub(crate) fn sniff(head: &[u8]) -> Option<Confidence> {
    // The size counts the payload (8 + size to the next header) or, UNCONFIRMED, the whole
    // record (size to the next header): try both.
    [8usize, 0]
        .into_iter()
        .filter_map(|extra| chain(head, extra))
        .max()
}

/// The confidence of a chain of records, the next one `extra + size` bytes on.
fn chain(head: &[u8], extra: usize) -> Option<Confidence> {
    let first = record(head, 0)?;
    let mut at = extra + usize::from(first.1);
    if at <= 8 && extra == 0 {
        return None;
    }
    let mut chained = 0;
    while let Some((p, size)) = record(head, at) {
        if p != first.0 || extra + usize::from(size) <= 8 {
            break;
        }
        chained += 1;
        at += extra + usize::from(size);
        if chained >= 3 {
            break;
        }
    }
    if chained > 0 {
        Some(Confidence::CERTAIN)
    } else if at == head.len() {
        Some(Confidence::LIKELY)
    } else if at > head.len() && head.len() >= kokkaku_model::SNIFF_LEN {
        // The window ends inside the first record.
        Some(Confidence::POSSIBLE)
    } else {
        None
    }
}

/// The preamble and size of a header at `at`.
fn record(head: &[u8], at: usize) -> Option<([u8; 2], u16)> {
    let h = head.get(at..at + 8)?;
    let p = [h[0], h[1]];
    (PREAMBLES.iter().any(|q| **q == p) && (1..=MAX_STATION).contains(&h[2]) && h[6..8] != [0, 0])
        .then(|| (p, u16::from_le_bytes([h[6], h[7]])))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn claims_chained_records() {
        let mut two = Vec::new();
        for s in [1u8, 2] {
            two.extend_from_slice(&[b'L', b'Y', s, b'P', 0, 0, 4, 0, 1, 2, 3, 4]);
        }
        assert_eq!(sniff(&two), Some(Confidence::CERTAIN));
        assert_eq!(sniff(&two[..12]), Some(Confidence::LIKELY));
    }

    #[test]
    fn refuses_other_bytes() {
        assert_eq!(sniff(b""), None);
        assert_eq!(sniff(b"Segment: Hips\n"), None);
        assert_eq!(sniff(b"LY\x00P\0\0\x04\0abcd"), None);
        assert_eq!(sniff(b"LY\x01P\0\0\x04\0abcdXXXXXXXXXXXX"), None);
    }
}
