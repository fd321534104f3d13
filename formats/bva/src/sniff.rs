//! Recognising a BVA file from its first bytes: the first non-blank line (after a UTF-8 byte
//! order mark, if any) is `Segment:`.

use kokkaku_model::Confidence;

/// How sure we are that `head` starts a BVA file.
///
/// `Segment:` alone is likely; followed by a `Frames:` line it is certain.
pub(crate) fn sniff(head: &[u8]) -> Option<Confidence> {
    let head = head.strip_prefix(b"\xef\xbb\xbf").unwrap_or(head);
    let start = head.iter().position(|b| !b.is_ascii_whitespace())?;
    let rest = &head[start..];
    if !starts_with_ignore_case(rest, b"segment:") {
        return None;
    }
    let after_first_line = rest
        .iter()
        .position(|b| *b == b'\n')
        .map(|i| &rest[i + 1..]);
    match after_first_line {
        Some(next) if starts_with_ignore_case(trim_start(next), b"frames:") => {
            Some(Confidence::CERTAIN)
        }
        _ => Some(Confidence::LIKELY),
    }
}

fn trim_start(b: &[u8]) -> &[u8] {
    let n = b.iter().take_while(|c| c.is_ascii_whitespace()).count();
    &b[n..]
}

fn starts_with_ignore_case(hay: &[u8], needle: &[u8]) -> bool {
    hay.len() >= needle.len() && hay[..needle.len()].eq_ignore_ascii_case(needle)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn claims_segment_blocks() {
        assert_eq!(
            sniff(b"Segment:\tHips\r\nFrames:\t2\r\n"),
            Some(Confidence::CERTAIN)
        );
        assert_eq!(sniff(b"\n  segment: a"), Some(Confidence::LIKELY));
    }

    #[test]
    fn refuses_everything_else() {
        assert_eq!(sniff(b""), None);
        assert_eq!(sniff(b"HIERARCHY\nROOT Hips"), None);
        assert_eq!(sniff(b"Segmen"), None);
    }
}
