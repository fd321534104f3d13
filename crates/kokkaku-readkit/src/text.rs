//! Line ends of the text dialects: files saved with the classic Mac OS line end (a lone CR,
//! as Excel's "CSV (Macintosh)" and Mac OS 9 capture programs write) read like LF files.
//!
//! Every text reader splits lines at LF (with an optional CR before it) and locates its
//! diagnostics by counting LFs ([`kokkaku_model::Location::in_text`]). Rather than teach each
//! grammar a third line end, a file that holds no LF at all but does hold a CR is read
//! through a copy with each CR turned into an LF: the copy has the same length, so every
//! byte offset, line and column of a diagnostic is the same as in the file (counting a CR as
//! the line end). A file with any LF is left as it is, so LF and CR LF files are read
//! without a copy and their output cannot change.

use std::borrow::Cow;

/// `bytes` with classic Mac line ends (CR alone) turned into LF when the text has no LF at
/// all; otherwise `bytes` itself. Works on a sniffer's head as on a whole file (a head cut
/// inside the first line of a long-lined LF file has no LF either, but then it holds no CR
/// and is returned as it is).
///
/// ```
/// use kokkaku_readkit::text::classic_mac_line_ends;
///
/// assert_eq!(&*classic_mac_line_ends(b"a,b\r1,2\r"), b"a,b\n1,2\n");
/// assert_eq!(&*classic_mac_line_ends(b"a,b\r\n1,2\r\n"), b"a,b\r\n1,2\r\n");
/// assert_eq!(&*classic_mac_line_ends(b"a,b\n1,2"), b"a,b\n1,2");
/// ```
pub fn classic_mac_line_ends(bytes: &[u8]) -> Cow<'_, [u8]> {
    if bytes.contains(&b'\n') || !bytes.contains(&b'\r') {
        return Cow::Borrowed(bytes);
    }
    Cow::Owned(
        bytes
            .iter()
            .map(|&b| if b == b'\r' { b'\n' } else { b })
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_files_without_any_lf_are_copied() {
        assert!(matches!(classic_mac_line_ends(b"x\ry\r"), Cow::Owned(_)));
        assert!(matches!(classic_mac_line_ends(b"x\ry\n"), Cow::Borrowed(_)));
        assert!(matches!(
            classic_mac_line_ends(b"no line end"),
            Cow::Borrowed(_)
        ));
        assert!(matches!(classic_mac_line_ends(b""), Cow::Borrowed(_)));
    }

    #[test]
    fn offsets_are_kept() {
        let src = b"h1,h2\r10,20\r30,4O\r";
        let out = classic_mac_line_ends(src);
        assert_eq!(out.len(), src.len());
        // The bad cell `4O` is on the third line in both readings.
        let text = std::str::from_utf8(&out).unwrap();
        let at = text.find("4O").unwrap();
        let loc = kokkaku_model::Location::in_text(text, at);
        assert_eq!(format!("{loc}"), "3:4");
    }
}
