//! Units, axis conventions and Euler angles: what readers convert from on the way to the
//! canonical frame (right-handed, y up, metres).

use std::fmt;

use glam::{DMat3, DQuat, DVec3, EulerRot};
use serde::{Deserialize, Serialize};

/// A length unit a file may use.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LengthUnit {
    /// Metres (the canonical unit).
    Metres,
    /// Centimetres.
    Centimetres,
    /// Millimetres.
    Millimetres,
    /// Inches (the default of Polhemus and Ascension trackers).
    Inches,
    /// Feet.
    Feet,
    /// A unit given as its length in metres (e.g. CMU's 0.0564 m "unit").
    Scaled(f64),
}

impl LengthUnit {
    /// How many metres one unit is.
    ///
    /// ```
    /// use kokkaku_model::LengthUnit;
    /// assert_eq!(LengthUnit::Inches.metres(), 0.0254);
    /// ```
    pub fn metres(self) -> f64 {
        match self {
            LengthUnit::Metres => 1.0,
            LengthUnit::Centimetres => 0.01,
            LengthUnit::Millimetres => 0.001,
            LengthUnit::Inches => 0.0254,
            LengthUnit::Feet => 0.3048,
            LengthUnit::Scaled(m) => m,
        }
    }

    /// The unit's usual short name (`m`, `cm`, `mm`, `in`, `ft`).
    ///
    /// ```
    /// assert_eq!(kokkaku_model::LengthUnit::Centimetres.short_name(), "cm");
    /// ```
    pub fn short_name(self) -> String {
        match self {
            LengthUnit::Metres => "m".into(),
            LengthUnit::Centimetres => "cm".into(),
            LengthUnit::Millimetres => "mm".into(),
            LengthUnit::Inches => "in".into(),
            LengthUnit::Feet => "ft".into(),
            LengthUnit::Scaled(m) => format!("{m} m"),
        }
    }
}

impl fmt::Display for LengthUnit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.short_name())
    }
}

/// A coordinate axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[allow(missing_docs)]
pub enum Axis {
    X,
    Y,
    Z,
}

/// An axis with a sign: `+x`, `-z`, …
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct SignedAxis {
    /// The axis.
    pub axis: Axis,
    /// `true` for the negative direction.
    pub negative: bool,
}

impl SignedAxis {
    /// All six signed axes, in the order `+x -x +y -y +z -z`.
    pub const ALL: [SignedAxis; 6] = [
        SignedAxis::new(Axis::X, false),
        SignedAxis::new(Axis::X, true),
        SignedAxis::new(Axis::Y, false),
        SignedAxis::new(Axis::Y, true),
        SignedAxis::new(Axis::Z, false),
        SignedAxis::new(Axis::Z, true),
    ];

    /// A signed axis.
    pub const fn new(axis: Axis, negative: bool) -> Self {
        SignedAxis { axis, negative }
    }

    /// The unit vector of this direction.
    ///
    /// ```
    /// use kokkaku_model::{Axis, SignedAxis};
    /// assert_eq!(SignedAxis::new(Axis::Z, true).unit(), glam::DVec3::NEG_Z);
    /// ```
    pub fn unit(self) -> DVec3 {
        let v = match self.axis {
            Axis::X => DVec3::X,
            Axis::Y => DVec3::Y,
            Axis::Z => DVec3::Z,
        };
        if self.negative { -v } else { v }
    }

    /// The opposite direction.
    #[must_use]
    pub fn flipped(self) -> Self {
        SignedAxis::new(self.axis, !self.negative)
    }
}

impl fmt::Display for SignedAxis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let sign = if self.negative { '-' } else { '+' };
        let axis = match self.axis {
            Axis::X => 'x',
            Axis::Y => 'y',
            Axis::Z => 'z',
        };
        write!(f, "{sign}{axis}")
    }
}

/// The error of parsing a signed axis.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown axis `{0}` (expected x, -x, y, -y, z or -z)")]
pub struct UnknownAxis(pub String);

impl std::str::FromStr for SignedAxis {
    type Err = UnknownAxis;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let t = s.trim();
        let (negative, rest) = match t.as_bytes().first() {
            Some(b'-') => (true, &t[1..]),
            Some(b'+') => (false, &t[1..]),
            _ => (false, t),
        };
        let axis = match rest.to_ascii_lowercase().as_str() {
            "x" => Axis::X,
            "y" => Axis::Y,
            "z" => Axis::Z,
            _ => return Err(UnknownAxis(s.to_owned())),
        };
        Ok(SignedAxis::new(axis, negative))
    }
}

