//! What the recorder shows while a run comes in: touches received of the announced
//! `# expected_touches=N`, each group's sphere-fit residual as it completes (free and
//! fixed radius), and a warning the moment a touch is far from its group's sphere.
//!
//! **The wrong-part threshold.** A touch is flagged when its distance from the sphere
//! fitted (fixed radius when the radii are known, else free) to the group's earlier
//! touches (at least 4) differs from the radius by more than
//! `max(WRONG_PART_FLOOR_MM, WRONG_PART_SIGMAS × that fit's rms residual)`: 0.5 mm is
//! ten times the 0.05 mm repeatability of the project's robots, whose touches scatter by
//! a few hundredths of a millimetre about their group's sphere, while a touch on the
//! wrong part is off by millimetres (the 9 mm residual of issue 14). When the group
//! completes, every touch is tested the same way against the whole group's fit.

use crate::calibration::sphere_fit_geometric::{fit_geometric, fit_known_radius};
use crate::math::{Vec3, to_mm};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::{IsTerminal, Write};

/// The smallest wrong-part threshold, millimetres.
pub const WRONG_PART_FLOOR_MM: f64 = 0.5;
/// The wrong-part threshold in rms residuals of the group's fit.
pub const WRONG_PART_SIGMAS: f64 = 10.0;
/// The fewest earlier touches of a group before a new one is tested.
const MIN_TOUCHES_FOR_TEST: usize = 4;

/// Where the recorder's messages go: plain lines on stdout (progress) and stderr
/// (warnings, rejected rows), or an `indicatif` bar on a terminal.
#[derive(Debug)]
pub struct Output {
    quiet: bool,
    to_stderr: bool,
    bar: Option<ProgressBar>,
}

