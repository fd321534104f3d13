//! Recognising an ATC3DG record dump from its first bytes: consecutive 58- or 64-byte records
//! of finite doubles in tracker ranges, time stamps that never go backwards.

use kokkaku_model::Confidence;

use crate::parse::{PACKED, detect, score};

/// How sure we are that `head` starts a dump of `DOUBLE_POSITION_ANGLES_TIME_Q` records.
///
/// Eight or more plausible records in a row are likely (random or text bytes almost never
/// make a run of finite doubles with angles within ±180° and a monotonic time), a little less
/// with one damaged record in ten; two to seven are possible. Allocation-free.
pub(crate) fn sniff(head: &[u8]) -> Option<Confidence> {
    if head.len() < PACKED {
        return None;
    }
    // Text is not ours: a dump always has zero or high bytes among its doubles.
    if head
        .iter()
        .all(|b| b.is_ascii_graphic() || b.is_ascii_whitespace())
    {
        return None;
    }
    let stride = detect(head, head.len())?;
    let (ok, n) = score(head, stride);
    if n < 2 || ok * 10 < n * 9 {
        return None;
    }
    Some(match (n >= 8, ok == n) {
        (true, true) => Confidence(190),
        // A damaged record among many good ones.
        (true, false) => Confidence(140),
        (false, _) => Confidence::POSSIBLE,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dump(n: usize, pad: usize) -> Vec<u8> {
        let mut b = Vec::new();
        for i in 0..n {
            for v in [1.0, -2.0, 3.0, 10.0, 5.0, -30.0, 1e9 + i as f64 / 80.0] {
                b.extend_from_slice(&f64::to_le_bytes(v));
            }
            b.extend_from_slice(&[3, 0]);
            b.extend(std::iter::repeat_n(0, pad));
        }
        b
    }

    #[test]
    fn claims_record_dumps() {
        assert_eq!(sniff(&dump(20, 6)), Some(Confidence(190)));
        assert_eq!(sniff(&dump(20, 0)), Some(Confidence(190)));
        assert_eq!(sniff(&dump(3, 0)), Some(Confidence::POSSIBLE));
    }

    #[test]
    fn refuses_text_and_noise() {
        assert_eq!(sniff(b""), None);
        assert_eq!(sniff(&[b'a'; 200]), None);
        let noise: Vec<u8> = (0..4096u32)
            .map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8)
            .collect();
        assert_eq!(sniff(&noise), None);
    }
}
