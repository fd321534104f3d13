//! Recognising a TRC file from its first bytes: the first line starts with `PathFileType`.

use kokkaku_model::Confidence;

/// How sure we are that `head` starts a TRC file.
///
/// `PathFileType` alone is likely; followed by a key line starting `DataRate` it is certain.
pub(crate) fn sniff(head: &[u8]) -> Option<Confidence> {
    let head = head.strip_prefix(b"\xef\xbb\xbf").unwrap_or(head);
    let start = head.iter().position(|b| !b.is_ascii_whitespace())?;
    let rest = &head[start..];
    if !starts_with_ignore_case(rest, b"pathfiletype") {
        return None;
    }
    let next = rest
        .iter()
        .position(|b| *b == b'\n')
        .map(|i| trim_start(&rest[i + 1..]));
    match next {
        Some(line) if starts_with_ignore_case(line, b"datarate") => Some(Confidence::CERTAIN),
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
    fn claims_path_file_type() {
        assert_eq!(
            sniff(b"PathFileType\t4\t(X/Y/Z)\ta.trc\r\nDataRate\tCameraRate\r\n"),
            Some(Confidence::CERTAIN)
        );
        assert_eq!(
            sniff(b"\xef\xbb\xbfpathfiletype 4"),
            Some(Confidence::LIKELY)
        );
    }

    #[test]
    fn refuses_everything_else() {
        assert_eq!(sniff(b""), None);
        assert_eq!(sniff(b"Segment: Hips\nFrames: 2\n"), None);
        assert_eq!(sniff(b"Frame#\tTime\tLASI\n"), None);
        assert_eq!(sniff(b"PathFile"), None);
    }
}
