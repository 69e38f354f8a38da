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
use crate::math::{Mat3, Vec3, rot_x};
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
    /// How many of `joints` are valid (0 when the pose is out of reach, at most 8).
    pub count: usize,
    /// The target's D-H wrist point `p5` (D-H base frame), shared by every branch: it
    /// decides the shoulder's side ([`UrGeometry::shoulder_front`]).
    pub wrist_point: Vec3,
}

impl UrSolutions {
    /// The valid solutions.
    pub fn as_slice(&self) -> &[Joints] {
        &self.joints[..self.count]
    }

    /// Inserts `q`, whose squared distance to the seed is `d`, keeping the solutions
    /// sorted nearest first; `distances` holds the distances of those already in.
    #[inline]
    pub(crate) fn insert_by_distance(&mut self, distances: &mut [f64; 8], q: Joints, d: f64) {
        let mut k = self.count;
        while k > 0 && distances[k - 1] > d {
            self.joints[k] = self.joints[k - 1];
            distances[k] = distances[k - 1];
            k -= 1;
        }
        self.joints[k] = q;
        distances[k] = d;
        self.count += 1;
    }
}

const STRUCTURE_TOLERANCE: f64 = 1e-9;

/// Below this `|sin θ5|` the wrist is solved through the full transforms (consistent
/// with the chosen θ6) instead of the direct wrist-axis formula.
const WRIST_DIRECT_MIN_SIN: f64 = 1e-4;

