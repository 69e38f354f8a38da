//! The closed-form inverse kinematics of Universal Robots arms (standard D-H with
//! `α = [π/2, 0, 0, π/2, −π/2, 0]`, parameters `d1, a2, a3, d4, d5, d6`): all eight
//! branches (shoulder left/right × wrist up/down × elbow up/down).
//!
//! Derivation (frame `i` from D-H `Rz(θi)·Tz(di)·Tx(ai)·Rx(αi)`): the wrist point
//! `p5 = p − d6·z6` has the constant component `d4` along `z1 = (sin θ1, −cos θ1, 0)`,
//! which gives `θ1`; `cos θ5 = z6·z1`; the row `z1ᵀR = (s5 c6, −s5 s6, c5)` gives `θ6`;
//! `T14 = T01⁻¹ T06 T56⁻¹ T45⁻¹` leaves a planar two-link problem for `θ2, θ3` and
//! `θ4 = θ234 − θ2 − θ3`.

use super::chain::{Chain, JOINT_COUNT, Joints};
use super::ik_error::IkError;
use super::pose::Pose;
use crate::math::{Mat3, Vec3, rot_x, rot_z};
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// The D-H parameters of a UR arm, plus the fixed base and flange transforms of the
/// chain it was recognised in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UrGeometry {
    /// `d1`, metres.
    pub d1: f64,
    /// `a2`, metres (negative on UR arms).
    pub a2: f64,
    /// `a3`, metres (negative on UR arms).
    pub a3: f64,
    /// `d4`, metres.
    pub d4: f64,
    /// `d5`, metres.
    pub d5: f64,
    /// `d6`, metres.
    pub d6: f64,
    /// The D-H base frame in the chain's base frame (identity for the shipped URDFs).
    pub base: Pose,
    /// The rotation from D-H frame 6 to the chain's flange (identity for the shipped URDFs).
    pub flange_rotation: Mat3,
    /// The chain's joint zero offsets, radians (zero for a nominal model).
    pub zero_offsets_rad: [f64; JOINT_COUNT],
}

/// Up to eight closed-form solutions, without allocation.
#[derive(Debug, Clone, Copy)]
pub struct UrSolutions {
    /// The solutions; only the first `count` are valid.
    pub joints: [Joints; 8],
    /// How many are valid.
    pub count: usize,
}

impl UrSolutions {
    /// The valid solutions.
    pub fn as_slice(&self) -> &[Joints] {
        &self.joints[..self.count]
    }
}

const STRUCTURE_TOLERANCE: f64 = 1e-9;

fn close(a: &Mat3, b: &Mat3) -> bool {
    (a - b).amax() < STRUCTURE_TOLERANCE
}

impl UrGeometry {
    /// Recognises a UR-type chain and reads its D-H parameters, or `None` when the chain
    /// has another structure (then use damped least squares).
    pub fn from_chain(chain: &Chain) -> Option<UrGeometry> {
        let o = &chain.origins;
        let t = |i: usize| o[i].translation;
        let zero_xy = |v: Vec3| v.x.abs() < STRUCTURE_TOLERANCE && v.y.abs() < STRUCTURE_TOLERANCE;
        let zero_yz = |v: Vec3| v.y.abs() < STRUCTURE_TOLERANCE && v.z.abs() < STRUCTURE_TOLERANCE;
        let rx_pos = rot_x(FRAC_PI_2);
        let rx_neg = rot_x(-FRAC_PI_2);
        let ident = Mat3::identity();
        let ok = zero_xy(t(1))
            && close(&o[1].rotation, &rx_pos)
            && zero_yz(t(2))
            && close(&o[2].rotation, &ident)
            && zero_yz(t(3))
            && close(&o[3].rotation, &ident)
            && zero_xy(t(4))
            && close(&o[4].rotation, &rx_pos)
            && zero_xy(t(5))
            && close(&o[5].rotation, &rx_neg)
            && zero_xy(chain.flange.translation);
        if !ok {
            return None;
        }
        let g = UrGeometry {
            d1: t(1).z,
            a2: t(2).x,
            a3: t(3).x,
            d4: t(4).z,
            d5: t(5).z,
            d6: chain.flange.translation.z,
            base: o[0],
            flange_rotation: chain.flange.rotation,
            zero_offsets_rad: chain.zero_offsets_rad,
        };
        (g.a2.abs() > 1e-6 && g.a3.abs() > 1e-6).then_some(g)
    }

