//! Recognising a delimited table from its first bytes: the generic fallback, claimed with
//! [`Confidence::POSSIBLE`] at most, so any dialect with a signature wins over it.

use kokkaku_model::Confidence;

use crate::columns::{Channel, Column, classify};
use crate::parse::{self, Lines, Value};

/// How sure we are that `head` starts a delimited table with a recognisable header.
///
/// Refuses the signatures of the dialects that look like tables: TRC (`PathFileType`), BVA
/// (`Segment:`) and the `PyTrak` logs that the trakSTAR text reader owns.
pub(crate) fn sniff(head: &[u8]) -> Option<Confidence> {
    let text = match std::str::from_utf8(head) {
        Ok(t) => t,
        // The head may end inside a character; anything else is binary.
        Err(e) if e.error_len().is_none() => std::str::from_utf8(&head[..e.valid_up_to()]).ok()?,
        Err(_) => return None,
    };
    let start = text.trim_start_matches('\u{feff}').trim_start();
    for signature in [
        "PathFileType",
        "Segment:",
        "# Motion tracking data recorded with PyTrak",
    ] {
        if start.len() >= signature.len()
            && start.is_char_boundary(signature.len())
            && start[..signature.len()].eq_ignore_ascii_case(signature)
        {
            return None;
        }
    }
    let mut lines = Lines::new(text)
        .filter(|l| !l.text.trim().is_empty() && !l.text.trim_start().starts_with('#'));
    let header = lines.next()?;
    let delimiter = parse::detect_delimiter(header.text);
    let (mut total, mut unknown, mut xyz) = (0usize, 0usize, [false; 3]);
    let mut values = 0usize;
    for (_, cell) in parse::cells(header.text, delimiter) {
        total += 1;
        if matches!(parse::value(cell), Value::Number(_)) {
            return None;
        }
        match classify(cell) {
            Column::Value { channel, .. } => {
                values += 1;
                match channel {
                    Channel::X => xyz[0] = true,
                    Channel::Y => xyz[1] = true,
                    Channel::Z => xyz[2] = true,
                    _ => {}
                }
            }
            Column::Unknown => unknown += 1,
            _ => {}
        }
    }
    if values < 3 || !xyz.iter().all(|b| *b) || 2 * unknown > total {
        return None;
    }
    // The first data row, when the head holds it whole, has the header's width.
    if let Some(row) = lines.next()
        && row.offset + row.text.len() < text.len()
    {
        let mut n = 0;
        let mut trailing_empty = 0;
        for (_, cell) in parse::cells(row.text, delimiter) {
            n += 1;
            if cell.trim().is_empty() {
                trailing_empty += 1;
            } else {
                trailing_empty = 0;
            }
        }
        if n < total || n - trailing_empty > total {
            return None;
        }
    }
    Some(Confidence::POSSIBLE)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn claims_tables_with_sensor_headers() {
        let liberty = b"Time,w1,x1,y1,z1,loc1_x,loc1_y,loc1_z\n1402.5,1,0,0,0,1,2,3\n";
        assert_eq!(sniff(liberty), Some(Confidence::POSSIBLE));
        assert_eq!(
            sniff(b"frame\tsensor\tx\ty\tz\n0\t1\t1\t2\t3\n"),
            Some(Confidence::POSSIBLE)
        );
        assert_eq!(
            sniff(b"# units: mm\nx1 y1 z1 az1 el1 ro1\n"),
            Some(Confidence::POSSIBLE)
        );
    }

    #[test]
    fn refuses_other_dialects_and_non_tables() {
        assert_eq!(sniff(b""), None);
        assert_eq!(sniff(b"PathFileType\t4\t(X/Y/Z)\nDataRate\n"), None);
        assert_eq!(sniff(b"Segment: Hips\n"), None);
        assert_eq!(
            sniff(
                b"# Motion tracking data recorded with PyTrak interface 0.3\ntime,sensor,x,y,z\n"
            ),
            None
        );
        assert_eq!(sniff(b"01 12.3 4.5 6.7\r\n"), None);
        assert_eq!(sniff(b"a,b,c,d\n1,2,3,4\n"), None);
        assert_eq!(sniff(b"x,y,z\n1,2\n3,4,5\n"), None);
        assert_eq!(sniff(b"\x00\x01\xff"), None);
    }
}
