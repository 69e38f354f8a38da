//! The comment lines of a touch log that carry data: radii and (for simulated logs) truth.
//!
//! ```text
//! # sphere_radius_mm=12.5, ball_radius_mm=1.0
//! # sphere_radius_mm=12.5, ball_radius_mm.main=1.0, ball_radius_mm.upper=1.5
//! # truth: stylus=main tcp_mm=-1.87,-0.023,389.313
//! # truth: sphere_center_mm=245.1135,907.839,284.0553
//! ```

use crate::math::{Vec3, mm};

/// Radii read from comment lines, in metres.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CommentRadii {
    /// The sphere radius from `sphere_radius_mm`, metres; `None` when no line states it.
    pub sphere: Option<f64>,
    /// The ball radius of every stylus from `ball_radius_mm`, metres; `None` when no
    /// line states it.
    pub ball_all: Option<f64>,
    /// Ball radii of single styli from `ball_radius_mm.NAME`, metres, in file order
    /// (these override `ball_all`).
    pub ball_named: Vec<(String, f64)>,
}

/// What one comment line said.
#[derive(Debug, Clone, PartialEq)]
pub enum CommentLine {
    /// A radii line; merged into [`CommentRadii`].
    Radii(CommentRadii),
    /// `# truth: stylus=NAME tcp_mm=x,y,z`.
    TruthTcp(String, Vec3),
    /// `# truth: sphere_center_mm=x,y,z`.
    TruthSphereCenter(Vec3),
    /// Any other comment, kept verbatim.
    Other(String),
}

/// Interprets the text of a comment line (without its `#`).
///
/// # Errors
/// A message when the line is a radii or truth line with a bad key or value.
pub fn parse_comment(text: &str) -> Result<CommentLine, String> {
    let trimmed = text.trim();
    if let Some(rest) = trimmed.strip_prefix("truth:") {
        return parse_truth(rest.trim());
    }
    if trimmed.starts_with("sphere_radius_mm") || trimmed.starts_with("ball_radius_mm") {
        return parse_radii(trimmed).map(CommentLine::Radii);
    }
    Ok(CommentLine::Other(text.to_string()))
}

fn parse_radii(text: &str) -> Result<CommentRadii, String> {
    let mut radii = CommentRadii::default();
    for item in text.split([',', ' ', '\t', ';']).filter(|s| !s.is_empty()) {
        let (key, value) = item
            .split_once('=')
            .ok_or_else(|| format!("`{item}` is not KEY=VALUE"))?;
        let value_mm = parse_positive_mm(key, value)?;
        if key == "sphere_radius_mm" {
            radii.sphere = Some(mm(value_mm));
        } else if key == "ball_radius_mm" {
            radii.ball_all = Some(mm(value_mm));
        } else if let Some(name) = key.strip_prefix("ball_radius_mm.") {
            if name.is_empty() {
                return Err("`ball_radius_mm.` needs a stylus name".into());
            }
            radii.ball_named.push((name.to_string(), mm(value_mm)));
        } else {
            return Err(format!(
                "unknown key `{key}` in a radii line (known: sphere_radius_mm, ball_radius_mm, ball_radius_mm.NAME)"
            ));
        }
    }
    Ok(radii)
}

/// Parses a radius in millimetres that must be finite and positive.
///
/// # Errors
/// A message naming the key when it is not.
pub fn parse_positive_mm(key: &str, value: &str) -> Result<f64, String> {
    let v: f64 = value
        .trim()
        .parse()
        .map_err(|_| format!("`{key}`: `{value}` is not a number"))?;
    if !v.is_finite() || v <= 0.0 {
        return Err(format!(
            "`{key}`: {value} must be a positive, finite length"
        ));
    }
    Ok(v)
}

fn parse_truth(text: &str) -> Result<CommentLine, String> {
    let mut stylus = None;
    let mut tcp = None;
    for item in text.split_whitespace() {
        let (key, value) = item
            .split_once('=')
            .ok_or_else(|| format!("truth: `{item}` is not KEY=VALUE"))?;
        match key {
            "stylus" => stylus = Some(value.to_string()),
            "tcp_mm" => tcp = Some(parse_vec_mm(key, value)?),
            "sphere_center_mm" => {
                return Ok(CommentLine::TruthSphereCenter(parse_vec_mm(key, value)?));
            }
            _ => {
                return Err(format!(
                    "truth: unknown key `{key}` (known: stylus, tcp_mm, sphere_center_mm)"
                ));
            }
        }
    }
    match (stylus, tcp) {
        (Some(s), Some(t)) => Ok(CommentLine::TruthTcp(s, t)),
        _ => Err("truth: expected `stylus=NAME tcp_mm=x,y,z` or `sphere_center_mm=x,y,z`".into()),
    }
}

fn parse_vec_mm(key: &str, value: &str) -> Result<Vec3, String> {
    let parts: Vec<f64> = value
        .split(',')
        .map(|p| p.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("`{key}`: `{value}` is not three numbers x,y,z"))?;
    if parts.len() != 3 || parts.iter().any(|v| !v.is_finite()) {
        return Err(format!(
            "`{key}`: `{value}` is not three finite numbers x,y,z"
        ));
    }
    Ok(Vec3::new(mm(parts[0]), mm(parts[1]), mm(parts[2])))
}