impl Output {
    /// Plain lines unless the progress stream is a terminal and not `quiet` (then a bar);
    /// `quiet` prints only warnings, rejections and the summary. Progress goes to stdout,
    /// or to stderr with `to_stderr` (stdout then holds only a JSON report).
    pub fn new(quiet: bool, to_stderr: bool) -> Self {
        let terminal = if to_stderr {
            std::io::stderr().is_terminal()
        } else {
            std::io::stdout().is_terminal()
        };
        let bar = (!quiet && terminal).then(|| {
            let bar = ProgressBar::new(0);
            bar.set_style(
                ProgressStyle::with_template("{pos}/{len} touches {wide_msg}")
                    .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            bar
        });
        Output {
            quiet,
            to_stderr,
            bar,
        }
    }

    /// A progress line (not shown when quiet).
    pub fn event(&self, text: &str) {
        if self.quiet {
            return;
        }
        match &self.bar {
            Some(bar) => bar.println(text),
            None if self.to_stderr => {
                let _ = writeln!(std::io::stderr().lock(), "{text}");
            }
            None => {
                let mut out = std::io::stdout().lock();
                let _ = writeln!(out, "{text}");
                let _ = out.flush();
            }
        }
    }

    /// A warning or a rejected line (always shown, on stderr).
    pub fn warn(&self, text: &str) {
        match &self.bar {
            Some(bar) => bar.println(format!("warning: {text}")),
            None => {
                let _ = writeln!(std::io::stderr().lock(), "warning: {text}");
            }
        }
    }

    /// A touch recorded: the bar's count on a terminal, else the line
    /// `recorded touch K of N: WHAT` (printed only once the row is in the file).
    pub fn touches(&self, received: usize, expected: Option<usize>, what: &str) {
        match &self.bar {
            Some(bar) => {
                bar.set_length(expected.unwrap_or(received) as u64);
                bar.set_position(received as u64);
                bar.set_message(what.to_string());
            }
            None => {
                let of = expected.map_or(String::new(), |n| format!(" of {n}"));
                self.event(&format!("recorded touch {received}{of}: {what}"));
            }
        }
    }

    /// Ends the bar.
    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

/// The wrong-part threshold for a fit with rms residual `rms` (metres), metres.
pub fn wrong_part_threshold(rms: f64) -> f64 {
    (WRONG_PART_SIGMAS * rms).max(crate::math::mm(WRONG_PART_FLOOR_MM))
}

/// The touches of one group as they come in.
#[derive(Debug, Clone)]
struct GroupTouches {
    stylus: String,
    label: String,
    kind: String,
    points: Vec<Vec3>,
    seqs: Vec<u64>,
}

/// The groups of a run, for the progress report.
#[derive(Debug, Default)]
pub struct GroupTracker {
    groups: Vec<GroupTouches>,
    current: Option<usize>,
}

/// A fitted sphere: centre, radius (metres), rms residual (metres).
type Fit = (Vec3, f64, f64);

fn fit(points: &[Vec3], radius: Option<f64>) -> Option<Fit> {
    let sphere = match radius {
        Some(r) => fit_known_radius(points, r).ok()?.sphere,
        None => fit_geometric(points).ok()?.sphere,
    };
    Some((sphere.center, sphere.radius, sphere.rms(points)))
}

fn distance_off(fit: &Fit, p: &Vec3) -> f64 {
    ((p - fit.0).norm() - fit.1).abs()
}

impl GroupTracker {
    /// Adds a touch of `place` = (stylus, group label, kind) (`silent`: rebuilding a
    /// resumed log, no messages); `radius_of` gives sphere + ball radius of a stylus when
    /// known. Reports a completed previous group and a touch far from its group's sphere
    /// on `out`.
    pub fn add(
        &mut self,
        (stylus, label, kind): (&str, &str, &str),
        seq: u64,
        p: Vec3,
        radius_of: &dyn Fn(&str) -> Option<f64>,
        out: &Output,
        silent: bool,
    ) {
        let radius = radius_of(stylus);
        let index = match self
            .groups
            .iter()
            .position(|g| g.stylus == stylus && g.label == label)
        {
            Some(i) => i,
            None => {
                self.groups.push(GroupTouches {
                    stylus: stylus.into(),
                    label: label.into(),
                    kind: kind.into(),
                    points: Vec::new(),
                    seqs: Vec::new(),
                });
                self.groups.len() - 1
            }
        };
        if self.current != Some(index) {
            if let Some(previous) = self.current {
                if !silent {
                    let r = radius_of(&self.groups[previous].stylus);
                    self.report_group(previous, r, out);
                }
            }
            self.current = Some(index);
        }
        let g = &mut self.groups[index];
        if !silent && g.kind != "point" && g.points.len() >= MIN_TOUCHES_FOR_TEST {
            if let Some(f) = fit(&g.points, radius) {
                let off = distance_off(&f, &p);
                let threshold = wrong_part_threshold(f.2);
                if off > threshold {
                    out.warn(&format!(
                        "seq {seq} (stylus `{stylus}`, group `{label}`) is {:.3} mm from the sphere of the group's earlier {} touches (threshold {:.3} mm): a touch on the wrong part?",
                        to_mm(off),
                        g.points.len(),
                        to_mm(threshold)
                    ));
                }
            }
        }
        g.points.push(p);
        g.seqs.push(seq);
    }

    /// Reports the group being recorded as complete (the run ended, or a `# locate:`
    /// request closed it); `radius_of` gives sphere + ball radius of a stylus.
    pub fn complete_current(&mut self, radius_of: &dyn Fn(&str) -> Option<f64>, out: &Output) {
        if let Some(c) = self.current.take() {
            let r = radius_of(&self.groups[c].stylus);
            self.report_group(c, r, out);
        }
    }

    fn report_group(&self, index: usize, radius: Option<f64>, out: &Output) {
        let g = &self.groups[index];
        if g.kind == "point" {
            out.event(&format!(
                "group `{}` of stylus `{}` complete: {} point alignments",
                g.label,
                g.stylus,
                g.points.len()
            ));
            return;
        }
        let free = fit(&g.points, None);
        let fixed = radius.and_then(|r| fit(&g.points, Some(r)));
        let describe = |f: &Option<Fit>, what: &str| match f {
            Some((_, r, rms)) => format!(
                "{what} rms {:.4} mm (radius {:.4} mm)",
                to_mm(*rms),
                to_mm(*r)
            ),
            None => format!("{what}: no fit"),
        };
        out.event(&format!(
            "group `{}` of stylus `{}` complete: {} touches; free radius {}; fixed radius {}",
            g.label,
            g.stylus,
            g.points.len(),
            describe(&free, "fit"),
            match radius {
                Some(_) => describe(&fixed, "fit"),
                None => "unknown (no radii line)".into(),
            }
        ));
        if let Some(f) = fixed.or(free) {
            let threshold = wrong_part_threshold(f.2);
            for (p, seq) in g.points.iter().zip(&g.seqs) {
                let off = distance_off(&f, p);
                if off > threshold {
                    out.warn(&format!(
                        "seq {seq} (stylus `{}`, group `{}`) is {:.3} mm from the group's sphere (threshold {:.3} mm): a touch on the wrong part?",
                        g.stylus,
                        g.label,
                        to_mm(off),
                        to_mm(threshold)
                    ));
                }
            }
        }
    }
}
