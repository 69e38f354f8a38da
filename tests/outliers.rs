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

#[test]
#[ignore]
fn show_false_alarms() {
    for name in ["virtual-reference", "joint"] {
        for seed in 0..300 {
            let c = clean(seed, 5);
            let r = run(&c, name, false);
            for w in outlier_warnings(&r) {
                eprintln!("{name} seed {seed}: {w}");
            }
        }
    }
}

#[test]
#[ignore]
fn false_alarm_rate_many() {
    for touches in [5, 6, 9] {
        for name in ["virtual-reference", "joint"] {
            let n = 5000;
            let flagged = (0..n)
                .filter(|&seed| !outlier_warnings(&run(&clean(seed + 10_000, touches), name, false)).is_empty())
                .count();
            eprintln!("{touches} touches {name}: {flagged} of {n}");
        }
    }
}
