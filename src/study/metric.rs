//! The names of a study's figures, typed: a [`Metric`] (what is measured, one
//! [`Statistic`] per method and stylus), a [`Stat`] (which number of that statistic), a
//! [`Figure`] (`METRIC.STAT`, `coverage_95`, `failures` or `radius_freed`) and a [`GateMetric`] (a figure,
//! optionally as a ratio between two methods). Scenario files, gates, sweeps, the adaptive
//! procedure and the reports all use these; the spellings in files are their
//! [`Display`](std::fmt::Display) forms, and parsing an unknown name lists the known ones.

use super::accumulator::Statistic;
use std::fmt;
use std::str::FromStr;

/// A measured quantity of a study, in millimetres (but `touches_per_calibration`, a
/// count): one [`Statistic`] per method and stylus (see [`super::summary::MetricSet`] for what each one is).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Metric {
    /// `true_error_mm`: |estimate − truth| of every calibration, the truth being the
    /// effective TCP (the tool file's TCP with the part of the robot's error that no data
    /// can tell from a TCP absorbed: [`crate::robot::KinematicErrors::effective_tcp`]).
    TrueError,
    /// `tool_file_error_mm`: |estimate − the tool file's TCP|.
    ToolFileError,
    /// `error_x_mm`: estimate − truth, x.
    ErrorX,
    /// `error_y_mm`.
    ErrorY,
    /// `error_z_mm`.
    ErrorZ,
    /// `repeatability_mm`: the paper's repeatability figure, one value per trial.
    Repeatability,
    /// `verification_center_error_mm`: |mean measured centre − true centre|.
    VerificationCenterError,
    /// `verification_vs_calibration_mm`: |mean measured centre − the calibration's own
    /// centre|.
    VerificationVsCalibration,
    /// `verification_spread_mm`: spread of the measured centres.
    VerificationSpread,
    /// `verification_offset_x_mm`: mean measured centre − true centre, x.
    VerificationOffsetX,
    /// `verification_offset_y_mm`.
    VerificationOffsetY,
    /// `verification_offset_z_mm`.
    VerificationOffsetZ,
    /// `stylus_difference_x_mm`: this stylus's mean measured centre − the first verified
    /// stylus's, x.
    StylusDifferenceX,
    /// `stylus_difference_y_mm`.
    StylusDifferenceY,
    /// `stylus_difference_z_mm`.
    StylusDifferenceZ,
    /// `length_error_mm`: identification studies: |measured − true| distance between
    /// two held-out spheres, each centre fitted to its touches through the model and its
    /// TCP (ISO 10360-style E), one value per held-out pair.
    LengthError,
    /// `length_error_signed_mm`: measured − true held-out distance.
    LengthErrorSigned,
    /// `tool_point_error_mm`: identification studies: the distance between the model's
    /// tool point and the true arm's at each held-out touch's recorded joints, after the
    /// rigid motion that best aligns the two point sets (Kabsch).
    ToolPointError,
    /// `touches_per_calibration`: sphere touches a calibration of the stylus used (a
    /// count, not millimetres; adaptive probing varies it).
    TouchesPerCalibration,
    /// `pattern_error_mm`: |the centre a stylus's pattern was planned about − the true
    /// sphere centre| (the located centre with `procedure.locate`, else `center_mm`), one
    /// value per calibration; 0 unless the sphere is placed
    /// (`sphere.placement_uncertainty_mm` > 0) or located. In `summary.json` when not
    /// all 0.
    PatternError,
}

impl Metric {
    /// Every metric, in the order error messages and the documentation list them.
    pub const ALL: [Metric; 20] = [
        Metric::TrueError,
        Metric::ToolFileError,
        Metric::ErrorX,
        Metric::ErrorY,
        Metric::ErrorZ,
        Metric::Repeatability,
        Metric::VerificationCenterError,
        Metric::VerificationVsCalibration,
        Metric::VerificationSpread,
        Metric::VerificationOffsetX,
        Metric::VerificationOffsetY,
        Metric::VerificationOffsetZ,
        Metric::StylusDifferenceX,
        Metric::StylusDifferenceY,
        Metric::StylusDifferenceZ,
        Metric::LengthError,
        Metric::LengthErrorSigned,
        Metric::ToolPointError,
        Metric::TouchesPerCalibration,
        Metric::PatternError,
    ];

    /// The name in files and reports (`true_error_mm`).
    pub fn name(self) -> &'static str {
        match self {
            Metric::TrueError => "true_error_mm",
            Metric::ToolFileError => "tool_file_error_mm",
            Metric::ErrorX => "error_x_mm",
            Metric::ErrorY => "error_y_mm",
            Metric::ErrorZ => "error_z_mm",
            Metric::Repeatability => "repeatability_mm",
            Metric::VerificationCenterError => "verification_center_error_mm",
            Metric::VerificationVsCalibration => "verification_vs_calibration_mm",
            Metric::VerificationSpread => "verification_spread_mm",
            Metric::VerificationOffsetX => "verification_offset_x_mm",
            Metric::VerificationOffsetY => "verification_offset_y_mm",
            Metric::VerificationOffsetZ => "verification_offset_z_mm",
            Metric::StylusDifferenceX => "stylus_difference_x_mm",
            Metric::StylusDifferenceY => "stylus_difference_y_mm",
            Metric::StylusDifferenceZ => "stylus_difference_z_mm",
            Metric::LengthError => "length_error_mm",
            Metric::LengthErrorSigned => "length_error_signed_mm",
            Metric::ToolPointError => "tool_point_error_mm",
            Metric::TouchesPerCalibration => "touches_per_calibration",
            Metric::PatternError => "pattern_error_mm",
        }
    }

    /// The known names, comma-separated (for messages).
    pub fn known() -> String {
        Metric::ALL.map(Metric::name).join(", ")
    }
}

