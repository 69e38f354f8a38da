//! The statistics of a study, accumulated trial by trial, and the figures they give.

use super::accumulator::Statistic;
use super::metric::{Figure, Metric};
use super::trial::TrialOutcome;
use crate::math::to_mm;
use serde::{Deserialize, Serialize};

/// The statistics of one method and stylus (millimetres).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct MetricSet {
    /// |estimate − truth| of every calibration.
    pub true_error_mm: Statistic,
    /// |estimate − the tool file's TCP| of every calibration (the truth before the part of
    /// the robot's error that a TCP absorbs).
    #[serde(default)]
    pub tool_file_error_mm: Statistic,
    /// Estimate − truth, x component.
    pub error_x_mm: Statistic,
    /// Estimate − truth, y component.
    pub error_y_mm: Statistic,
    /// Estimate − truth, z component.
    pub error_z_mm: Statistic,
    /// The paper's repeatability figure, one value per trial.
    pub repeatability_mm: Statistic,
    /// Verification: |mean measured centre − true centre|, one value per trial.
    pub verification_center_error_mm: Statistic,
    /// Verification: spread of the measured centres, one value per trial.
    pub verification_spread_mm: Statistic,
    /// Verification: |mean measured centre − the calibration's own centre|, per trial.
    pub verification_vs_calibration_mm: Statistic,
    /// Verification: mean measured centre − true centre, x component, per trial.
    pub verification_offset_x_mm: Statistic,
    /// Verification: mean measured centre − true centre, y component, per trial.
    pub verification_offset_y_mm: Statistic,
    /// Verification: mean measured centre − true centre, z component, per trial.
    pub verification_offset_z_mm: Statistic,
    /// Verification: this stylus's mean measured centre − that of the first verified
    /// stylus of the same trial and method, x component (multi-stylus agreement, the
    /// paper's Table 4).
    pub stylus_difference_x_mm: Statistic,
    /// Verification: difference from the first verified stylus, y component.
    pub stylus_difference_y_mm: Statistic,
    /// Verification: difference from the first verified stylus, z component.
    pub stylus_difference_z_mm: Statistic,
    /// Identification studies: |measured − true| held-out sphere distance, per pair.
    #[serde(default)]
    pub length_error_mm: Statistic,
    /// Identification studies: measured − true held-out sphere distance, per pair.
    #[serde(default)]
    pub length_error_signed_mm: Statistic,
    /// Identification studies: tool-point error at each held-out touch after the rigid
    /// alignment.
    #[serde(default)]
    pub tool_point_error_mm: Statistic,
    /// Sphere touches of every calibration that gave a result (a count).
    #[serde(default)]
    pub touches_per_calibration: Statistic,
    /// |planned pattern centre − true sphere centre| of every calibration (0 unless the
    /// sphere is placed or located).
    #[serde(default)]
    pub pattern_error_mm: Statistic,
    /// Calibrations whose touches adaptive probing planned.
    #[serde(default)]
    pub adaptive_calibrations: u64,
    /// Consistency tests made (one per calibration that has one).
    #[serde(default)]
    pub consistency_tests: u64,
    /// Consistency tests that rejected the model.
    #[serde(default)]
    pub consistency_rejections: u64,
    /// Calibrations whose 95 % region covered the truth.
    pub covered: u64,
    /// Calibrations that state no uncertainty (not in the coverage).
    #[serde(default)]
    pub without_uncertainty: u64,
    /// Calibrations that gave a result.
    pub calibrations: u64,
    /// Calibrations that failed (an error instead of a result).
    pub failures: u64,
    /// Calibrations by a method that can hold or estimate the radius (`joint`).
    #[serde(default)]
    pub radius_choices: u64,
    /// Of those, the calibrations that estimated it ([`MetricSet::radius_freed`]).
    #[serde(default)]
    pub radius_freed: u64,
    /// Verifications that gave no centre (a measurement's touch missed, collided or was
    /// unreachable).
    pub verification_failures: u64,
    /// Why the first failed calibration failed (`trial 3, repeat 1: …`), if one did.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub first_failure: Option<String>,
}

impl MetricSet {
    /// The statistic of a metric.
    pub fn statistic(&self, metric: Metric) -> &Statistic {
        match metric {
            Metric::TrueError => &self.true_error_mm,
            Metric::ToolFileError => &self.tool_file_error_mm,
            Metric::ErrorX => &self.error_x_mm,
            Metric::ErrorY => &self.error_y_mm,
            Metric::ErrorZ => &self.error_z_mm,
            Metric::Repeatability => &self.repeatability_mm,
            Metric::VerificationCenterError => &self.verification_center_error_mm,
            Metric::VerificationSpread => &self.verification_spread_mm,
            Metric::VerificationVsCalibration => &self.verification_vs_calibration_mm,
            Metric::VerificationOffsetX => &self.verification_offset_x_mm,
            Metric::VerificationOffsetY => &self.verification_offset_y_mm,
            Metric::VerificationOffsetZ => &self.verification_offset_z_mm,
            Metric::StylusDifferenceX => &self.stylus_difference_x_mm,
            Metric::StylusDifferenceY => &self.stylus_difference_y_mm,
            Metric::StylusDifferenceZ => &self.stylus_difference_z_mm,
            Metric::LengthError => &self.length_error_mm,
            Metric::LengthErrorSigned => &self.length_error_signed_mm,
            Metric::ToolPointError => &self.tool_point_error_mm,
            Metric::TouchesPerCalibration => &self.touches_per_calibration,
            Metric::PatternError => &self.pattern_error_mm,
        }
    }