/// How far above 1 the elbow cosine may round and still count as reachable.
const ELBOW_COSINE_SLACK: f64 = 1e-9;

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
    ///
    /// Trigonometry is kept to the inverse functions that produce the angles (24 calls for
    /// all eight branches); sines and cosines come from the geometry directly.
    pub fn solve_all(&self, target: &Pose, theta6_hint: f64) -> UrSolutions {
        let (t06, z6, p5) = self.wrist(target);
        let mut out = UrSolutions {
            joints: [Joints::zeros(); 8],
            count: 0,
            wrist_point: p5,
        };
        let Some(shoulders) = self.shoulders(&p5) else {
            return out;
        };
        for shoulder in shoulders {
            self.push_wrists(&mut out, &shoulder, &t06, &z6, &p5, theta6_hint);
        }
        out
    }

    /// The target of D-H frame 6 in the D-H base frame, its `z` axis, and the wrist
    /// point `p5 = p6 − d6·z6` for the flange pose `target`.
    #[inline]
    pub(crate) fn wrist(&self, target: &Pose) -> (Pose, Vec3, Vec3) {
        let t06 =
            self.base.inverse() * *target * Pose::from_rotation(self.flange_rotation.transpose());
        let z6 = t06.rotation.column(2).into_owned();
        let p5 = t06.translation - z6 * self.d6;
        (t06, z6, p5)
    }

    /// The D-H wrist point `p5` (D-H base frame) of the flange pose `target`: the same
    /// for every branch, it decides the shoulder's side.
    pub fn wrist_point(&self, target: &Pose) -> Vec3 {
        self.wrist(target).2
    }

    /// Whether joints `q` put the D-H wrist point `p5` in front of joint 1's axis:
    /// `p5·x1 ≥ 0` with `x1 = (cos θ1, sin θ1, 0)`, `θ1 = q1 + zero offset`.
    #[inline]
    pub fn shoulder_front(&self, q: &super::chain::Joints, p5: &Vec3) -> bool {
        let theta1 = q[0] + self.zero_offsets_rad[0];
        p5.x * theta1.cos() + p5.y * theta1.sin() >= 0.0
    }

    /// The two shoulder branches `θ1 = ψ + φ` and `θ1 = ψ + π − φ` for the wrist point
    /// `p5`; `None` when `p5` is inside the cylinder of radius `|d4|` about the base axis.
    #[inline]
    pub(crate) fn shoulders(&self, p5: &Vec3) -> Option<[Shoulder; 2]> {
        let radial = (p5.x * p5.x + p5.y * p5.y).sqrt();
        if radial.is_nan() || radial < self.d4.abs() || radial == 0.0 {
            return None;
        }
        let (sin_psi, cos_psi) = (p5.y / radial, p5.x / radial);
        let sin_phi = self.d4 / radial;
        let cos_phi = (1.0 - sin_phi * sin_phi).max(0.0).sqrt();
        let psi = p5.y.atan2(p5.x);
        let phi = sin_phi.asin();
        Some([
            Shoulder::new(
                psi + phi,
                sin_psi * cos_phi + cos_psi * sin_phi,
                cos_psi * cos_phi - sin_psi * sin_phi,
            ),
            Shoulder::new(
                psi + PI - phi,
                -(sin_psi * cos_phi - cos_psi * sin_phi),
                -(cos_psi * cos_phi + sin_psi * sin_phi),
            ),
        ])
    }

    /// Pushes the solutions of one shoulder branch: wrist up and down (`±θ5`), each with
    /// both elbows. `t06` is the target of D-H frame 6, `z6` its `z` axis, `p5` the
    /// wrist point.
    #[inline]
    fn push_wrists(
        &self,
        out: &mut UrSolutions,
        shoulder: &Shoulder,
        t06: &Pose,
        z6: &Vec3,
        p5: &Vec3,
        theta6_hint: f64,
    ) {
        let Some(frame) = self.wrist_frame(shoulder, t06, z6, theta6_hint) else {
            return;
        };
        let mut theta234_up = f64::NAN;
        for sign5 in [1.0, -1.0] {
            let branch = self.wrist_branch(&frame, shoulder, p5, sign5, theta234_up);
            if !branch.flipped {
                theta234_up = branch.theta234();
            }
            if let Some(elbow) = self.elbow(branch.x, branch.y) {
                for sign3 in [1.0, -1.0] {
                    out.joints[out.count] = self.leaf(&branch, &elbow, sign3);
                    out.count += 1;
                }
            }
        }
    }

    /// What both wrist branches of one shoulder share; `None` when the wrist axis cannot
    /// reach the target's (`|cos θ5| > 1`).
    #[inline]
    pub(crate) fn wrist_frame(
        &self,
        shoulder: &Shoulder,
        t06: &Pose,
        z6: &Vec3,
        theta6_hint: f64,
    ) -> Option<WristFrame> {
        let (s1, c1, z1) = (shoulder.sin, shoulder.cos, shoulder.z1);
        let r = &t06.rotation;
        let c5 = z6.dot(&z1);
        if c5.abs() > 1.0 + 1e-12 {
            return None;
        }
        let c5 = c5.clamp(-1.0, 1.0);
        let w0 = r.column(0).dot(&z1);
        let w1 = r.column(1).dot(&z1);
        // z1ᵀR = (s5·c6, −s5·s6, c5): |sin θ5| from the first two, accurate near 0.
        let s5_abs = (w0 * w0 + w1 * w1).sqrt();
        let acos5 = s5_abs.atan2(c5);
        // A = T01⁻¹·T06 with T01 = Rz(θ1)·Tz(d1)·Rx(π/2): R01 = [[c1, 0, s1], [s1, 0, −c1], [0, 1, 0]].
        let r01 = Mat3::new(c1, 0.0, s1, s1, 0.0, -c1, 0.0, 1.0, 0.0);
        let r10 = r01.transpose();
        let a = Pose {
            rotation: r10 * r,
            translation: r10 * (t06.translation - Vec3::new(0.0, 0.0, self.d1)),
        };
        // The wrist flip (−θ5, θ6 + π) gives θ234 + π (R46' = Ry(π)·R46), so θ6 and
        // θ234 need one atan2 each per shoulder.
        let (theta6_up, s6_up, c6_up) = if s5_abs < 1e-12 {
            let (s, c) = theta6_hint.sin_cos();
            (theta6_hint, s, c)
        } else {
            let (y6, x6) = (-w1, w0);
            let h = (y6 * y6 + x6 * x6).sqrt();
            (y6.atan2(x6), y6 / h, x6 / h)
        };
        Some(WristFrame {
            c5,
            s5_abs,
            acos5,
            a,
            theta6_up,
            s6_up,
            c6_up,
            z1_cross_z6: z1.cross(z6),
        })
    }

    /// `θ5` and `θ6` of the wrist branch `sign5` (`+1` up, `−1` flipped) of `frame`,
    /// without the rest of the branch.
    #[inline]
    pub(crate) fn wrist_angles(frame: &WristFrame, sign5: f64) -> (f64, f64) {
        let flipped = sign5 < 0.0 && frame.s5_abs >= 1e-12;
        let theta6 = if flipped {
            frame.theta6_up + PI
        } else {
            frame.theta6_up
        };
        (sign5 * frame.acos5, theta6)
    }

    /// The wrist branch `sign5` (`+1` up, `−1` flipped) of one shoulder: `[θ1, θ234, θ5,
    /// θ6]` and the wrist centre in the plane of joints 2 and 3. `theta234_up` is the up
    /// branch's `θ234` (NaN when not known: computed again).
    #[inline]
    pub(crate) fn wrist_branch(
        &self,
        frame: &WristFrame,
        shoulder: &Shoulder,
        p5: &Vec3,
        sign5: f64,
        theta234_up: f64,
    ) -> WristBranch {
        let (s1, c1, z1) = (shoulder.sin, shoulder.cos, shoulder.z1);
        let s5_abs = frame.s5_abs;
        let s5 = sign5 * s5_abs;
        let theta5 = sign5 * frame.acos5;
        let flipped = sign5 < 0.0 && s5_abs >= 1e-12;
        let (theta6, s6, c6) = if flipped {
            (frame.theta6_up + PI, -frame.s6_up, -frame.c6_up)
        } else {
            (frame.theta6_up, frame.s6_up, frame.c6_up)
        };
        let (theta234, x, y) = if s5_abs > WRIST_DIRECT_MIN_SIN {
            // Away from the wrist singularity: z4 = (z1 × z6)/sin θ5 and x4 = z1 × z4
            // (y4 = z1), so the wrist position and θ234 need no θ6.
            let z4 = frame.z1_cross_z6 / s5;
            let p4 = p5 - z4 * self.d5;
            let x4 = z1.cross(&z4);
            let theta234 = if flipped && theta234_up.is_finite() {
                theta234_up + PI
            } else {
                x4.z.atan2(x4.x * c1 + x4.y * s1)
            };
            (theta234, c1 * p4.x + s1 * p4.y, p4.z - self.d1)
        } else {
            self.wrist_through_transforms(&frame.a, frame.c5, s5, c6, s6)
        };
        WristBranch {
            wrist: [shoulder.theta1, theta234, theta5, theta6],
            x,
            y,
            flipped,
        }
    }

    /// `(θ234, x, y)` near the wrist singularity from `A = T01⁻¹·T06`, the wrist
    /// `cos θ5, sin θ5` and the chosen `cos θ6, sin θ6`: `(x, y)` is the wrist centre in
    /// the plane of joints 2 and 3.
    #[inline]
    fn wrist_through_transforms(
        &self,
        a: &Pose,
        c5: f64,
        s5: f64,
        c6: f64,
        s6: f64,
    ) -> (f64, f64, f64) {
        // T46 = T45·T56 = Rz(θ5)·Tz(d5)·Rx(−π/2)·Rz(θ6)·Tz(d6), with
        // Rz(θ5)·Rx(−π/2) = [[c5, 0, −s5], [s5, 0, c5], [0, −1, 0]]; T14 = A·T46⁻¹.
        // Consistent with the chosen θ6, so exact even at the singularity.
        let r45 = Mat3::new(c5, 0.0, -s5, s5, 0.0, c5, 0.0, -1.0, 0.0);
        let r56 = Mat3::new(c6, -s6, 0.0, s6, c6, 0.0, 0.0, 0.0, 1.0);
        let r46 = r45 * r56;
        let p46 = Vec3::new(0.0, 0.0, self.d5) + r45.column(2) * self.d6;
        let r14 = a.rotation * r46.transpose();
        let p14 = a.translation - r14 * p46;
        (r14[(1, 0)].atan2(r14[(0, 0)]), p14.x, p14.y)
    }

    /// What both elbows (`±θ3`) of a wrist branch whose wrist centre is at `(x, y)` in
    /// the plane of joints 2 and 3 share; `None` when out of reach.
    #[inline]
    pub(crate) fn elbow(&self, x: f64, y: f64) -> Option<Elbow> {
        let (a2, a3) = (self.a2, self.a3);
        let c3 = (x * x + y * y - a2 * a2 - a3 * a3) / (2.0 * a2 * a3);
        // A stretched elbow computes |c3| a little above 1 by rounding (more so near
        // the wrist singularity); 1e-9 in c3 is at most ~3e-10 m of reach.
        if c3.abs() > 1.0 + ELBOW_COSINE_SLACK {
            return None;
        }
        let c3 = c3.clamp(-1.0, 1.0);
        let s3_abs = (1.0 - c3 * c3).max(0.0).sqrt();
        let acos3 = s3_abs.atan2(c3);
        let alpha = y.atan2(x);
        let beta = (a3 * s3_abs).atan2(a2 + a3 * c3);
        Some(Elbow { acos3, alpha, beta })
    }

    /// The solution of wrist branch `branch` with elbow `sign3` (`+1`, `−1`) of `elbow`,
    /// each joint wrapped to (−π, π].
    #[inline]
    pub(crate) fn leaf(&self, branch: &WristBranch, elbow: &Elbow, sign3: f64) -> Joints {
        let [theta1, theta234, theta5, theta6] = branch.wrist;
        let theta3 = sign3 * elbow.acos3;
        let theta2 = elbow.alpha - sign3 * elbow.beta;
        let theta4 = theta234 - theta2 - theta3;
        let raw = [theta1, theta2, theta3, theta4, theta5, theta6];
        let mut q = Joints::zeros();
        for i in 0..JOINT_COUNT {
            q[i] = wrap_angle(raw[i] - self.zero_offsets_rad[i]);
        }
        q
    }
}

