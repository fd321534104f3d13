//! Recognising a `PyTrak` / Expyriment trakSTAR log from its first bytes: a `#` comment naming
//! `PyTrak` or an Expyriment trakSTAR data file, or a header row with the trakSTAR column set
//! (`sensor`, `x y z`, `a e r` and `quality`). Plain delimited tables without these
//! signatures are left to the generic table reader.

use kokkaku_model::Confidence;

/// How sure we are that `head` starts a `PyTrak` log. Allocation-free.
///
/// A comment naming `PyTrak`, or `#Expyriment … trakStar`, is certain; `#Expyriment` with a
/// `sensor,x,y,z` header is likely; a header with `sensor`, `x y z`, `a e r` and `quality`
/// columns (the `DOUBLE_POSITION_ANGLES_TIME_Q` record) is likely. Nothing else is claimed.
pub(crate) fn sniff(head: &[u8]) -> Option<Confidence> {
    let text = match std::str::from_utf8(head) {
        Ok(t) => t,
        // The head may end inside a character.
        Err(e) if e.error_len().is_none() => std::str::from_utf8(&head[..e.valid_up_to()]).ok()?,
        Err(_) => return None,
    };
    let mut expyriment = false;
    for line in text.lines() {
        let t = line.trim_start_matches('\u{feff}').trim();
        if t.is_empty() {
            continue;
        }
        if let Some(c) = t.strip_prefix('#') {
            if contains_ignore_case(c, "pytrak") {
                return Some(Confidence::CERTAIN);
            }
            if starts_with_ignore_case(c.trim_start(), "expyriment") {
                if contains_ignore_case(c, "trakstar") {
                    return Some(Confidence::CERTAIN);
                }
                expyriment = true;
            }
            continue;
        }
        // The header row.
        let (mut sensor, mut xyz, mut aer, mut quality) = (false, 0, 0, false);
        for cell in t.split(',') {
            match cell.trim().trim_matches('"').column_name() {
                Some(Name::Sensor) => sensor = true,
                Some(Name::Xyz) => xyz += 1,
                Some(Name::Aer) => aer += 1,
                Some(Name::Quality) => quality = true,
                None => {}
            }
        }
        if !(sensor && xyz == 3) {
            return None;
        }
        if expyriment || (aer == 3 && quality) {
            return Some(Confidence(200));
        }
        return None;
    }
    None
}

enum Name {
    Sensor,
    Xyz,
    Aer,
    Quality,
}

/// Column-name matching without allocating.
trait ColumnName {
    fn column_name(&self) -> Option<Name>;
}

impl ColumnName for str {
    fn column_name(&self) -> Option<Name> {
        let is = |w: &str| self.eq_ignore_ascii_case(w);
        if is("sensor") {
            Some(Name::Sensor)
        } else if is("x") || is("y") || is("z") {
            Some(Name::Xyz)
        } else if is("a") || is("e") || is("r") {
            Some(Name::Aer)
        } else if is("quality") {
            Some(Name::Quality)
        } else {
            None
        }
    }
}

fn starts_with_ignore_case(hay: &str, needle: &str) -> bool {
    hay.len() >= needle.len()
        && hay.as_bytes()[..needle.len()].eq_ignore_ascii_case(needle.as_bytes())
}

fn contains_ignore_case(hay: &str, needle: &str) -> bool {
    hay.as_bytes()
        .windows(needle.len())
        .any(|w| w.eq_ignore_ascii_case(needle.as_bytes()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn claims_pytrak_and_expyriment_logs() {
        assert_eq!(
            sniff(
                b"# Motion tracking data recorded with PyTrak interface 0.2\ntime,sensor,x,y,z\n"
            ),
            Some(Confidence::CERTAIN)
        );
        assert_eq!(
            sniff(b"#Expyriment 0.7.0 (Revision 7a6b73d), .trakStar_data.xpd-file\nsubject_id,time,sensor,x,y,z\n"),
            Some(Confidence::CERTAIN)
        );
        assert_eq!(
            sniff(b"time,sensor,x,y,z,a,e,r,quality\n0,1,1,2,3,4,5,6,7\n"),
            Some(Confidence(200))
        );
    }

    #[test]
    fn leaves_plain_tables_alone() {
        assert_eq!(sniff(b"frame,sensor,x,y,z\n0,S1,1,2,3\n"), None);
        assert_eq!(sniff(b"time,sensor,x,y,z,a,e,r\n"), None);
        assert_eq!(sniff(b"S1_x,S1_y,S1_z\n1,2,3\n"), None);
        assert_eq!(sniff(b""), None);
        assert_eq!(sniff(&[0xff, 0xfe, 0x00]), None);
    }
}
