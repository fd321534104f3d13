//! The registry of readers and the probe that picks one for a file.
//!
//! Order never changes a result: readers are sorted by id, the best confidence wins, a file
//! ending only breaks ties, and a remaining tie is an error naming the candidates.

use std::fmt::Write as _;
use std::sync::OnceLock;

use crate::error::ProbeError;
use crate::format::{Confidence, FormatReader, ReaderEntry, SNIFF_LEN};

/// Two readers registered the same id.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("two readers are registered with the id `{0}`")]
pub struct DuplicateFormatId(pub String);

/// The readers known to this binary, sorted by id.
pub struct Registry {
    readers: Vec<&'static dyn FormatReader>,
}

impl Registry {
    /// The readers registered with [`register_format!`](crate::register_format) in every crate
    /// linked into this binary.
    ///
    /// # Panics
    ///
    /// If two readers share an id: a build error in disguise, which a test in
    /// `kokkaku-formats` surfaces in CI.
    pub fn global() -> &'static Registry {
        static GLOBAL: OnceLock<Registry> = OnceLock::new();
        GLOBAL.get_or_init(|| {
            let readers = inventory::iter::<ReaderEntry>
                .into_iter()
                .map(|e| e.0)
                .collect();
            match Registry::from_readers(readers) {
                Ok(r) => r,
                Err(e) => panic!("{e}"),
            }
        })
    }

    /// A registry of the given readers, sorted by id; duplicates are an error.
    pub fn from_readers(
        mut readers: Vec<&'static dyn FormatReader>,
    ) -> Result<Registry, DuplicateFormatId> {
        readers.sort_by_key(|r| r.info().id);
        if let Some(w) = readers
            .windows(2)
            .find(|w| w[0].info().id == w[1].info().id)
        {
            return Err(DuplicateFormatId(w[0].info().id.to_owned()));
        }
        Ok(Registry { readers })
    }

    /// Number of readers.
    pub fn len(&self) -> usize {
        self.readers.len()
    }

    /// `true` if no reader is registered (the bundle was not linked).
    pub fn is_empty(&self) -> bool {
        self.readers.is_empty()
    }

    /// The readers, sorted by id.
    pub fn iter(&self) -> impl Iterator<Item = &'static dyn FormatReader> + '_ {
        self.readers.iter().copied()
    }

    /// The reader with this id.
    pub fn get(&self, id: &str) -> Result<&'static dyn FormatReader, ProbeError> {
        self.readers
            .iter()
            .copied()
            .find(|r| r.info().id == id)
            .ok_or_else(|| ProbeError::UnknownFormat { id: id.to_owned() })
    }

    /// Every reader's answer for these bytes, in id order.
    pub fn sniff_all(&self, bytes: &[u8]) -> Vec<(&'static str, Option<Confidence>)> {
        let head = &bytes[..bytes.len().min(SNIFF_LEN)];
        self.readers
            .iter()
            .map(|r| (r.info().id, r.sniff(head)))
            .collect()
    }

    /// Picks the reader for a file: highest confidence; among equals, the ones claiming the
    /// file's ending; a remaining tie is [`ProbeError::Ambiguous`].
    pub fn probe(
        &self,
        bytes: &[u8],
        origin: &str,
    ) -> Result<&'static dyn FormatReader, ProbeError> {
        let head = &bytes[..bytes.len().min(SNIFF_LEN)];
        let scored: Vec<(Confidence, &'static dyn FormatReader)> = self
            .readers
            .iter()
            .filter_map(|r| r.sniff(head).map(|c| (c, *r)))
            .collect();
        let Some(best) = scored.iter().map(|(c, _)| *c).max() else {
            return Err(ProbeError::Unrecognized {
                origin: origin.to_owned(),
                head: escape_head(head),
            });
        };
        let top: Vec<&'static dyn FormatReader> = scored
            .iter()
            .filter(|(c, _)| *c == best)
            .map(|(_, r)| *r)
            .collect();
        if let [only] = top[..] {
            return Ok(only);
        }
        let ext = extension(origin);
        let by_ext: Vec<&'static dyn FormatReader> = top
            .iter()
            .copied()
            .filter(|r| {
                ext.as_deref()
                    .is_some_and(|e| r.info().extensions.contains(&e))
            })
            .collect();
        if let [only] = by_ext[..] {
            return Ok(only);
        }
        let tied = if by_ext.is_empty() { top } else { by_ext };
        Err(ProbeError::Ambiguous {
            origin: origin.to_owned(),
            candidates: tied.iter().map(|r| r.info().id.to_owned()).collect(),
        })
    }
}

