//! The answer to a `# next:` request of a planned group (`tcpcal record --plan`,
//! `docs/recorder-protocol.md`, "Planned mode"): the adaptive planner
//! ([`crate::adaptive::plan_next`], the simulator's own) run on the group's recorded
//! touches, its target bounded before it is sent.
//!
//! Bounds of every answered move (a move outside any of them is refused):
//! - the planned contact is within `max_aim` of the fixed pattern's nominal sphere at the
//!   same spot (the sphere's planned or located centre plus its nominal radius along the
//!   spot's normal): a cap on the planner's aim;
//! - the spot is within the fixed pattern's cap (at most the ring's polar angle from the
//!   pole), so the start lies near the group's planned moves;
//! - the flange orientation is the group's, exactly;
//! - the search distance is at most the fixed pattern's (stand-off plus
//!   [`SEARCH_BEYOND`]); the approach speed is the scenario's (the program's constant,
//!   not sent).

use crate::adaptive::{AdaptiveSettings, Plan, plan_next};
use crate::error::{Error, Result};
use crate::math::{Mat3, Vec3, to_mm};
use crate::probing::adaptive_group::{AdaptiveGroupSetup, geometry};
use crate::probing::procedure::Procedure;
use crate::probing::touch::SEARCH_BEYOND;
use crate::program::units::{Target, num};
use crate::robot::Pose;
use crate::scenario::Scenario;
use crate::world::World;

/// The default bound on the planner's aim (the contact's distance from the fixed
/// pattern's nominal sphere), metres.
pub const DEFAULT_MAX_AIM: f64 = 2e-3;

/// Slack of the exact checks (orientation, search, cap), for rounding.
const SLACK: f64 = 1e-9;

/// What the recorder plans with: the scenario's cell, procedure and adaptive settings.
pub struct PlanContext {
    /// The scenario's name.
    pub scenario_name: String,
    /// The nominal cell (the program's).
    pub world: World,
    /// The procedure (its orientations, pattern, stand-off).
    pub procedure: Procedure,
    /// The `[adaptive_probing]` settings.
    pub settings: AdaptiveSettings,
    /// The bound on the planner's aim, metres.
    pub max_aim: f64,
}

impl std::fmt::Debug for PlanContext {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PlanContext")
            .field("scenario_name", &self.scenario_name)
            .field("settings", &self.settings)
            .field("max_aim", &self.max_aim)
            .finish_non_exhaustive()
    }
}

/// One answer to `# next:`.
#[derive(Debug, Clone, PartialEq)]
pub enum NextAnswer {
    /// The next move: flange start pose, unit direction, search distance (metres).
    Move {
        /// Flange pose at the start of the move, base frame.
        start: Pose,
        /// Unit direction of motion, base frame.
        direction: Vec3,
        /// Search distance, metres.
        search: f64,
    },
    /// The group is done (`(0)`).
    Done,
    /// The request or the planner's target is refused (`(-1)`), and why.
    Refused(String),
}

impl NextAnswer {
    /// The reply line in `target`'s units and convention: `(X,Y,Z,O…,DX,DY,DZ,S)`,
    /// `(0)` or `(-1)`.
    pub fn reply(&self, target: Target) -> String {
        match self {
            NextAnswer::Move {
                start,
                direction,
                search,
            } => {
                let mut v: Vec<f64> = target.position(&start.translation).to_vec();
                v.extend(target.orientation(&start.rotation));
                v.extend([
                    direction.x,
                    direction.y,
                    direction.z,
                    target.length(*search),
                ]);
                let items: Vec<String> = v.iter().map(|x| num(*x)).collect();
                format!("({})", items.join(","))
            }
            NextAnswer::Done => "(0)".into(),
            NextAnswer::Refused(_) => "(-1)".into(),
        }
    }
}

impl PlanContext {
    /// The context of `scenario`, with the aim bounded by `max_aim` (metres).
    ///
    /// # Errors
    /// [`Error::Usage`] (`--plan`) when the scenario has no `[adaptive_probing]`
    /// settings; the cell's errors.
    pub fn new(scenario: &Scenario, max_aim: f64) -> Result<PlanContext> {
        let Some(settings) = scenario.procedure.adaptive else {
            return Err(Error::Usage {
                flag: "--plan".into(),
                message: format!(
                    "scenario {} has no [adaptive_probing] table (enabled): nothing to plan with",
                    scenario.file.display()
                ),
            });
        };
        let world = World::new(
            scenario.robot.clone(),
            scenario.tool.clone(),
            scenario.scene,
        )?;
        Ok(PlanContext {
            scenario_name: scenario.name.clone(),
            world,
            procedure: scenario.procedure.clone(),
            settings,
            max_aim,
        })
    }