    fn statistic_mut(&mut self, metric: Metric) -> &mut Statistic {
        match metric {
            Metric::TrueError => &mut self.true_error_mm,
            Metric::ToolFileError => &mut self.tool_file_error_mm,
            Metric::ErrorX => &mut self.error_x_mm,
            Metric::ErrorY => &mut self.error_y_mm,
            Metric::ErrorZ => &mut self.error_z_mm,
            Metric::Repeatability => &mut self.repeatability_mm,
            Metric::VerificationCenterError => &mut self.verification_center_error_mm,
            Metric::VerificationSpread => &mut self.verification_spread_mm,
            Metric::VerificationVsCalibration => &mut self.verification_vs_calibration_mm,
            Metric::VerificationOffsetX => &mut self.verification_offset_x_mm,
            Metric::VerificationOffsetY => &mut self.verification_offset_y_mm,
            Metric::VerificationOffsetZ => &mut self.verification_offset_z_mm,
            Metric::StylusDifferenceX => &mut self.stylus_difference_x_mm,
            Metric::StylusDifferenceY => &mut self.stylus_difference_y_mm,
            Metric::StylusDifferenceZ => &mut self.stylus_difference_z_mm,
            Metric::LengthError => &mut self.length_error_mm,
            Metric::LengthErrorSigned => &mut self.length_error_signed_mm,
            Metric::ToolPointError => &mut self.tool_point_error_mm,
            Metric::TouchesPerCalibration => &mut self.touches_per_calibration,
            Metric::PatternError => &mut self.pattern_error_mm,
        }
    }

    /// The fraction of calibrations that state an uncertainty whose 95 % region covered
    /// the truth (NaN when none states one).
    pub fn coverage_95(&self) -> f64 {
        let stated = self.calibrations.saturating_sub(self.without_uncertainty);
        if stated == 0 {
            f64::NAN
        } else {
            self.covered as f64 / stated as f64
        }
    }

    /// The share of consistency tests that rejected the model (NaN without tests).
    pub fn consistency_rejected(&self) -> f64 {
        if self.consistency_tests == 0 {
            f64::NAN
        } else {
            self.consistency_rejections as f64 / self.consistency_tests as f64
        }
    }

    /// The share of the calibrations with a radius choice that estimated the radius (NaN
    /// without such calibrations).
    pub fn radius_freed_share(&self) -> f64 {
        if self.radius_choices == 0 {
            f64::NAN
        } else {
            self.radius_freed as f64 / self.radius_choices as f64
        }
    }

    /// The value of a figure (NaN when its statistic has too few values).
    pub fn figure(&self, figure: Figure) -> f64 {
        match figure {
            Figure::Coverage95 => self.coverage_95(),
            Figure::Failures => self.failures as f64,
            Figure::ConsistencyRejected => self.consistency_rejected(),
            Figure::RadiusFreed => self.radius_freed_share(),
            Figure::Stat(metric, stat) => stat.of(self.statistic(metric)),
        }
    }

    fn merge(&mut self, o: &MetricSet) {
        for metric in Metric::ALL {
            self.statistic_mut(metric).merge(o.statistic(metric));
        }
        self.consistency_tests += o.consistency_tests;
        self.consistency_rejections += o.consistency_rejections;
        self.covered += o.covered;
        self.without_uncertainty += o.without_uncertainty;
        self.calibrations += o.calibrations;
        self.failures += o.failures;
        self.radius_choices += o.radius_choices;
        self.radius_freed += o.radius_freed;
        self.adaptive_calibrations += o.adaptive_calibrations;
        self.verification_failures += o.verification_failures;
        if self.first_failure.is_none() {
            self.first_failure.clone_from(&o.first_failure);
        }
    }
}

/// The accumulated statistics of a study (or of a shard of one).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct StudyStats {
    /// Method names, in scenario order.
    pub methods: Vec<String>,
    /// Stylus names, in scenario order.
    pub styli: Vec<String>,
    /// `sets[method][stylus]`.
    pub sets: Vec<Vec<MetricSet>>,
    /// Trials that ran (including those that failed), summed over shards.
    pub trials: u64,
    /// Trials that could not run (an unreachable pose), with the first message.
    pub failed_trials: u64,
    /// The first failed trial's message.
    pub first_failure: Option<String>,
    /// The index of that trial (so that merged shards keep the lowest, whatever their
    /// order).
    #[serde(default)]
    pub first_failure_trial: Option<u64>,
    /// Touches that gave no pose (a collision fault or a miss), over all trials.
    pub faults: u64,
}