/// What both wrist branches (`±θ5`) of one shoulder share ([`UrGeometry::wrist_frame`]).
#[derive(Clone, Copy)]
pub(crate) struct WristFrame {
    c5: f64,
    s5_abs: f64,
    acos5: f64,
    /// `T01⁻¹·T06`.
    a: Pose,
    theta6_up: f64,
    s6_up: f64,
    c6_up: f64,
    z1_cross_z6: Vec3,
}

/// One wrist branch of one shoulder ([`UrGeometry::wrist_branch`]).
#[derive(Clone, Copy)]
pub(crate) struct WristBranch {
    /// `[θ1, θ234, θ5, θ6]`.
    wrist: [f64; 4],
    /// The wrist centre in the plane of joints 2 and 3.
    pub(crate) x: f64,
    pub(crate) y: f64,
    /// The flipped wrist (`−θ5`, `θ6 + π`) of a non-singular one.
    pub(crate) flipped: bool,
}

impl WristBranch {
    /// Its `θ234`.
    #[inline]
    pub(crate) fn theta234(&self) -> f64 {
        self.wrist[1]
    }
}

/// What both elbows of one wrist branch share ([`UrGeometry::elbow`]).
#[derive(Clone, Copy)]
pub(crate) struct Elbow {
    /// `|θ3|`.
    acos3: f64,
    alpha: f64,
    beta: f64,
}

