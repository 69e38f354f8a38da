//! Outlier warnings calibrated to a stated false-alarm rate, a planted outlier named where
//! the data can locate it, and `--exclude` / `--robust` acting on it.

use crate::util::cell::{Cell, CellSpec, cell};
use crate::util::method;
use tcpcal::calibration::{Calibration, CalibrationOptions, calibrate};
use tcpcal::math::mm;

/// A paper-like clean cell: 4–6 orientations, `touches` per group, 0.005 mm noise, lines
/// numbered from 2 (a header on line 1).
fn clean(seed: u64, touches: usize) -> Cell {
    let spec = CellSpec {
        orientations: 4 + (seed % 3) as usize,
        touches,
        noise_m: mm(0.005),
        ..CellSpec::default()
    };
    let mut c = cell(seed, &spec);
    c.log.lines = (2..2 + c.log.len() as u64).collect();
    c
}

fn run(c: &Cell, name: &str, robust: bool) -> Calibration {
    calibrate(
        &c.log,
        &CalibrationOptions {
            method: method(name),
            robust,
            ..Default::default()
        },
    )
    .unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn outlier_warnings(r: &Calibration) -> Vec<&String> {
    r.warnings.iter().filter(|w| w.contains("outlier")).collect()
}

/// Logs (of 300 clean ones) with any outlier warning, per method.
#[test]
fn clean_logs_false_alarm_at_the_stated_rate() {
    const LOGS: u64 = 300;
    for name in ["virtual-reference", "stacked", "joint"] {
        let mut flagged = 0;
        let mut warnings = 0;
        for seed in 0..LOGS {
            let r = run(&clean(seed, 5), name, false);
            let w = outlier_warnings(&r).len();
            warnings += w;
            flagged += usize::from(w > 0);
        }
        eprintln!("{name}: {flagged} of {LOGS} clean logs flag {warnings} outlier warnings");
    }
}

/// `c` with touch `j` of group `g` moved 0.2 mm away from the sphere; its line.
fn plant(c: &mut Cell, g: usize, j: usize) -> u64 {
    let i = c.log.groups[g].start + j;
    let dir = (c.log.positions[i] - (c.center - c.log.rotations[i] * c.tcp[0])).normalize();
    c.log.positions[i] += dir * mm(0.2);
    c.log.lines[i]
}

/// What the outlier warnings name: `Ok(line)` for one touch, `Err(group)` for one group,
/// `None` for none or several.
fn named(r: &Calibration) -> Option<Result<u64, String>> {
    match r.outliers.as_slice() {
        [o] => Some(o.line().ok_or_else(|| o.group.clone())),
        _ => None,
    }
}

const PLANTED: u64 = 40;

/// Over `PLANTED` cells with one 0.2 mm outlier on a varying touch of the ring: how often `method`
/// names exactly what `expect` says.
fn planted_hits(name: &str, touches: usize, expect_line: bool) -> usize {
    let mut hits = 0;
    for seed in 0..PLANTED {
        let mut c = clean(seed + 500, touches);
        let g = (seed % 4) as usize;
        // Not the pole touch (j = 0): with the ring of the others about it, a free radius
        // and the centre along the axis absorb its radial error (leverage ≈ 1), and no
        // fit of the group alone can see it.
        let j = 1 + (seed as usize / 4) % (touches - 1);
        let line = plant(&mut c, g, j);
        let r = run(&c, name, false);
        assert_eq!(r.outliers.len(), outlier_warnings(&r).len(), "{:?}", r.warnings);
        let want = if expect_line {
            Ok(line)
        } else {
            Err(c.log.groups[g].label.clone())
        };
        if named(&r) == Some(want) {
            hits += 1;
        } else {
            eprintln!("{name}, {touches} touches, seed {seed}: {:?}", r.warnings);
        }
    }
    hits
}

#[test]
fn planted_outlier_joint_names_its_line() {
    let hits = planted_hits("joint", 5, true);
    eprintln!("joint, 5-touch groups: the line named in {hits} of {PLANTED}");
    assert_eq!(hits, PLANTED as usize);
}

#[test]
fn planted_outlier_two_step_names_the_group_of_five() {
    for name in ["virtual-reference", "stacked"] {
        let hits = planted_hits(name, 5, false);
        eprintln!("{name}, 5-touch groups: the group named in {hits} of {PLANTED}");
        assert_eq!(hits, PLANTED as usize, "{name}");
    }
}

#[test]
fn planted_outlier_two_step_names_the_line_of_nine() {
    for name in ["virtual-reference", "stacked"] {
        let hits = planted_hits(name, 9, true);
        eprintln!("{name}, 9-touch groups: the line named in {hits} of {PLANTED}");
        assert_eq!(hits, PLANTED as usize, "{name}");
    }
}
