//! Ascension MotionStar (wired and wireless) over Ethernet: BirdNet protocol 3 packets, one
//! after another, as a logging program saves the UDP payloads (no pcap framing).
//!
//! A packet is a 16-byte big-endian header (sequence, milliseconds, seconds, type, xtype,
//! protocol 3, error, extended error, data size) and, for data packets (type 210 or 212), one
//! block per bird: the FBB address (bit 7: button bytes follow), a byte holding the data
//! format and the word count in its two nibbles, big-endian int16 words without phasing bits,
//! and two button bytes if flagged. A data packet with bird 1 in POSITION format:
//!
//! ```text
//! 00 00 00 0A 00 00 00 01 D2 00 03 00 00 00 00 08   header: seq 0, 1.010 s, type 210, 8 bytes
//! 01 13 23 8C EE 39 08 E3                            bird 1, format 1, 3 words
//! ```
//!
//! See `README.md` beside this crate for sources, reader options and the choices made where
//! the sources are unconfirmed.

mod error;
mod parse;
mod reader;
mod sniff;
mod writer;

pub use reader::AscensionMotionstarReader;

kokkaku_model::register_format!(AscensionMotionstarReader);
