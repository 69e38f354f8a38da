//! Which ball is which (`calibrate --tool FILE`): every calibrated TCP against its
//! stylus's nominal ball centre in the tool file.
//!
//! Two warnings, each naming the stylus and with numbers:
//! - **swapped or mislabelled**: the calibrated TCP is nearer another stylus's nominal
//!   than its own (the log's `stylus` labels, or the tool file's, do not match the
//!   balls that touched);
//! - **beyond tolerance**: the TCP differs from its nominal by more than the stylus's
//!   `tolerance_mm` (tool file, optional; without it this check is skipped for that
//!   stylus, since a tool file's nominal geometry may be a drawing's or an assumption).
//!
//! A calibrated stylus the tool file does not have is a warning too.

use super::Calibration;
use crate::math::{Vec3, to_mm};
use crate::tool::Tool;

fn mm3(v: &Vec3) -> String {
    format!("({:.3}, {:.3}, {:.3})", to_mm(v.x), to_mm(v.y), to_mm(v.z))
}

/// The warnings of comparing `result`'s TCPs with `tool`'s nominal ball centres.
pub fn tool_check_warnings(result: &Calibration, tool: &Tool) -> Vec<String> {
    let mut warnings = Vec::new();
    for s in &result.styli {
        let Some((_, own)) = tool.stylus(&s.name) else {
            warnings.push(format!(
                "stylus `{}` is not in the tool file `{}` (its styli: {}): its TCP was not compared with a nominal",
                s.name,
                tool.name,
                tool.styli
                    .iter()
                    .map(|t| t.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
            continue;
        };
        let own_distance = (s.tcp - own.ball_center).norm();
        let nearest = tool
            .styli
            .iter()
            .filter(|t| t.name != s.name)
            .map(|t| (t, (s.tcp - t.ball_center).norm()))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((other, d)) = nearest {
            if d < own_distance {
                warnings.push(format!(
                    "stylus `{}`: its calibrated TCP {} mm is nearer the nominal of stylus `{}` {} mm ({:.3} mm) than its own {} mm ({:.3} mm): a swapped or mislabelled stylus? (check the log's stylus labels against the tool file)",
                    s.name,
                    mm3(&s.tcp),
                    other.name,
                    mm3(&other.ball_center),
                    to_mm(d),
                    mm3(&own.ball_center),
                    to_mm(own_distance)
                ));
            }
        }
        if let Some(tolerance) = own.tolerance {
            if own_distance > tolerance {
                warnings.push(format!(
                    "stylus `{}`: its calibrated TCP {} mm differs from the tool file's nominal {} mm by {:.3} mm, more than its tolerance_mm = {}",
                    s.name,
                    mm3(&s.tcp),
                    mm3(&own.ball_center),
                    to_mm(own_distance),
                    to_mm(tolerance)
                ));
            }
        }
    }
    warnings
}