impl fmt::Display for Metric {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Metric {
    type Err = String;

    /// # Errors
    /// "`NAME` is not one of …" listing every metric.
    fn from_str(s: &str) -> Result<Self, String> {
        Metric::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| format!("`{s}` is not one of {}", Metric::known()))
    }
}

/// A number that summarises a [`Statistic`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Stat {
    /// `mean`.
    Mean,
    /// `std`: the sample standard deviation.
    Std,
    /// `p5`: the 5 % quantile (histogram quantile).
    P5,
    /// `p50`: the median (histogram quantile).
    P50,
    /// `p95`: the 95 % quantile (histogram quantile).
    P95,
    /// `max`: the largest value.
    Max,
}

impl Stat {
    /// Every statistic, in the order messages list them.
    pub const ALL: [Stat; 6] = [
        Stat::Mean,
        Stat::Std,
        Stat::P5,
        Stat::P50,
        Stat::P95,
        Stat::Max,
    ];

    /// The name in files and reports (`p95`).
    pub fn name(self) -> &'static str {
        match self {
            Stat::Mean => "mean",
            Stat::Std => "std",
            Stat::P5 => "p5",
            Stat::P50 => "p50",
            Stat::P95 => "p95",
            Stat::Max => "max",
        }
    }

    /// The known names, comma-separated (for messages).
    pub fn known() -> String {
        Stat::ALL.map(Stat::name).join(", ")
    }

    /// This number of `s` (NaN when `s` has too few values).
    pub fn of(self, s: &Statistic) -> f64 {
        match self {
            Stat::Mean => s.mean(),
            Stat::Std => s.std(),
            Stat::P5 => s.quantile(0.05),
            Stat::P50 => s.quantile(0.5),
            Stat::P95 => s.quantile(0.95),
            Stat::Max => s.max(),
        }
    }
}

impl fmt::Display for Stat {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Stat {
    type Err = String;

    /// # Errors
    /// "`NAME` is not one of …" listing every statistic.
    fn from_str(s: &str) -> Result<Self, String> {
        Stat::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| format!("`{s}` is not one of {}", Stat::known()))
    }
}

/// One number of a method and stylus's results: what gates bound and sweeps tabulate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Figure {
    /// `METRIC.STAT`, e.g. `true_error_mm.p95`.
    Stat(Metric, Stat),
    /// `coverage_95`: the fraction of calibrations whose 95 % region covered the truth.
    Coverage95,
    /// `failures`: calibrations that gave no result.
    Failures,
    /// `consistency_rejected`: the share of consistency tests that rejected the model
    /// (p below the reject level).
    ConsistencyRejected,
    /// `radius_freed`: the share of a method's calibrations that estimated the stylus's
    /// effective radius rather than holding the nominal one (`joint`: 1 with
    /// `joint:free-radius`, 0 with `joint:nominal-radius` when the radii are known, what
    /// `--radius auto` decided with `joint`; NaN for the methods without the choice).
    RadiusFreed,
}

impl Figure {
    /// `METRIC.STAT` of a metric and statistic.
    pub fn of(metric: Metric, stat: Stat) -> Figure {
        Figure::Stat(metric, stat)
    }
}

impl fmt::Display for Figure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Figure::Stat(m, s) => write!(f, "{m}.{s}"),
            Figure::Coverage95 => f.write_str("coverage_95"),
            Figure::Failures => f.write_str("failures"),
            Figure::ConsistencyRejected => f.write_str("consistency_rejected"),
            Figure::RadiusFreed => f.write_str("radius_freed"),
        }
    }
}

impl FromStr for Figure {
    type Err = String;

    /// # Errors
    /// "`NAME` is not a figure: …" listing the metrics and statistics.
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "coverage_95" => return Ok(Figure::Coverage95),
            "failures" => return Ok(Figure::Failures),
            "consistency_rejected" => return Ok(Figure::ConsistencyRejected),
            "radius_freed" => return Ok(Figure::RadiusFreed),
            _ => {}
        }
        s.split_once('.')
            .and_then(|(m, st)| Some(Figure::Stat(m.parse().ok()?, st.parse().ok()?)))
            .ok_or_else(|| not_a_figure(s))
    }
}

/// The message for a name that is not a [`Figure`].
fn not_a_figure(s: &str) -> String {
    format!(
        "`{s}` is not a figure: use METRIC.STAT with METRIC one of {} and STAT one of {}, or coverage_95, failures, consistency_rejected, radius_freed",
        Metric::known(),
        Stat::known()
    )
}

/// What a gate bounds: a figure of its method, or (`ratio:FIGURE`) that figure of its
/// method over the same figure of another method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct GateMetric {
    /// The figure bounded (of the gate's method, or the numerator of a ratio).
    pub figure: Figure,
    /// Whether the gate bounds the ratio of the figure between two methods.
    pub ratio: bool,
}

impl fmt::Display for GateMetric {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.ratio {
            f.write_str("ratio:")?;
        }
        self.figure.fmt(f)
    }
}

impl FromStr for GateMetric {
    type Err = String;

    /// # Errors
    /// As [`Figure`]'s, noting the optional `ratio:` prefix.
    fn from_str(s: &str) -> Result<Self, String> {
        let (name, ratio) = match s.strip_prefix("ratio:") {
            Some(name) => (name, true),
            None => (s, false),
        };
        // The message names what was written, prefix included.
        let figure = name
            .parse()
            .map_err(|_| format!("{} (optionally prefixed `ratio:`)", not_a_figure(s)))?;
        Ok(GateMetric { figure, ratio })
    }
}
