//! Recognising FASTRAK / ISOTRAK ASCII records from the first bytes: every line starts with
//! `0`, a station, an error byte, then fixed-width numbers of a known output list.

use kokkaku_model::Confidence;
use kokkaku_readkit::polhemus::lists_for_count;

use crate::parse::{BOM, Token, scan, station_number, trim_end, trim_line_end};

/// How sure we are that `head` starts an ASCII Polhemus log.
///
/// Two or more well-formed records (a status record `2…` may be among them) are very likely
/// this dialect, more with CR LF; one record is likely. A few damaged lines are tolerated.
pub(crate) fn sniff(head: &[u8]) -> Option<Confidence> {
    let head = head.strip_prefix(BOM).unwrap_or(head);
    // A last line without its LF may be cut (by the 4 KiB window, or a truncated file):
    // judge only complete lines, unless there is just one.
    let complete = match head.iter().rposition(|b| *b == b'\n') {
        Some(i) => &head[..=i],
        None => head,
    };
    let mut records = 0u32;
    let mut bad = 0u32;
    let mut crlf = 0u32;
    let mut lines = 0u32;
    for raw in complete.split(|b| *b == b'\n') {
        let line = trim_line_end(raw);
        if line.len() < raw.len() {
            crlf += 1;
        }
        if line.iter().all(|b| *b == b' ' || *b == b'\t') {
            continue;
        }
        lines += 1;
        match line {
            [b'0', s, e, body @ ..]
                if station_number(*s).is_some() && e.is_ascii() && record_body(body) =>
            {
                records += 1;
            }
            [b'2', s, c, ..] if station_number(*s).is_some() && c.is_ascii_uppercase() => {}
            _ => bad += 1,
        }
    }
    if records == 0 || bad * 8 > lines {
        return None;
    }
    let base = if records >= 2 && bad == 0 { 200 } else { 160 };
    let bonus = if crlf * 2 >= lines { 20 } else { 0 };
    Some(Confidence(base + bonus))
}

/// `true` when a body cuts into the numbers of a known output list.
fn record_body(body: &[u8]) -> bool {
    let mut numbers = 0;
    scan(trim_end(body), |t| {
        if matches!(t, Token::Number { .. }) {
            numbers += 1;
        }
    }) && !lists_for_count(numbers).is_empty()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn claims_records() {
        let two = b"01   10.25  -5.00   2.50  45.00 -10.00  90.00\r\n02   -3.10  12.00  18.75 170.25  -2.50   0.00\r\n";
        assert_eq!(sniff(two), Some(Confidence(220)));
        assert_eq!(sniff(&two[..47]), Some(Confidence(180)));
    }

    #[test]
    fn refuses_other_text() {
        assert_eq!(sniff(b""), None);
        assert_eq!(sniff(b"Segment: Hips\nFrames: 2\n"), None);
        assert_eq!(sniff(b"0 1 2 3\n1 2 3 4\n"), None);
        assert_eq!(sniff(b"01 hello world\r\n"), None);
    }
}