impl StudyStats {
    /// Empty statistics for these methods and styli.
    pub fn new(methods: Vec<String>, styli: Vec<String>) -> Self {
        let sets = vec![vec![MetricSet::default(); styli.len()]; methods.len()];
        StudyStats {
            methods,
            styli,
            sets,
            ..StudyStats::default()
        }
    }

    /// Adds one trial.
    pub fn add(&mut self, t: &TrialOutcome) {
        self.trials += 1;
        self.faults += t.faults;
        if let Some(e) = &t.error {
            self.failed_trials += 1;
            if self.first_failure_trial.is_none_or(|i| t.index < i) {
                self.first_failure = Some(format!("trial {}: {e}", t.index));
                self.first_failure_trial = Some(t.index);
            }
            return;
        }
        for (mi, per_method) in t.results.iter().enumerate() {
            let first_offset = per_method.iter().find_map(|r| r.verification_offset);
            for (si, r) in per_method.iter().enumerate() {
                let set = &mut self.sets[mi][si];
                if set.first_failure.is_none() {
                    if let Some(f) = &r.first_failure {
                        set.first_failure = Some(format!("trial {}, {f}", t.index));
                    }
                }
                for rep in &r.repeats {
                    match rep {
                        Some(c) => {
                            set.calibrations += 1;
                            set.covered += u64::from(c.covered);
                            set.without_uncertainty += u64::from(!c.uncertainty_stated);
                            if let Some(free) = c.radius_free {
                                set.radius_choices += 1;
                                set.radius_freed += u64::from(free);
                            }
                            set.true_error_mm.add(to_mm(c.error.norm()));
                            set.tool_file_error_mm.add(to_mm(c.tool_file_error.norm()));
                            set.error_x_mm.add(to_mm(c.error.x));
                            set.error_y_mm.add(to_mm(c.error.y));
                            set.error_z_mm.add(to_mm(c.error.z));
                            if let Some(n) = c.touches {
                                set.touches_per_calibration.add(n as f64);
                            }
                            set.adaptive_calibrations += u64::from(c.adaptive);
                        }
                        None => set.failures += 1,
                    }
                }
                if let Some(v) = r.repeatability {
                    set.repeatability_mm.add(to_mm(v));
                }
                for &e in &r.length_errors {
                    set.length_error_mm.add(to_mm(e.abs()));
                    set.length_error_signed_mm.add(to_mm(e));
                }
                for &e in &r.tool_point_errors {
                    set.tool_point_error_mm.add(to_mm(e));
                }
                for &e in &r.pattern_errors {
                    set.pattern_error_mm.add(to_mm(e));
                }
                for &rejected in &r.consistency_rejected {
                    set.consistency_tests += 1;
                    set.consistency_rejections += u64::from(rejected);
                }
                if let Some(v) = r.verification_center_error {
                    set.verification_center_error_mm.add(to_mm(v));
                }
                if let Some(v) = r.verification_spread {
                    set.verification_spread_mm.add(to_mm(v));
                }
                if let Some(v) = r.verification_vs_calibration {
                    set.verification_vs_calibration_mm.add(to_mm(v));
                }
                set.verification_failures += u64::from(r.verification_failed);
                if let Some(v) = r.verification_offset {
                    set.verification_offset_x_mm.add(to_mm(v.x));
                    set.verification_offset_y_mm.add(to_mm(v.y));
                    set.verification_offset_z_mm.add(to_mm(v.z));
                    if let Some(first) = first_offset {
                        let d = v - first;
                        set.stylus_difference_x_mm.add(to_mm(d.x));
                        set.stylus_difference_y_mm.add(to_mm(d.y));
                        set.stylus_difference_z_mm.add(to_mm(d.z));
                    }
                }
            }
        }
    }

    /// Adds another shard's statistics (same methods and styli).
    pub fn merge(&mut self, o: &StudyStats) {
        self.trials += o.trials;
        self.failed_trials += o.failed_trials;
        self.faults += o.faults;
        let earlier = match (self.first_failure_trial, o.first_failure_trial) {
            (Some(a), Some(b)) => b < a,
            (None, Some(_)) => true,
            // Statistics without the index (older ones): keep the first message seen.
            (None, None) => self.first_failure.is_none(),
            (Some(_), None) => false,
        };
        if earlier {
            self.first_failure.clone_from(&o.first_failure);
            self.first_failure_trial = o.first_failure_trial;
        }
        for (a, b) in self.sets.iter_mut().zip(&o.sets) {
            for (x, y) in a.iter_mut().zip(b) {
                x.merge(y);
            }
        }
    }

    /// The set of a method and stylus by name.
    pub fn set(&self, method: &str, stylus: &str) -> Option<&MetricSet> {
        let mi = self.methods.iter().position(|m| m == method)?;
        let si = self.styli.iter().position(|s| s == stylus)?;
        Some(&self.sets[mi][si])
    }
}
