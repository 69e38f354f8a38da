//! Direction-dependent lost motion (gear backlash) of the robot's joints.
//!
//! Each joint drives its output through a gear train with backlash `b_i` (a dead band
//! of the output against the motor). The controller commands and records the
//! motor-side angle (motor encoders do not see the play after them); the output, and
//! so the true flange, lags it. During a probing move every joint turns at a constant
//! rate (the move's joint motion per metre `dq`, over the approach's length `L`), and
//! friction at the output keeps the output against the driving flank: once the motor
//! has turned through half the play from the centre, the output lags by `b_i/2`,
//! opposite to the joint's motion.
//!
//! The model is deterministic given the move (no random draws):
//!
//! ```text
//! offset_i = −clamp(dq_i·L, −b_i/2, +b_i/2)
//! true joints = commanded joints + offset
//! ```
//!
//! The approach starts with every joint at the centre of its play (ASSUMED: what the
//! previous move left is not modelled), so a joint that turns through less than `b_i/2`
//! during the approach lags by what it turned; any other lags by the full `b_i/2`. The
//! centre of the play is the zero the kinematic calibration sees (a calibration from
//! moves in all directions averages the two flanks).
//!
//! Which lost motion `b_i` stands for depends on what holds the output. A joint that no
//! steady torque loads (the base about a vertical axis, a lightly loaded wrist joint)
//! rests on the flank the friction of the move pushes it to: `b_i` is its full play. A
//! joint whose gravity torque outweighs the friction and inertia torques of a slow
//! probing move (the shoulder and elbow of an arm reaching out) rests on the one flank
//! gravity picks, whatever the direction of motion: that one-sided part is constant
//! while the torque keeps its sign, a joint zero offset, which the kinematic error
//! model's `joint_zero_offset_deg` already covers. What still reverses with the motion
//! on such a joint is the gear's wind-up under the friction torque (the output carries
//! gravity plus or minus friction): `b_i` is then twice the friction torque over the
//! gear's torsional stiffness, not the play.
//!
//! Recorded joints are motor-side (ASSUMED): an arm that reads its joints at the
//! output would record the true angles and see no lost motion in its recorded poses.

use crate::robot::Joints;

/// Lost motion of every joint, SI units.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LostMotion {
    /// The direction-dependent lost motion of each joint, radians: the full backlash of
    /// its gear train, or the part of it that reverses with the motion (module docs)
    /// (default: 0).
    pub backlash: Joints,
}

impl LostMotion {
    /// Whether every joint is free of backlash: the true joints are the commanded ones.
    pub fn is_zero(&self) -> bool {
        self.backlash.iter().all(|&b| b == 0.0)
    }

    /// The lost motion of one move whose joints turn by `dq` per metre along an approach
    /// of `approach` metres.
    pub fn for_move(&self, dq: &Joints, approach: f64) -> MoveLostMotion {
        MoveLostMotion {
            offsets: (!self.is_zero()).then(|| self.offsets(dq, approach)),
        }
    }

    /// The output-side offsets of the joints (true minus commanded, radians) at the end
    /// of an approach of `approach` metres along which the joints turn by `dq` per
    /// metre: `−clamp(dq_i·approach, −b_i/2, b_i/2)`.
    pub fn offsets(&self, dq: &Joints, approach: f64) -> Joints {
        Joints::from_fn(|i, _| {
            let half = 0.5 * self.backlash[i];
            -(dq[i] * approach).clamp(-half, half)
        })
    }
}

/// The lost motion of one move: the offsets of its true joints from the commanded ones.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MoveLostMotion {
    /// True minus commanded joints, radians; `None` without backlash.
    pub offsets: Option<Joints>,
}

impl MoveLostMotion {
    /// The true (output-side) joints of the commanded joints `q`: `q` itself, unchanged
    /// to the bit, without backlash.
    #[inline]
    pub fn true_joints(&self, q: &Joints) -> Joints {
        match &self.offsets {
            Some(o) => q + o,
            None => *q,
        }
    }
}