/// One shoulder branch: `θ1`, its sine and cosine, and the joint-2 axis
/// `z1 = (sin θ1, −cos θ1, 0)`.
#[derive(Clone, Copy)]
pub(crate) struct Shoulder {
    pub(crate) theta1: f64,
    sin: f64,
    cos: f64,
    z1: Vec3,
}

impl Shoulder {
    #[inline]
    fn new(theta1: f64, sin: f64, cos: f64) -> Self {
        Shoulder {
            theta1,
            sin,
            cos,
            z1: Vec3::new(sin, -cos, 0.0),
        }
    }
}

/// An angle wrapped into (−π, π].
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    if !a.is_finite() {
        return a;
    }
    let mut w = a;
    if w.abs() > 8.0 * PI {
        w -= TAU * ((w + PI) / TAU).floor();
    }
    while w > PI {
        w -= TAU;
    }
    while w <= -PI {
        w += TAU;
    }
    w
}

/// `angle + 2πk` nearest to `reference` inside `[lower, upper]`, if any.
#[inline]
pub(crate) fn nearest_equivalent(
    angle: f64,
    reference: f64,
    lower: f64,
    upper: f64,
) -> Option<f64> {
    if !(lower.is_finite() && upper.is_finite()) {
        let k = ((reference - angle) / TAU).round();
        return Some(angle + TAU * k);
    }
    let k = ((reference - angle) / TAU).round();
    // The equivalent nearest the reference, when it is within the limits (almost always).
    let nearest = angle + TAU * k;
    if nearest >= lower && nearest <= upper {
        return Some(nearest);
    }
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
        wrist_point: raw.wrist_point,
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
        out.insert_by_distance(&mut distances, s, (s - seed).norm_squared());
    }
    if out.count == 0 {
        return Err(first_violation.unwrap_or(IkError::Unreachable {
            position_error_m: f64::NAN,
            rotation_error_rad: f64::NAN,
        }));
    }
    Ok(out)
}