/// How a file's axes lie in the canonical frame: for each of the file's x, y and z, the
/// canonical direction it points in. The canonical frame is right-handed with y up; a file
/// whose convention has determinant −1 is left-handed and is mirrored on the way in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct AxisConvention {
    /// Canonical directions of the file's x, y and z axes.
    pub images: [SignedAxis; 3],
}

impl AxisConvention {
    /// The canonical frame itself: right-handed, y up.
    pub const Y_UP: AxisConvention = AxisConvention {
        images: [
            SignedAxis::new(Axis::X, false),
            SignedAxis::new(Axis::Y, false),
            SignedAxis::new(Axis::Z, false),
        ],
    };

    /// Right-handed, z up (x stays x, y goes to −z, z to +y).
    pub const Z_UP: AxisConvention = AxisConvention {
        images: [
            SignedAxis::new(Axis::X, false),
            SignedAxis::new(Axis::Z, true),
            SignedAxis::new(Axis::Y, false),
        ],
    };

    /// The magnetic trackers' source frame: x forward, y right, z down (right-handed).
    /// Forward becomes canonical +z, right becomes −x (so left is +x), down becomes −y.
    pub const TRACKER_Z_DOWN: AxisConvention = AxisConvention {
        images: [
            SignedAxis::new(Axis::Z, false),
            SignedAxis::new(Axis::X, true),
            SignedAxis::new(Axis::Y, true),
        ],
    };

    /// The matrix that takes a vector in the file's axes to canonical axes.
    pub fn matrix(self) -> DMat3 {
        DMat3::from_cols(
            self.images[0].unit(),
            self.images[1].unit(),
            self.images[2].unit(),
        )
    }

    /// `true` if the three images are a permutation of the axes (no axis used twice).
    pub fn is_valid(self) -> bool {
        self.matrix().determinant().abs() > 0.5
    }

    /// `true` if the file's frame is right-handed (no mirror on the way in).
    ///
    /// ```
    /// use kokkaku_model::AxisConvention;
    /// assert!(AxisConvention::TRACKER_Z_DOWN.is_right_handed());
    /// ```
    pub fn is_right_handed(self) -> bool {
        self.matrix().determinant() > 0.0
    }

    /// The file axis that points canonical up (+y).
    ///
    /// ```
    /// use kokkaku_model::{AxisConvention, SignedAxis};
    /// assert_eq!(AxisConvention::TRACKER_Z_DOWN.file_up().to_string(), "-z");
    /// ```
    pub fn file_up(self) -> SignedAxis {
        let m = self.matrix().transpose(); // inverse of a signed permutation
        let up = m * DVec3::Y;
        SignedAxis::ALL
            .into_iter()
            .find(|a| a.unit().dot(up) > 0.5)
            .unwrap_or(SignedAxis::new(Axis::Y, false))
    }

    /// A position in file units and axes, in canonical metres.
    pub fn position_to_canonical(self, p: DVec3, unit: LengthUnit) -> DVec3 {
        self.matrix() * p * unit.metres()
    }

    /// A canonical position, in file units and axes (the inverse of
    /// [`position_to_canonical`](Self::position_to_canonical)).
    pub fn position_from_canonical(self, p: DVec3, unit: LengthUnit) -> DVec3 {
        self.matrix().transpose() * p / unit.metres()
    }

    /// A sensor orientation (sensor to file frame) as sensor to canonical frame.
    ///
    /// The rotation is conjugated by the axis change (M·R·Mᵀ), which keeps it a proper rotation
    /// even for a left-handed file; the sensor's own axes are re-expressed the same way.
    pub fn rotation_to_canonical(self, q: DQuat) -> DQuat {
        let m = self.matrix();
        let r = m * DMat3::from_quat(q) * m.transpose();
        DQuat::from_mat3(&r).normalize()
    }

    /// The inverse of [`rotation_to_canonical`](Self::rotation_to_canonical).
    pub fn rotation_from_canonical(self, q: DQuat) -> DQuat {
        let m = self.matrix();
        let r = m.transpose() * DMat3::from_quat(q) * m;
        DQuat::from_mat3(&r).normalize()
    }
}

impl fmt::Display for AxisConvention {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "x→{} y→{} z→{}",
            self.images[0], self.images[1], self.images[2]
        )
    }
}

/// The order in which three Euler angles compose, outermost first: `Zyx` means
/// R = Rz(a)·Ry(b)·Rx(c) for angles `(a, b, c)` (intrinsic z, then y′, then x″).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[allow(missing_docs)]
pub enum EulerOrder {
    Zyx,
    Zxy,
    Yxz,
    Yzx,
    Xyz,
    Xzy,
}

