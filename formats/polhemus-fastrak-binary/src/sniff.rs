//! Recognising FASTRAK IEEE binary records from the first bytes: `0`, station, error byte
//! recurring at a fixed period, with binary (not text) floats of plausible size between.

use kokkaku_model::Confidence;

use crate::parse::{MAX_PERIOD, header};

/// How sure we are that `head` starts a FASTRAK binary stream.
///
/// Several records at a fixed period whose bodies hold plausible floats and at least one
/// byte that is not text: very likely (the ASCII records share the header, never the binary
/// bytes). One record filling a short file: possible.
pub(crate) fn sniff(head: &[u8]) -> Option<Confidence> {
    if let Some(c) = sniff_from_start(head) {
        return Some(c);
    }
    // A damaged stretch at the very start (zeroed, or a capture begun mid-record): records
    // chaining at a period from an offset within two records' length, with binary floats of
    // plausible size, are still this dialect, though less surely than from the first byte.
    (1..(2 * MAX_PERIOD).min(head.len()))
        .any(|from| sniff_from_start(&head[from..]) == Some(Confidence(200)))
        .then_some(Confidence(120))
}

/// [`sniff`] for records starting at the first byte of `head`.
fn sniff_from_start(head: &[u8]) -> Option<Confidence> {
    header(head).ok()?;
    let mut best = None;
    for period in 3 + 12..=MAX_PERIOD.min(head.len()) {
        let n = (head.len() / period).min(3);
        if n == 0 || !(0..n).all(|k| header(&head[k * period..]).is_ok()) {
            continue;
        }
        if n == 1 && head.len() != period {
            continue;
        }
        if !(0..n).all(|k| plausible(&head[k * period + 3..(k + 1) * period])) {
            continue;
        }
        best = Some(if n >= 2 {
            Confidence(200)
        } else {
            Confidence::POSSIBLE
        });
        break;
    }
    best
}

/// A body of floats (with possibly a space and CR LF): not all text, and every aligned
/// float either zero or of a size a tracker reports.
fn plausible(body: &[u8]) -> bool {
    let text = body
        .iter()
        .all(|b| (0x20..0x7f).contains(b) || *b == b'\r' || *b == b'\n');
    if text {
        return false;
    }
    let floats = body.strip_suffix(b"\r\n").unwrap_or(body);
    // With one space item the floats may sit one byte off; accept either alignment.
    [0usize, 1].iter().any(|&shift| {
        floats.len() >= shift + 12
            && floats[shift..].chunks_exact(4).take(3).all(|w| {
                let v = f32::from_le_bytes([w[0], w[1], w[2], w[3]]);
                v == 0.0 || (v.is_finite() && (1e-6..1e5).contains(&v.abs()))
            })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const SPEC: [u8; 29] = [
        0x30, 0x31, 0x20, 0x00, 0x00, 0x20, 0x41, 0x00, 0x00, 0xA0, 0xC0, 0x00, 0x00, 0x20, 0x40,
        0x00, 0x00, 0x34, 0x42, 0x00, 0x00, 0x20, 0xC1, 0x00, 0x00, 0xB4, 0x42, 0x0D, 0x0A,
    ];

    #[test]
    fn claims_binary_records() {
        let mut two = SPEC.to_vec();
        two.extend_from_slice(&SPEC);
        two[30] = b'2';
        assert_eq!(sniff(&two), Some(Confidence(200)));
        assert_eq!(sniff(&SPEC), Some(Confidence::POSSIBLE));
    }

    #[test]
    fn claims_records_past_a_damaged_start() {
        let mut log = Vec::new();
        for k in 0..4u8 {
            log.extend_from_slice(&SPEC);
            log[usize::from(k) * 29 + 1] = b'1' + k;
        }
        log[..10].fill(0);
        assert_eq!(sniff(&log), Some(Confidence(120)));
        // Only one whole record after the damage: not enough to tell.
        log.truncate(29 * 2 + 5);
        assert_eq!(sniff(&log), None);
    }

    #[test]
    fn refuses_ascii_records_and_others() {
        let ascii = b"01   10.25  -5.00   2.50  45.00 -10.00  90.00\r\n02   -3.10  12.00  18.75 170.25  -2.50   0.00\r\n";
        assert_eq!(sniff(ascii), None);
        assert_eq!(sniff(b""), None);
        assert_eq!(sniff(b"LY\x01P\0\0\x1d\0"), None);
    }
}
