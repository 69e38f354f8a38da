//! Physically plausible values in a touch log: a coordinate far beyond any robot's
//! reach (`1e300`, a unit mix-up, an exporter's sentinel) is a table error naming its line
//! and column, not a "coplanar" or "degenerate" verdict of the calibration downstream.
//!
//! (Called from `commands::calibrate` for now; it belongs where the reader validates
//! each value, `touchlog/read.rs`, next to its finiteness check.)

use crate::error::{Error, Result};
use crate::math::{Vec3, to_mm};
use crate::touchlog::TouchLog;

/// The largest absolute coordinate (metres) a touch may have: 100 m, far beyond the
/// reach of any six-axis arm (the largest industrial arms reach about 4 m) but small
/// enough to catch sentinels and values in the wrong unit.
pub const MAX_COORDINATE: f64 = 100.0;

/// The first coordinate of `v` beyond [`MAX_COORDINATE`]: its axis (0, 1, 2) and value.
fn implausible(v: &Vec3) -> Option<(usize, f64)> {
    v.iter()
        .copied()
        .enumerate()
        .find(|(_, c)| c.abs() > MAX_COORDINATE)
}

/// `v` as written in a log: plain up to 10⁹, in exponent notation beyond (`1e300`).
fn readable(v: f64) -> String {
    if v.abs() < 1e9 {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// Checks every flange position (and stop position) of `log` against
/// [`MAX_COORDINATE`].
///
/// # Errors
/// [`Error::Table`] naming the line and column of the first implausible coordinate.
pub fn check_plausible(log: &TouchLog) -> Result<()> {
    let sets: [(&[Vec3], [&str; 3]); 2] = [
        (&log.positions, ["x_mm", "y_mm", "z_mm"]),
        (
            log.stop.as_deref().unwrap_or(&[]),
            ["stop_x_mm", "stop_y_mm", "stop_z_mm"],
        ),
    ];
    // Rows are stored group after group: report the first in the file.
    let mut first: Option<(u64, &str, f64)> = None;
    for (i, &line) in log.lines.iter().enumerate() {
        for (values, columns) in &sets {
            if let Some((axis, value)) = values.get(i).and_then(implausible) {
                if first.is_none_or(|(l, _, _)| line < l) {
                    first = Some((line, columns[axis], value));
                }
                break;
            }
        }
    }
    if let Some((line, column, value)) = first {
        return Err(Error::Table {
            file: log.source.clone(),
            line,
            column: Some(column.to_string()),
            message: format!(
                "{} mm is not a physical coordinate (beyond any robot's reach: |value| ≤ {} mm); check the unit and the exporter",
                readable(to_mm(value)),
                to_mm(MAX_COORDINATE)
            ),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::touchlog::parse_touch_log;
    use std::path::Path;

    const LOG: &str = "stylus,group,kind,x_mm,y_mm,z_mm,a_deg,b_deg,c_deg\n\
                       main,1,sphere,1,2,3,0,0,0\n\
                       main,1,sphere,1,99999,3,0,0,0\n";

    #[test]
    fn a_coordinate_beyond_reach_is_a_table_error_naming_line_and_column() {
        let ok = parse_touch_log(LOG.as_bytes(), Path::new("t.csv")).unwrap();
        assert!(check_plausible(&ok).is_ok());
        let bad = LOG.replace("99999", "1e300");
        let log = parse_touch_log(bad.as_bytes(), Path::new("t.csv")).unwrap();
        let e = check_plausible(&log).unwrap_err();
        match &e {
            Error::Table { line, column, .. } => {
                assert_eq!(*line, 3);
                assert_eq!(column.as_deref(), Some("y_mm"));
            }
            other => panic!("{other:?}"),
        }
        assert!(e.to_string().contains("not a physical coordinate"), "{e}");
        // Exactly at 100 m is still accepted; just beyond is not.
        let edge = LOG.replace("99999", "-100000");
        let log = parse_touch_log(edge.as_bytes(), Path::new("t.csv")).unwrap();
        assert!(check_plausible(&log).is_ok());
        let beyond = LOG.replace("99999", "-100000.1");
        let log = parse_touch_log(beyond.as_bytes(), Path::new("t.csv")).unwrap();
        assert!(check_plausible(&log).is_err());
    }
}