impl EulerOrder {
    fn glam(self) -> EulerRot {
        match self {
            EulerOrder::Zyx => EulerRot::ZYX,
            EulerOrder::Zxy => EulerRot::ZXY,
            EulerOrder::Yxz => EulerRot::YXZ,
            EulerOrder::Yzx => EulerRot::YZX,
            EulerOrder::Xyz => EulerRot::XYZ,
            EulerOrder::Xzy => EulerRot::XZY,
        }
    }

    /// The angles `(a, b, c)` in degrees, in this order, of a rotation (the inverse of
    /// [`quat_from_euler_deg`]).
    pub fn angles_deg(self, q: DQuat) -> (f64, f64, f64) {
        let (a, b, c) = q.to_euler(self.glam());
        (a.to_degrees(), b.to_degrees(), c.to_degrees())
    }
}

/// The rotation R = R₁(a)·R₂(b)·R₃(c) for angles in degrees, the axes named by `order`.
///
/// Polhemus azimuth, elevation, roll are `(EulerOrder::Zyx, az, el, roll)`:
///
/// ```
/// use kokkaku_model::{EulerOrder, quat_from_euler_deg};
/// let q = quat_from_euler_deg(EulerOrder::Zyx, 90.0, 0.0, 0.0);
/// let x = q * glam::DVec3::X;
/// assert!((x - glam::DVec3::Y).length() < 1e-12);
/// ```
pub fn quat_from_euler_deg(order: EulerOrder, a: f64, b: f64, c: f64) -> DQuat {
    DQuat::from_euler(order.glam(), a.to_radians(), b.to_radians(), c.to_radians())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: DVec3, b: DVec3) -> bool {
        (a - b).length() < 1e-9
    }

    #[test]
    fn tracker_frame_is_right_handed_and_down_is_down() {
        let c = AxisConvention::TRACKER_Z_DOWN;
        assert!(c.is_valid());
        assert!(c.is_right_handed());
        let down = c.position_to_canonical(DVec3::new(0.0, 0.0, 1.0), LengthUnit::Metres);
        assert!(close(down, DVec3::NEG_Y));
    }

    #[test]
    fn z_up_is_right_handed() {
        assert!(AxisConvention::Z_UP.is_right_handed());
        assert_eq!(AxisConvention::Z_UP.file_up().to_string(), "+z");
    }

    #[test]
    fn euler_order_composes_outermost_first() {
        // Rz(90)·Rx(90): x′ of Rx leaves X alone, then Rz turns X into Y.
        let q = quat_from_euler_deg(EulerOrder::Zxy, 90.0, 90.0, 0.0);
        assert!(close(q * DVec3::X, DVec3::Y));
        // Rx(90) sends Y to Z; Rz(90) leaves Z alone.
        assert!(close(q * DVec3::Y, DVec3::Z));
        let (a, b, c) = EulerOrder::Zxy.angles_deg(q);
        assert!((a - 90.0).abs() < 1e-9 && (b - 90.0).abs() < 1e-9 && c.abs() < 1e-9);
    }

    #[test]
    fn rotation_round_trips_through_a_left_handed_convention() {
        let mirrored = AxisConvention {
            images: [
                SignedAxis::new(Axis::X, true),
                SignedAxis::new(Axis::Y, false),
                SignedAxis::new(Axis::Z, false),
            ],
        };
        assert!(!mirrored.is_right_handed());
        let q = quat_from_euler_deg(EulerOrder::Zyx, 30.0, -20.0, 75.0);
        let back = mirrored.rotation_from_canonical(mirrored.rotation_to_canonical(q));
        assert!(back.dot(q).abs() > 1.0 - 1e-12);
    }

    #[test]
    fn positions_round_trip_with_units() {
        let p = DVec3::new(1.0, -2.0, 3.5);
        let c = AxisConvention::TRACKER_Z_DOWN;
        let canon = c.position_to_canonical(p, LengthUnit::Inches);
        assert!(close(
            c.position_from_canonical(canon, LengthUnit::Inches),
            p
        ));
    }

    #[test]
    fn signed_axes_parse() {
        for a in SignedAxis::ALL {
            assert_eq!(a.to_string().parse::<SignedAxis>().unwrap(), a);
        }
        assert_eq!("-z".parse::<SignedAxis>().unwrap().to_string(), "-z");
        assert_eq!("y".parse::<SignedAxis>().unwrap().to_string(), "+y");
        assert!("w".parse::<SignedAxis>().is_err());
    }
}
