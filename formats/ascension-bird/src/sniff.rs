//! Recognising a Bird protocol stream from its first bytes: bytes with bit 7 set recur with
//! the period of a record layout, and the records between them are plausible.

use kokkaku_model::Confidence;

use crate::parse::{Forced, detect};

/// How sure we are that `head` starts a Bird protocol stream.
///
/// Eight records or more with no phase error and plausible contents is likely (more so when
/// a quaternion norm or matrix orthonormality confirms the mode); a few phase errors lower
/// it; anything irregular is not ours. Allocation-free.
pub(crate) fn sniff(head: &[u8]) -> Option<Confidence> {
    let det = detect(head, Forced::default()).ok()?;
    if det.gaps < 1 || det.score < 0.9 {
        return None;
    }
    // Text and other binary dialects fail the regular period: bit 7 is either never set
    // (ASCII) or set at random (floats).
    if det.regular * 10 < det.gaps * 9 {
        return None;
    }
    // The sample must be mostly records: phasing bytes cover the head.
    let covered = (det.regular + 1) * det.layout.len();
    if covered * 10 < (head.len() - det.first) * 8 {
        return None;
    }
    let clean = det.regular == det.gaps;
    Some(match (clean, det.gaps >= 7, det.confirmed) {
        (true, true, true) => Confidence(200),
        (true, true, false) => Confidence(170),
        (false, true, _) => Confidence(120),
        // Two to seven records: the period is real but short.
        (_, false, _) => Confidence::POSSIBLE,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const SPEC: [u8; 12] = [
        0xE3, 0x11, 0x0E, 0x77, 0x39, 0x04, 0x00, 0x10, 0x39, 0x7C, 0x00, 0x20,
    ];

    #[test]
    fn claims_regular_records() {
        let bytes: Vec<u8> = SPEC.iter().cycle().take(12 * 10).copied().collect();
        assert_eq!(sniff(&bytes), Some(Confidence(170)));
    }

    #[test]
    fn a_short_stream_is_only_possible() {
        let bytes: Vec<u8> = SPEC.iter().cycle().take(12 * 3).copied().collect();
        assert_eq!(sniff(&bytes), Some(Confidence::POSSIBLE));
        assert_eq!(sniff(&SPEC), None);
    }

    #[test]
    fn refuses_text_and_irregular_bytes() {
        assert_eq!(sniff(b"Segment: Hips\nFrames: 2\n"), None);
        assert_eq!(sniff(b""), None);
        let irregular: Vec<u8> = (0u8..=255).collect();
        assert_eq!(sniff(&irregular), None);
    }
}
