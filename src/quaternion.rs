//! The quaternion q = w + x i + y j + z k (Hamilton: i² = j² = k² = ijk = −1, so ij = k) and its
//! algebra. Nothing here normalises: a quaternion is four numbers until it is used as a rotation
//! (see [`crate::rotation::Rotation`]).

/// A quaternion with named components, so scalar-first / scalar-last order cannot be confused.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Quaternion {
    pub w: f64,
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

impl Quaternion {
    pub const IDENTITY: Quaternion = Quaternion { w: 1.0, x: 0.0, y: 0.0, z: 0.0 };
    pub const ZERO: Quaternion = Quaternion { w: 0.0, x: 0.0, y: 0.0, z: 0.0 };

    #[must_use]
    pub const fn from_wxyz(w: f64, x: f64, y: f64, z: f64) -> Self {
        Quaternion { w, x, y, z }
    }

    /// Scalar-last order, as scipy, ROS and Eigen's storage use.
    #[must_use]
    pub const fn from_xyzw(x: f64, y: f64, z: f64, w: f64) -> Self {
        Quaternion { w, x, y, z }
    }

    #[must_use]
    pub const fn to_wxyz(self) -> [f64; 4] {
        [self.w, self.x, self.y, self.z]
    }

    #[must_use]
    pub const fn to_xyzw(self) -> [f64; 4] {
        [self.x, self.y, self.z, self.w]
    }

    #[must_use]
    pub fn is_finite(self) -> bool {
        self.w.is_finite() && self.x.is_finite() && self.y.is_finite() && self.z.is_finite()
    }

    #[must_use]
    pub fn max_abs(self) -> f64 {
        self.w.abs().max(self.x.abs()).max(self.y.abs()).max(self.z.abs())
    }

    /// q and −q are the same rotation; the canonical one has w > 0, or, where w = 0, the first
    /// non-zero of x, y, z positive. Negative zeros are turned into +0 so that the canonical
    /// form is unique to the bit.
    #[must_use]
    pub fn canonical(self) -> Self {
        let negate = if self.w != 0.0 {
            self.w < 0.0
        } else if self.x != 0.0 {
            self.x < 0.0
        } else if self.y != 0.0 {
            self.y < 0.0
        } else {
            self.z < 0.0
        };
        let q = if negate { self.scale(-1.0) } else { self };
        Quaternion { w: q.w + 0.0, x: q.x + 0.0, y: q.y + 0.0, z: q.z + 0.0 }
    }

    #[must_use]
    pub fn scale(self, s: f64) -> Self {
        Quaternion { w: self.w * s, x: self.x * s, y: self.y * s, z: self.z * s }
    }
}

/// Layouts of a flat batch of quaternions: `[w, x, y, z, ...]` by default, or scalar-last.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Layout {
    #[default]
    Wxyz,
    Xyzw,
}

impl Layout {
    #[must_use]
    pub const fn as_str(self) -> &'static str {
        match self {
            Layout::Wxyz => "wxyz",
            Layout::Xyzw => "xyzw",
        }
    }

    #[must_use]
    pub const fn read(self, c: [f64; 4]) -> Quaternion {
        match self {
            Layout::Wxyz => Quaternion::from_wxyz(c[0], c[1], c[2], c[3]),
            Layout::Xyzw => Quaternion::from_xyzw(c[0], c[1], c[2], c[3]),
        }
    }

    #[must_use]
    pub const fn write(self, q: Quaternion) -> [f64; 4] {
        match self {
            Layout::Wxyz => q.to_wxyz(),
            Layout::Xyzw => q.to_xyzw(),
        }
    }
}