    /// Every closed-form solution of `flange = target` (joint angles wrapped to (−π, π],
    /// limits not applied). Singular wrists (`sin θ5 = 0`) take `θ6` from `theta6_hint`.
    pub fn solve_all(&self, target: &Pose, theta6_hint: f64) -> UrSolutions {
        let mut out = UrSolutions {
            joints: [Joints::zeros(); 8],
            count: 0,
        };
        // Target of D-H frame 6 in the D-H base frame.
        let t06 =
            self.base.inverse() * *target * Pose::from_rotation(self.flange_rotation.transpose());
        let r = &t06.rotation;
        let p = t06.translation;
        let z6 = r.column(2).into_owned();
        let p5 = p - z6 * self.d6;
        let radial = p5.x.hypot(p5.y);
        if radial < self.d4.abs() {
            return out;
        }
        let psi = p5.y.atan2(p5.x);
        let phi = (self.d4 / radial).clamp(-1.0, 1.0).asin();
        for theta1 in [psi + phi, psi + PI - phi] {
            let (s1, c1) = theta1.sin_cos();
            let z1 = Vec3::new(s1, -c1, 0.0);
            let c5 = z6.dot(&z1);
            if c5.abs() > 1.0 + 1e-12 {
                continue;
            }
            let acos5 = c5.clamp(-1.0, 1.0).acos();
            for theta5 in [acos5, -acos5] {
                let s5 = theta5.sin();
                let theta6 = if s5.abs() < 1e-12 {
                    theta6_hint
                } else {
                    let w0 = r.column(0).dot(&z1);
                    let w1 = r.column(1).dot(&z1);
                    (-w1 / s5).atan2(w0 / s5)
                };
                let t01 = Pose::new(
                    rot_z(theta1) * rot_x(FRAC_PI_2),
                    Vec3::new(0.0, 0.0, self.d1),
                );
                let t45 = Pose::new(
                    rot_z(theta5) * rot_x(-FRAC_PI_2),
                    rot_z(theta5) * Vec3::new(0.0, 0.0, self.d5),
                );
                let t56 = Pose::new(rot_z(theta6), Vec3::new(0.0, 0.0, self.d6));
                let t14 = t01.inverse() * t06 * t56.inverse() * t45.inverse();
                let theta234 = t14.rotation[(1, 0)].atan2(t14.rotation[(0, 0)]);
                let x = t14.translation.x;
                let y = t14.translation.y;
                let c3 = (x * x + y * y - self.a2 * self.a2 - self.a3 * self.a3)
                    / (2.0 * self.a2 * self.a3);
                if c3.abs() > 1.0 + 1e-12 {
                    continue;
                }
                let acos3 = c3.clamp(-1.0, 1.0).acos();
                for theta3 in [acos3, -acos3] {
                    let (s3, c3) = theta3.sin_cos();
                    let theta2 = y.atan2(x) - (self.a3 * s3).atan2(self.a2 + self.a3 * c3);
                    let theta4 = theta234 - theta2 - theta3;
                    let mut q = Joints::from([theta1, theta2, theta3, theta4, theta5, theta6]);
                    for i in 0..JOINT_COUNT {
                        q[i] = wrap_angle(q[i] - self.zero_offsets_rad[i]);
                    }
                    out.joints[out.count] = q;
                    out.count += 1;
                }
            }
        }
        out
    }
}

/// An angle wrapped into (−π, π].
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    let w = a - TAU * ((a + PI) / TAU).floor();
    if w <= -PI { w + TAU } else { w }
}

/// `angle + 2πk` nearest to `reference` inside `[lower, upper]`, if any.
#[inline]
fn nearest_equivalent(angle: f64, reference: f64, lower: f64, upper: f64) -> Option<f64> {
    if !(lower.is_finite() && upper.is_finite()) {
        let k = ((reference - angle) / TAU).round();
        return Some(angle + TAU * k);
    }
    let k = ((reference - angle) / TAU).round();
    let mut best: Option<f64> = None;
    for dk in [-1.0, 0.0, 1.0, -2.0, 2.0] {
        let c = angle + TAU * (k + dk);
        if c >= lower && c <= upper {
            match best {
                Some(b) if (b - reference).abs() <= (c - reference).abs() => {}
                _ => best = Some(c),
            }
        }
    }
    best
}

/// Every closed-form solution inside the joint limits, each joint moved by whole turns to
/// lie nearest `seed`, sorted nearest-first (Euclidean distance in joint space).
pub fn solve_ur_within_limits(
    geometry: &UrGeometry,
    chain: &Chain,
    target: &Pose,
    seed: &Joints,
) -> Result<UrSolutions, IkError> {
    let raw = geometry.solve_all(target, seed[5]);
    if raw.count == 0 {
        return Err(IkError::Unreachable {
            position_error_m: f64::NAN,
            rotation_error_rad: f64::NAN,
        });
    }
    let mut out = UrSolutions {
        joints: [Joints::zeros(); 8],
        count: 0,
    };
    let mut distances = [0.0; 8];
    let mut first_violation: Option<IkError> = None;
    'branches: for q in raw.as_slice() {
        let mut s = *q;
        for i in 0..JOINT_COUNT {
            match nearest_equivalent(q[i], seed[i], chain.lower_rad[i], chain.upper_rad[i]) {
                Some(v) => s[i] = v,
                None => {
                    first_violation.get_or_insert(IkError::JointLimit {
                        joint: i,
                        needed_rad: q[i],
                        lower_rad: chain.lower_rad[i],
                        upper_rad: chain.upper_rad[i],
                    });
                    continue 'branches;
                }
            }
        }
        let d = (s - seed).norm_squared();
        // Insertion sort by distance.
        let mut k = out.count;
        while k > 0 && distances[k - 1] > d {
            out.joints[k] = out.joints[k - 1];
            distances[k] = distances[k - 1];
            k -= 1;
        }
        out.joints[k] = s;
        distances[k] = d;
        out.count += 1;
    }
    if out.count == 0 {
        return Err(first_violation.unwrap_or(IkError::Unreachable {
            position_error_m: f64::NAN,
            rotation_error_rad: f64::NAN,
        }));
    }
    Ok(out)
}
