//! The arm's configuration: which branch of the inverse kinematics a pose is reached on.
//!
//! A six-axis arm reaches most poses in up to eight ways: the shoulder in front of or
//! behind its base axis, the elbow on one side or the other of the stretched arm, and the
//! wrist flipped or not. A controller moving from pose to pose keeps its configuration
//! (KUKA `Status`, ABB `confdata`, a UR program's joint targets), so a calibration's
//! groups all run on one branch unless a limit forces a change. Three signs describe the
//! branch, each flipping exactly at the corresponding singularity:
//!
//! - **shoulder**: the side of the wrist point relative to joint 1's axis, along the arm's
//!   forward direction (UR: the D-H wrist point `p5` on `x1`; other arms: the wrist
//!   centre, joint 5's origin, on the direction from joint 1's axis to joint 2's origin);
//! - **elbow**: the sign of `sin(q3 − q3*)`, `q3*` the angle that stretches the arm
//!   (largest distance from joint 2 to the wrist centre);
//! - **wrist**: the sign of `sin(q5 − q5*)`, `q5*` the angle that aligns joints 4 and 6.
//!
//! `q3*` and `q5*` are found once per chain, in closed form from three evaluations (the
//! squared distance and the axis dot product are `A + C·cos q + S·sin q`).

use super::chain::{Chain, Joints};
use super::ik_ur::UrGeometry;
use crate::math::Vec3;
use std::f64::consts::{FRAC_PI_2, PI};

/// One branch of the inverse kinematics (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ArmConfiguration {
    /// The wrist point is in front of joint 1's axis (along the arm's forward direction).
    pub shoulder_front: bool,
    /// `sin(q3 − q3*) ≥ 0`.
    pub elbow_positive: bool,
    /// `sin(q5 − q5*) ≥ 0`.
    pub wrist_positive: bool,
}

impl ArmConfiguration {
    /// `shoulder front, elbow +, wrist −`, for messages.
    pub fn describe(&self) -> String {
        let sign = |b: bool| if b { '+' } else { '−' };
        format!(
            "shoulder {}, elbow {}, wrist {}",
            if self.shoulder_front { "front" } else { "back" },
            sign(self.elbow_positive),
            sign(self.wrist_positive)
        )
    }

    /// KUKA's `Status` bits for this configuration (`'B010'`): bit 0 the wrist point
    /// behind axis A1 (overhead area), bit 1 `A3 ≥ φ` (φ the stretched arm), bit 2
    /// `A5 ≤ 0`. Meaningful when the chain's joint directions are KUKA's (the shipped
    /// KR 6 R900 sixx).
    pub fn kuka_status(&self) -> u8 {
        u8::from(!self.shoulder_front)
            | (u8::from(self.elbow_positive) << 1)
            | (u8::from(!self.wrist_positive) << 2)
    }
}

/// KUKA's `Turn` bits of joint angles `q`: bit `i` set when axis `i + 1` is negative.
pub fn kuka_turn(q: &Joints) -> u8 {
    (0..6).fold(0u8, |t, i| t | (u8::from(q[i] < 0.0) << i))
}

/// What a chain's configuration signs are measured against, found once per chain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConfigurationReference {
    /// `q3*`: joint 3's angle that stretches the arm, radians.
    pub elbow_stretched_rad: f64,
    /// `q5*`: joint 5's angle that aligns joints 4 and 6 (the one nearest 0), radians.
    pub wrist_aligned_rad: f64,
    /// Whether joint 2's origin is offset from joint 1's axis (then it gives the forward
    /// direction); otherwise the forward direction is `z2 × z1`.
    shoulder_offset: bool,
}

/// `atan2(S, C)` of `f(q) = A + C·cos q + S·sin q` from `f(0), f(π/2), f(π)`: the angle
/// of the maximum of `f`.
fn peak_angle(f0: f64, f_half: f64, f_pi: f64) -> f64 {
    let c = 0.5 * (f0 - f_pi);
    let a = 0.5 * (f0 + f_pi);
    let s = f_half - a;
    s.atan2(c)
}

impl ConfigurationReference {
    /// The reference of `chain`.
    pub fn of(chain: &Chain) -> Self {
        let at = |i: usize, v: f64| {
            let mut q = Joints::zeros();
            q[i] = v;
            chain.joint_frames(&q)
        };
        let reach2 = |v: f64| {
            let f = at(2, v);
            (f[4].translation - f[1].translation).norm_squared()
        };
        let elbow = peak_angle(reach2(0.0), reach2(FRAC_PI_2), reach2(PI));
        let align = |v: f64| {
            let f = at(4, v);
            f[3].rotation.column(2).dot(&f[5].rotation.column(2))
        };
        let mut wrist = peak_angle(align(0.0), align(FRAC_PI_2), align(PI));
        // Both q5* and q5* + π align the axes; take the one nearest 0.
        if wrist > FRAC_PI_2 {
            wrist -= PI;
        } else if wrist < -FRAC_PI_2 {
            wrist += PI;
        }
        let f = chain.joint_frames(&Joints::zeros());
        let z1 = f[0].rotation.column(2).into_owned();
        let offset = f[1].translation - f[0].translation;
        let radial = offset - z1 * z1.dot(&offset);
        ConfigurationReference {
            elbow_stretched_rad: elbow,
            wrist_aligned_rad: wrist,
            shoulder_offset: radial.norm() > 1e-3,
        }
    }

    /// The configuration of joint angles `q` on `chain` (`ur` its closed-form geometry,
    /// when it is a UR arm).
    pub fn configuration(
        &self,
        chain: &Chain,
        ur: Option<&UrGeometry>,
        q: &Joints,
    ) -> ArmConfiguration {
        let shoulder_front = match ur {
            Some(g) => {
                // The D-H wrist point p5 on x1 = (cos θ1, sin θ1, 0).
                let flange = chain.forward(q);
                let t06 = g.base.inverse()
                    * flange
                    * crate::robot::Pose::from_rotation(g.flange_rotation.transpose());
                let p5 = t06.translation - t06.rotation.column(2) * g.d6;
                let theta1 = q[0] + g.zero_offsets_rad[0];
                p5.x * theta1.cos() + p5.y * theta1.sin() >= 0.0
            }
            None => {
                let f = chain.joint_frames(q);
                let z1 = f[0].rotation.column(2).into_owned();
                let forward = if self.shoulder_offset {
                    let o = f[1].translation - f[0].translation;
                    o - z1 * z1.dot(&o)
                } else {
                    f[1].rotation.column(2).cross(&z1)
                };
                let w: Vec3 = f[4].translation - f[0].translation;
                w.dot(&forward) >= 0.0
            }
        };
        ArmConfiguration {
            shoulder_front,
            elbow_positive: (q[2] - self.elbow_stretched_rad).sin() >= 0.0,
            wrist_positive: (q[4] - self.wrist_aligned_rad).sin() >= 0.0,
        }
    }
}
