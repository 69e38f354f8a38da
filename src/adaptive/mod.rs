//! Adaptive probing: the next touch of a group from the touches made so far.
//!
//! A group's touches are planned one at a time ([`planner::plan_next`]): every approach
//! after the first fit is aimed along the current estimate of the sphere's normal at the
//! intended spot, the group stops once its centre is known well enough
//! ([`stopping`]), and a group whose residual is too high (a wrong contact) gets more
//! touches, up to a maximum, or is flagged. Inputs and outputs are plain data in
//! [`crate::math`] types, so the simulator ([`crate::probing::adaptive_group`]) and a live
//! recorder can call the same function.
//!
//! Not to be confused with the adaptive *trial count* of a study
//! ([`crate::study::adaptive`]).

pub mod planner;
pub mod settings;
pub mod spots;
pub mod stopping;

pub use planner::{GroupGeometry, Plan, PlannedTouch, plan_next};
pub use settings::{AdaptiveSettings, MAX_TOUCHES};
pub use stopping::{GroupEstimate, GroupOutcome, StopReason};
