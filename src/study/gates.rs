//! Accuracy gates: bounds on summary figures that make `tcpcal run` exit 1 when missed.

use super::summary::StudyStats;
use crate::scenario::GateSpec;

/// A gate evaluated on a study's statistics.
#[derive(Debug, Clone, PartialEq)]
pub struct GateResult {
    /// The gate as the scenario states it.
    pub gate: GateSpec,
    /// The figure's value (NaN when it could not be computed).
    pub value: f64,
    /// Whether it is within the bounds.
    pub pass: bool,
}

/// Evaluates every gate.
pub fn evaluate(gates: &[GateSpec], stats: &StudyStats) -> Vec<GateResult> {
    gates
        .iter()
        .map(|g| {
            let figure = |method: &str| {
                stats
                    .set(method, &g.stylus)
                    .map_or(f64::NAN, |s| s.figure(g.metric.figure))
            };
            let value = match (g.metric.ratio, &g.over) {
                (true, Some(over)) => figure(&g.method) / figure(over),
                _ => figure(&g.method),
            };
            let pass = value.is_finite()
                && g.min.is_none_or(|m| value >= m)
                && g.max.is_none_or(|m| value <= m);
            GateResult {
                gate: g.clone(),
                value,
                pass,
            }
        })
        .collect()
}

/// One line per gate: `PASS`/`FAIL`, the figure, its value and its bounds.
pub fn describe(r: &GateResult) -> String {
    let g = &r.gate;
    let over = g
        .over
        .as_ref()
        .map(|o| format!(" / {o}"))
        .unwrap_or_default();
    let bounds = match (g.min, g.max) {
        (Some(a), Some(b)) => format!("in [{a}, {b}]"),
        (Some(a), None) => format!(">= {a}"),
        (None, Some(b)) => format!("<= {b}"),
        (None, None) => String::new(),
    };
    format!(
        "{} {} gate {} of {}{over}, stylus {}: {:.6} (must be {bounds})",
        if r.pass { "PASS" } else { "FAIL" },
        g.kind.name(),
        g.metric,
        g.method,
        g.stylus,
        r.value
    )
}
