//! The settings of adaptive probing, SI units (`[adaptive_probing]` in a scenario).

/// The most touches one adaptive group may take (the planner's buffers are this long).
pub const MAX_TOUCHES: usize = 50;

/// When a group stops, SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveSettings {
    /// Stop once the standard uncertainty of the group's centre (along its worst
    /// direction) is at most this, metres.
    pub target_std: f64,
    /// Never stop with fewer good touches than this (at least 5: a free-radius sphere fit
    /// needs one redundant touch to estimate its noise).
    pub min_touches: usize,
    /// Never take more touches than this in a group (attempts, faults included; at most
    /// [`MAX_TOUCHES`]).
    pub max_touches: usize,
    /// A touch farther than this from the group's fitted sphere is a wrong contact: the
    /// group takes more touches and leaves it out of its estimate, metres.
    pub residual_limit: f64,
    /// 0: the stopping rule uses the data's own noise estimate; `p` in (0, 1): its
    /// one-sided `p` upper confidence bound (a margin against stopping on a lucky small
    /// scatter).
    pub stop_confidence: f64,
}
