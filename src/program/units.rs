//! Every controller's units and conventions, in one place.
//!
//! - UR (URScript): metres, rotation vectors (radians), joints in radians.
//! - KUKA (KRL): millimetres, `A, B, C` in degrees (`R = Rz(A)·Ry(B)·Rx(C)`), `Status`
//!   and `Turn` of the configuration, joints in degrees.
//! - ABB (RAPID): millimetres, unit quaternion `q1..q4` (`q1` the scalar part),
//!   `confdata [cf1, cf4, cf6, cfx]`, joints in degrees.
//!
//! Numbers are written with [`SIGNIFICANT_DIGITS`] significant digits (at least 9, as
//! the recorder protocol asks), in fixed notation (no controller language here reads an
//! exponent reliably).

use crate::math::{Mat3, Vec3, matrix_to_abc, matrix_to_quaternion, matrix_to_rotvec, to_mm};
use crate::robot::configuration::kuka_turn;
use crate::robot::{ArmConfiguration, Joints};

/// Significant digits of every number a program carries.
pub const SIGNIFICANT_DIGITS: i32 = 10;

/// The most decimals a number is written with (values below 1e-5 lose significant
/// digits, not absolute precision: 1e-15 of a metre or a radian).
const MAX_DECIMALS: i32 = 15;

/// Values below this magnitude are written as `0.0` (rounding residue such as 1e-17 of
/// a rotation vector's component; 1e-13 m or rad is far below any controller's
/// resolution).
const ZERO_BELOW: f64 = 1e-13;

/// `x` in fixed notation with [`SIGNIFICANT_DIGITS`] significant digits (magnitudes
/// below 1e-13, and `-0`, written as `0.0`).
pub fn num(x: f64) -> String {
    if x.abs() < ZERO_BELOW || !x.is_finite() {
        return "0.0".into();
    }
    let magnitude = x.abs().log10().floor() as i32;
    let decimals = (SIGNIFICANT_DIGITS - 1 - magnitude).clamp(1, MAX_DECIMALS) as usize;
    format!("{x:.decimals$}")
}

/// The controller a program is written for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Target {
    /// Universal Robots, URScript.
    UrScript,
    /// KUKA, KRL.
    Krl,
    /// ABB, RAPID.
    Rapid,
}

impl Target {
    /// The name `--target` takes and the protocol's `target=`.
    pub fn name(self) -> &'static str {
        match self {
            Target::UrScript => "urscript",
            Target::Krl => "krl",
            Target::Rapid => "rapid",
        }
    }

    /// The target called `name`.
    pub fn by_name(name: &str) -> Option<Self> {
        [Target::UrScript, Target::Krl, Target::Rapid]
            .into_iter()
            .find(|t| t.name() == name)
    }

    /// The touch-log header the program sends (the protocol's, item 2).
    pub fn header(self) -> &'static str {
        match self {
            Target::UrScript => {
                "seq,stylus,group,kind,x_m,y_m,z_m,rotvec_x_rad,rotvec_y_rad,rotvec_z_rad,j1_rad,j2_rad,j3_rad,j4_rad,j5_rad,j6_rad"
            }
            Target::Krl => {
                "seq,stylus,group,kind,x_mm,y_mm,z_mm,a_deg,b_deg,c_deg,j1_deg,j2_deg,j3_deg,j4_deg,j5_deg,j6_deg"
            }
            Target::Rapid => {
                "seq,stylus,group,kind,x_mm,y_mm,z_mm,q1,q2,q3,q4,j1_deg,j2_deg,j3_deg,j4_deg,j5_deg,j6_deg"
            }
        }
    }

    /// A position (metres) in the controller's unit.
    pub fn length(self, metres: f64) -> f64 {
        match self {
            Target::UrScript => metres,
            Target::Krl | Target::Rapid => to_mm(metres),
        }
    }

    /// A position vector (metres) in the controller's unit.
    pub fn position(self, p: &Vec3) -> [f64; 3] {
        [self.length(p.x), self.length(p.y), self.length(p.z)]
    }

    /// A joint angle (radians) in the controller's unit.
    pub fn angle(self, radians: f64) -> f64 {
        match self {
            Target::UrScript => radians,
            Target::Krl | Target::Rapid => radians.to_degrees(),
        }
    }

    /// Joint angles (radians) in the controller's unit.
    pub fn joints(self, q: &Joints) -> [f64; 6] {
        std::array::from_fn(|i| self.angle(q[i]))
    }

    /// The controller's orientation values of `r`: the rotation vector (UR, radians),
    /// `A, B, C` (KUKA, degrees) or `q1..q4` (ABB).
    pub fn orientation(self, r: &Mat3) -> Vec<f64> {
        match self {
            Target::UrScript => {
                let v = matrix_to_rotvec(r);
                vec![v.x, v.y, v.z]
            }
            Target::Krl => {
                let (a, b, c) = matrix_to_abc(r);
                vec![a.to_degrees(), b.to_degrees(), c.to_degrees()]
            }
            Target::Rapid => {
                let (w, x, y, z) = matrix_to_quaternion(r);
                vec![w, x, y, z]
            }
        }
    }
}

/// KUKA's `Status` and `Turn` of joints `q` on configuration `c`.
pub fn kuka_status_turn(c: &ArmConfiguration, q: &Joints) -> (u8, u8) {
    (c.kuka_status(), kuka_turn(q))
}

/// ABB's quadrant of a joint angle (radians): `floor(angle / 90°)` (0 for [0°, 90°),
/// −1 for [−90°, 0°), …).
pub fn abb_quadrant(radians: f64) -> i32 {
    (radians.to_degrees() / 90.0).floor() as i32
}

/// ABB's `confdata [cf1, cf4, cf6, cfx]` of joints `q` on configuration `c`: the
/// quadrants of axes 1, 4 and 6, and `cfx` from the wrist centre's side of axis 1
/// (4 when behind), its side of the lower arm (2 when backward: the elbow sign
/// negative) and the sign of axis 5 (1 when negative). The `cfx` mapping follows ABB's
/// table for six-axis arms read onto [`ArmConfiguration`]; it is not checked on a
/// controller (the program reaches every group start by its joint target).
pub fn abb_confdata(c: &ArmConfiguration, q: &Joints) -> [i32; 4] {
    let cfx = 4 * i32::from(!c.shoulder_front)
        + 2 * i32::from(!c.elbow_positive)
        + i32::from(!c.wrist_positive);
    [
        abb_quadrant(q[0]),
        abb_quadrant(q[3]),
        abb_quadrant(q[5]),
        cfx,
    ]
}

/// `values` as numbers separated by `sep`.
pub fn join(values: &[f64], sep: &str) -> String {
    values.iter().map(|v| num(*v)).collect::<Vec<_>>().join(sep)
}
