//! Bytes of the text dialects that real archives hold and the grammars need not know: files
//! saved with the classic Mac OS line end (a lone CR, as Excel's "CSV (Macintosh)" and Mac OS
//! 9 capture programs write) read like LF files, and comments in a Windows code page
//! ([`legacy_comment_bytes`]) read as ASCII; [`missing_value_word`] knows the words tools
//! print for a value that is not there.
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

/// `bytes` with every non-ASCII byte of a `#` comment line turned into `?` when the text is
/// not UTF-8; otherwise `bytes` itself.
///
/// Lab logs written on Windows carry their comments in the machine's code page (Expyriment
/// files say `coding: cp1252` on their first line, then a subject's name or a date with
/// `é`, `ü`, `µ`): those bytes are not UTF-8, and the readers' comments only ever carry
/// ASCII settings (`# units: mm`). The copy has the same length, so offsets and diagnostics
/// stay the file's; a byte that is not UTF-8 anywhere else is left for the reader to report.
///
/// ```
/// use kokkaku_readkit::text::legacy_comment_bytes;
///
/// assert_eq!(&*legacy_comment_bytes(b"#s id: Ren\xe9e\nx\n"), b"#s id: Ren?e\nx\n");
/// assert_eq!(&*legacy_comment_bytes(b"x,\xe9\n"), b"x,\xe9\n");
/// ```
pub fn legacy_comment_bytes(bytes: &[u8]) -> Cow<'_, [u8]> {
    if std::str::from_utf8(bytes).is_ok() {
        return Cow::Borrowed(bytes);
    }
    let mut out = bytes.to_vec();
    let mut start = 0;
    while start < out.len() {
        let end = out[start..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(out.len(), |i| start + i);
        let line = &mut out[start..end];
        let lead = line
            .iter()
            .take_while(|&&b| b == b' ' || b == b'\t')
            .count();
        // A byte order mark may stand before a first-line comment.
        let body = line[lead..]
            .strip_prefix(b"\xef\xbb\xbf")
            .map_or(lead, |_| lead + 3);
        if line.get(body) == Some(&b'#') {
            for b in &mut line[body..] {
                if *b >= 0x80 {
                    *b = b'?';
                }
            }
        }
        start = end + 1;
    }
    Cow::Owned(out)
}

/// Whether a trimmed cell is a word that tools write for a value that is not there, beyond
/// the `NaN` and empty cell the readers already take: `NA` (R's `write.csv`), `N/A`, `#N/A`
/// and `#NV` (Excel in English and German), `NULL`, and the old Microsoft C runtime's printing
/// of non-finite doubles (`-1.#IND00`, `1.#QNAN0`, `1.#SNAN0`, `1.#INF00`, what 1990s Windows
/// capture programs wrote through `printf` for a sensor that dropped out).
///
/// ```
/// use kokkaku_readkit::text::missing_value_word;
///
/// assert!(missing_value_word("NA") && missing_value_word("-1.#IND00"));
/// assert!(missing_value_word("1.#QNAN") && missing_value_word("#N/A"));
/// assert!(!missing_value_word("1.5") && !missing_value_word("nan") && !missing_value_word("x"));
/// ```
pub fn missing_value_word(cell: &str) -> bool {
    const WORDS: [&str; 5] = ["NA", "N/A", "#N/A", "#NV", "NULL"];
    if WORDS.iter().any(|w| w.eq_ignore_ascii_case(cell)) {
        return true;
    }
    // `[-]d.#WORD[digits]`: a digit, a point, `#`, then IND, QNAN, SNAN or INF.
    let t = cell.strip_prefix(['-', '+']).unwrap_or(cell);
    let b = t.as_bytes();
    if b.len() < 5 || !b[0].is_ascii_digit() || &b[1..3] != b".#" {
        return false;
    }
    let word = t[3..].trim_end_matches(|c: char| c.is_ascii_digit());
    ["IND", "QNAN", "SNAN", "INF"]
        .iter()
        .any(|w| w.eq_ignore_ascii_case(word))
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
    fn only_comment_lines_are_mended() {
        let src = b"#Expyriment, coding: cp1252\r\n#s id: M\xfcller\r\nx,y\r\n1,\xb5\r\n";
        let out = legacy_comment_bytes(src);
        assert_eq!(out.len(), src.len());
        assert_eq!(
            &out[..],
            b"#Expyriment, coding: cp1252\r\n#s id: M?ller\r\nx,y\r\n1,\xb5\r\n"
        );
        assert!(matches!(
            legacy_comment_bytes("# caf\u{e9}\n".as_bytes()),
            Cow::Borrowed(_)
        ));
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
