//! What the Ascension binary dialects (the RS-232 Bird protocol, BirdNet packets) share: the
//! orientation words of a record and what they mean.

use crate::rotation::CountAngles;
use glam::{DMat3, DQuat, DVec3};

/// How a record carries its orientation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OrientationWords {
    /// Azimuth, elevation, roll: three words of 180° full scale.
    Angles,
    /// The rotation matrix column by column: nine words of full scale 1.
    Matrix,
    /// q0 (scalar), q1, q2, q3: four words of full scale 1.
    Quaternion,
}

/// The orientation (sensor to transmitter) in `words[at..]`, and whether it is usable: a
/// matrix or quaternion too short to normalise gives the identity and `false`. Matrix and
/// quaternion words give the transmitter-to-sensor rotation, turned around when `inverse`.
///
/// ```
/// use glam::DQuat;
/// use kokkaku_readkit::ascension::{OrientationWords, orientation};
///
/// let words = [0, 0, 0, 32767, 0, 0, 0];
/// let (q, ok) = orientation(OrientationWords::Quaternion, &words, 3, true);
/// assert!(ok && q.abs_diff_eq(DQuat::IDENTITY, 1e-12));
/// assert!(!orientation(OrientationWords::Quaternion, &[0; 4], 0, true).1);
/// ```
#[inline]
pub fn orientation(
    kind: OrientationWords,
    words: &[i16],
    at: usize,
    inverse: bool,
) -> (DQuat, bool) {
    match kind {
        OrientationWords::Angles => (angle_words(words, at), true),
        OrientationWords::Matrix => matrix_words(words, at, inverse),
        OrientationWords::Quaternion => quaternion_words(words, at, inverse),
    }
}

/// [`orientation`] of azimuth, elevation, roll words (always usable): a table lookup, bit
/// for bit the model's conversion of the words' degrees. Small, so that record loops inline
/// it.
#[inline]
pub fn angle_words(words: &[i16], at: usize) -> DQuat {
    CountAngles::get().quat_zyx(words[at], words[at + 1], words[at + 2])
}

/// [`orientation`] of nine matrix words, column by column.
#[inline]
pub fn matrix_words(words: &[i16], at: usize, inverse: bool) -> (DQuat, bool) {
    let unit = |i: usize| f64::from(words[i]) / 32768.0;
    let col = |j: usize| DVec3::new(unit(at + 3 * j), unit(at + 3 * j + 1), unit(at + 3 * j + 2));
    let a = DMat3::from_cols(col(0), col(1), col(2));
    let q = DQuat::from_mat3(&if inverse { a.transpose() } else { a });
    if q.is_finite() && q.length() > 0.5 {
        (q.normalize(), true)
    } else {
        (DQuat::IDENTITY, false)
    }
}

/// [`orientation`] of four quaternion words, q0 (scalar) first.
#[inline]
pub fn quaternion_words(words: &[i16], at: usize, inverse: bool) -> (DQuat, bool) {
    let unit = |i: usize| f64::from(words[i]) / 32768.0;
    let q = DQuat::from_xyzw(unit(at + 1), unit(at + 2), unit(at + 3), unit(at));
    if q.length() > 0.5 {
        let q = q.normalize();
        (if inverse { q.conjugate() } else { q }, true)
    } else {
        (DQuat::IDENTITY, false)
    }
}
