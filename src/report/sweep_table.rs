//! The outputs of a sweep: `sweep.csv` (every figure at full precision), `sweep.md` (the
//! same table for people) and one line plot per figure, one curve per method (and stylus,
//! when there are several), built point by point.

use super::plots::{Curve, sweep_svg};
use crate::error::Result;
use crate::io::write_atomic;
use crate::scenario::SweepSpec;
use crate::study::summary::StudyStats;
use std::path::Path;

/// A parameter value as the tables show it.
pub fn toml_text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// `text` as one CSV field (RFC 4180): quoted, with quotes doubled, when it holds a
/// comma, a quote or a line break (an orientation list, a table).
pub fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

/// The tables and curves of a sweep, filled one point at a time.
pub struct SweepTable<'a> {
    sweep: &'a SweepSpec,
    csv: String,
    md: String,
    /// `curves[metric]`: one curve per method (and stylus).
    curves: Vec<Vec<Curve>>,
}

impl<'a> SweepTable<'a> {
    /// An empty table for scenario `name`'s sweep.
    pub fn new(name: &str, sweep: &'a SweepSpec) -> Self {
        let metrics: Vec<String> = sweep.metrics.iter().map(ToString::to_string).collect();
        let csv = format!(
            "{},method,stylus,{}\n",
            sweep.parameters.join(","),
            metrics.join(",")
        );
        let md = format!(
            "# {name}: sweep\n\n| {} | method | stylus | {} |\n|{}\n",
            sweep.parameters.join(" | "),
            metrics.join(" | "),
            "---|".repeat(sweep.parameters.len() + 2 + sweep.metrics.len())
        );
        SweepTable {
            sweep,
            csv,
            md,
            curves: vec![Vec::new(); sweep.metrics.len()],
        }
    }

    /// Adds point number `index` (0-based), at parameter values `values`, with its
    /// statistics: a row per stylus and method.
    pub fn add_point(
        &mut self,
        index: usize,
        values: &[(String, toml::Value)],
        stats: &StudyStats,
    ) {
        let several_styli = stats.styli.len() > 1;
        let texts: Vec<String> = values.iter().map(|(_, v)| toml_text(v)).collect();
        // Non-numeric values (orientations, names) plot at the point's number.
        let x = values[0]
            .1
            .as_float()
            .or_else(|| values[0].1.as_integer().map(|i| i as f64))
            .unwrap_or((index + 1) as f64);
        for stylus in &stats.styli {
            for method in &stats.methods {
                let Some(set) = stats.set(method, stylus) else {
                    continue;
                };
                let figures: Vec<f64> = self.sweep.metrics.iter().map(|m| set.figure(*m)).collect();
                let joined = |separator: &str, format: &dyn Fn(f64) -> String| {
                    figures
                        .iter()
                        .map(|f| format(*f))
                        .collect::<Vec<_>>()
                        .join(separator)
                };
                let fields: Vec<String> = texts.iter().map(|t| csv_field(t)).collect();
                self.csv.push_str(&format!(
                    "{},{},{},{}\n",
                    fields.join(","),
                    csv_field(method),
                    csv_field(stylus),
                    joined(",", &|f| f.to_string())
                ));
                self.md.push_str(&format!(
                    "| {} | {method} | {stylus} | {} |\n",
                    texts.join(" | "),
                    joined(" | ", &|f| format!("{f:.5}"))
                ));
                let curve = if several_styli {
                    format!("{method}, {stylus}")
                } else {
                    method.clone()
                };
                let label = match values.get(1) {
                    Some((k, v)) => format!("{curve}, {k} = {}", toml_text(v)),
                    None => curve,
                };
                for (curves, f) in self.curves.iter_mut().zip(&figures) {
                    match curves.iter_mut().find(|c| c.0 == label) {
                        Some(c) => c.1.push((x, *f)),
                        None => curves.push((label.clone(), vec![(x, *f)])),
                    }
                }
            }
        }
    }

    /// Writes `sweep.csv`, `sweep.md` (with `gate_lines`, one gate result per line, when
    /// any) and, with `plots`, one SVG per figure into `out`; returns the Markdown table.
    ///
    /// # Errors
    /// When a file cannot be written.
    pub fn write(
        mut self,
        name: &str,
        out: &Path,
        gate_lines: &str,
        plots: bool,
    ) -> Result<String> {
        write_atomic(&out.join("sweep.csv"), self.csv.as_bytes())?;
        if !gate_lines.is_empty() {
            self.md.push_str(&format!(
                "\nGates at every point:\n\n{}",
                gate_lines
                    .lines()
                    .map(|l| format!("- {l}\n"))
                    .collect::<String>()
            ));
        }
        write_atomic(&out.join("sweep.md"), self.md.as_bytes())?;
        if plots {
            let parameter = &self.sweep.parameters[0];
            for (metric, curves) in self.sweep.metrics.iter().zip(&self.curves) {
                let metric = metric.to_string();
                let file = out.join(format!("sweep_{}.svg", metric.replace([':', '.'], "_")));
                let title = format!("{name}: {metric} against {parameter}");
                let svg = sweep_svg(&file, &title, parameter, &metric, curves)?;
                write_atomic(&file, svg.as_bytes())?;
            }
        }
        Ok(self.md)
    }
}