fn extension(origin: &str) -> Option<String> {
    let name = origin.rsplit(['/', '\\']).next()?;
    let (_, ext) = name.rsplit_once('.')?;
    Some(ext.to_ascii_lowercase())
}

/// The first bytes of a file for an error message: printable ASCII kept, the rest escaped.
fn escape_head(head: &[u8]) -> String {
    let mut out = String::from("\"");
    for &b in head.iter().take(24) {
        match b {
            b'"' => out.push_str("\\\""),
            b'\\' => out.push_str("\\\\"),
            b' '..=b'~' => out.push(b as char),
            b'\n' => out.push_str("\\n"),
            b'\r' => out.push_str("\\r"),
            b'\t' => out.push_str("\\t"),
            _ => {
                let _ = write!(out, "\\x{b:02x}");
            }
        }
    }
    out.push('"');
    if head.len() > 24 {
        out.push('…');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::ReadError;
    use crate::format::{FormatInfo, ReadOptions};
    use crate::recording::Recording;

    struct Fake(&'static FormatInfo, u8, &'static [u8]);

    impl FormatReader for Fake {
        fn info(&self) -> &'static FormatInfo {
            self.0
        }
        fn sniff(&self, head: &[u8]) -> Option<Confidence> {
            head.starts_with(self.2).then_some(Confidence(self.1))
        }
        fn read(&self, _: &[u8], _: &str, _: &ReadOptions) -> Result<Recording, ReadError> {
            unreachable!("not used")
        }
    }

    const fn info(id: &'static str, ext: &'static [&'static str]) -> FormatInfo {
        FormatInfo {
            id,
            name: id,
            description: "",
            extensions: ext,
            orientations: true,
        }
    }

    static A: FormatInfo = info("a", &["aa"]);
    static B: FormatInfo = info("b", &["bb"]);
    static C: FormatInfo = info("c", &["cc"]);
    static FA: Fake = Fake(&A, 100, b"X");
    static FB: Fake = Fake(&B, 100, b"X");
    static FC: Fake = Fake(&C, 200, b"XY");

    #[test]
    fn registry_is_sorted_and_rejects_duplicates() {
        let r = Registry::from_readers(vec![&FC, &FA, &FB]).unwrap();
        let ids: Vec<_> = r.iter().map(|r| r.info().id).collect();
        assert_eq!(ids, ["a", "b", "c"]);
        let dup = Registry::from_readers(vec![&FA, &FB, &FA]).err().unwrap();
        assert_eq!(dup.0, "a");
    }

    #[test]
    fn best_confidence_wins_whatever_the_order() {
        for order in [
            vec![&FA as &dyn FormatReader, &FB, &FC],
            vec![&FC, &FB, &FA],
        ] {
            let r = Registry::from_readers(order).unwrap();
            assert_eq!(r.probe(b"XYZ", "f").unwrap().info().id, "c");
        }
    }

    #[test]
    fn extension_breaks_ties_and_a_remaining_tie_is_ambiguous() {
        let r = Registry::from_readers(vec![&FA, &FB, &FC]).unwrap();
        assert_eq!(r.probe(b"X", "dir/f.BB").unwrap().info().id, "b");
        match r.probe(b"X", "f.txt") {
            Err(ProbeError::Ambiguous { candidates, .. }) => assert_eq!(candidates, ["a", "b"]),
            other => panic!("{:?}", other.map(|r| r.info().id)),
        }
        match r.probe(b"\x00\x01", "f") {
            Err(ProbeError::Unrecognized { head, .. }) => assert_eq!(head, "\"\\x00\\x01\""),
            other => panic!("{:?}", other.map(|r| r.info().id)),
        }
    }
}