    /// The next move of stylus `stylus`'s group `group` (label `1`, `2`, …) whose
    /// touches so far are at flange poses `rows` (in `seq` order), about the sphere
    /// centre `located` (the stylus's located centre, metres) or the scenario's planned
    /// one.
    pub fn answer(
        &self,
        stylus: &str,
        group: &str,
        rows: &[(Vec3, Mat3)],
        located: Option<Vec3>,
    ) -> NextAnswer {
        let Some(k) = self.world.tool.styli.iter().position(|s| s.name == stylus) else {
            return NextAnswer::Refused(format!(
                "scenario `{}` has no stylus `{stylus}`",
                self.scenario_name
            ));
        };
        let orientations = self.procedure.orientations.len();
        let g = match group.parse::<usize>() {
            Ok(g) if (1..=orientations).contains(&g) => g - 1,
            _ => {
                return NextAnswer::Refused(format!(
                    "group `{group}` is not a planned group of scenario `{}` (1 to {orientations})",
                    self.scenario_name
                ));
            }
        };
        let setup = AdaptiveGroupSetup {
            stylus: k,
            group: g,
            nominal_centre: located.unwrap_or_else(|| self.world.scene.planned_center()),
        };
        let geometry = geometry(&self.world, &self.procedure, &setup);
        let rotation = self.procedure.orientations[g];
        let t = self.world.tool.styli[k].ball_center;
        let points: Vec<Vec3> = rows.iter().map(|(p, r)| r * t + p).collect();
        let planned = match plan_next(&points, rows.len(), &geometry, &self.settings) {
            Plan::Stop(_) => return NextAnswer::Done,
            Plan::Touch(planned) => planned,
        };
        let standoff = self.procedure.standoff;
        let flange_contact = planned.contact - rotation * t;
        let start = Pose::new(rotation, flange_contact - planned.direction * standoff);
        let answer = NextAnswer::Move {
            start,
            direction: planned.direction,
            search: standoff + SEARCH_BEYOND,
        };
        let nominal_contact = geometry.nominal_centre + planned.normal * geometry.nominal_radius;
        let aim = (planned.contact - nominal_contact).norm();
        let polar = planned
            .normal
            .dot(&geometry.pattern.pole)
            .clamp(-1.0, 1.0)
            .acos();
        let problem = check_bounds(
            &answer,
            &rotation,
            standoff + SEARCH_BEYOND,
            aim,
            self.max_aim,
            polar,
            geometry.pattern.ring_polar,
        );
        match problem {
            Some(why) => NextAnswer::Refused(format!(
                "touch {} of stylus `{stylus}` group {group}: {why}",
                planned.index + 1
            )),
            None => answer,
        }
    }
}

/// What is wrong with `answer` (`None`: within every bound): its orientation is not
/// `rotation`, its search exceeds `max_search`, its aim (metres) exceeds `max_aim`, its
/// spot's polar angle exceeds `max_polar` (radians), or a number is not finite.
fn check_bounds(
    answer: &NextAnswer,
    rotation: &Mat3,
    max_search: f64,
    aim: f64,
    max_aim: f64,
    polar: f64,
    max_polar: f64,
) -> Option<String> {
    let NextAnswer::Move {
        start,
        direction,
        search,
    } = answer
    else {
        return None;
    };
    let finite = start.translation.iter().all(|x| x.is_finite())
        && direction.iter().all(|x| x.is_finite())
        && search.is_finite();
    if !finite || (direction.norm() - 1.0).abs() > 1e-6 {
        return Some("the planner's move is not finite or has no unit direction".into());
    }
    if (start.rotation - rotation).abs().max() > SLACK {
        return Some("its orientation is not the group's".into());
    }
    if *search > max_search + SLACK {
        return Some(format!(
            "its search {:.4} mm exceeds the pattern's {:.4} mm",
            to_mm(*search),
            to_mm(max_search)
        ));
    }
    if aim.is_nan() || aim > max_aim {
        return Some(format!(
            "its contact is {:.6} mm from the planned sphere, more than the bound {:.6} mm (--max-aim-mm)",
            to_mm(aim),
            to_mm(max_aim)
        ));
    }
    if polar > max_polar + SLACK {
        return Some(format!(
            "its spot is {:.3}° from the pole, beyond the pattern's ring at {:.3}°",
            polar.to_degrees(),
            max_polar.to_degrees()
        ));
    }
    None
}
