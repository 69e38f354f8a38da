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
    r.warnings
        .iter()
        .filter(|w| w.contains("outlier"))
        .collect()
}

/// Logs (of 300 clean ones) with any outlier warning, per method: at most 2 % at the
/// stated 1 % (measured 5, 5 and 2 of 300; on 5000 logs of 5, 6 and 9 touches per group
/// 0.7–1.1 % for `virtual-reference` and `joint`; the 5σ-of-the-median rule before it
/// flagged 13, 13 and 2 of these 300).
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
        assert!(flagged <= 6, "{name}: {flagged} of {LOGS}");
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
        assert_eq!(
            r.outliers.len(),
            outlier_warnings(&r).len(),
            "{:?}",
            r.warnings
        );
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

#[test]
fn robust_leaves_a_clean_log_unchanged() {
    for name in ["virtual-reference", "stacked", "joint"] {
        for seed in 0..60 {
            let c = clean(seed, 6);
            let plain = run(&c, name, false);
            let robust = run(&c, name, true);
            let refit = robust.robust.as_ref().expect("reported");
            if plain.outliers.iter().all(|o| o.line().is_none()) {
                assert!(refit.removed.is_empty(), "{name} {seed}: {refit:?}");
                assert_eq!(robust.styli, plain.styli, "{name} {seed}");
                assert!(
                    robust.warnings.iter().any(|w| w.contains(
                        "robust refit (iteratively trimmed): no touch removed"
                    )),
                    "{:?}",
                    robust.warnings
                );
            }
        }
    }
}

#[test]
fn robust_removes_a_located_outlier_and_recovers_the_clean_result() {
    for (name, touches) in [("joint", 5), ("virtual-reference", 9), ("stacked", 9)] {
        for seed in 0..10 {
            let clean_cell = clean(seed + 700, touches);
            let mut c = clean_cell.clone();
            let line = plant(&mut c, 1, 2);
            let r = run(&c, name, true);
            let refit = r.robust.as_ref().expect("reported");
            assert_eq!(
                refit.removed_lines(),
                vec![line],
                "{name} {seed}: {:?}",
                r.warnings
            );
            assert!(r.outliers.is_empty(), "{name} {seed}: {:?}", r.warnings);
            assert!(
                r.warnings.iter().any(|w| w
                    .starts_with("robust refit (iteratively trimmed): removed 1 of ")
                    && w.contains(&format!("line {line} "))),
                "{:?}",
                r.warnings
            );
            // The same as excluding the line by hand.
            let mut by_hand = c.clone();
            by_hand.log = c.log.without_lines(&[line]).expect("a touch line");
            let excluded = run(&by_hand, name, false);
            assert_eq!(r.styli, excluded.styli, "{name} {seed}");
            // Nearer the clean log's result than the plain fit, by far.
            let reference = run(&clean_cell, name, false).styli[0].tcp;
            let off = |r: &Calibration| (r.styli[0].tcp - reference).norm();
            let plain = run(&c, name, false);
            assert!(
                off(&r) < 0.2 * off(&plain),
                "{name} {seed}: robust {:.4} mm, plain {:.4} mm from the clean result",
                off(&r) * 1e3,
                off(&plain) * 1e3
            );
        }
    }
}

#[test]
fn robust_leaves_a_group_it_cannot_locate_named() {
    let mut c = clean(800, 5);
    plant(&mut c, 1, 2);
    let r = run(&c, "virtual-reference", true);
    assert!(r.robust.as_ref().unwrap().removed.is_empty());
    assert_eq!(
        named(&r),
        Some(Err(c.log.groups[1].label.clone())),
        "{:?}",
        r.warnings
    );
    assert!(
        r.warnings
            .iter()
            .any(|w| w.contains("no touch of it can be located")
                && w.contains("calibrate with `joint`")),
        "{:?}",
        r.warnings
    );
}

#[test]
fn without_lines_drops_touches_and_names_unknown_lines() {
    let mut c = clean(900, 6);
    let line = plant(&mut c, 2, 3);
    let log = c.log.without_lines(&[line]).unwrap();
    assert_eq!(log.len(), c.log.len() - 1);
    assert!(!log.lines.contains(&line));
    assert_eq!(log.groups[2].len(), 5);
    assert_eq!(log.sphere_radius, c.log.sphere_radius);
    assert_eq!(log.styli, c.log.styli);
    let excluded = Cell { log, ..c.clone() };
    assert!(run(&excluded, "joint", false).outliers.is_empty());
    assert_eq!(
        c.log.without_lines(&[1, 9999, line]).unwrap_err(),
        vec![1, 9999]
    );
    // A group left with 3 touches is the usual error naming the group.
    let start = c.log.groups[1].start;
    let lines: Vec<u64> = c.log.lines[start..start + 3].to_vec();
    let short = c.log.without_lines(&lines).unwrap();
    match calibrate(&short, &CalibrationOptions::default()) {
        Err(tcpcal::Error::Table { line, message, .. }) => {
            assert_eq!(line, c.log.lines[start + 3]);
            assert!(
                message.contains("group `2`") && message.contains("3 touches"),
                "{message}"
            );
        }
        other => panic!("expected the group-size error, got {other:?}"),
    }
}

#[test]
fn cli_exclude_and_robust_are_reported() {
    use crate::util::{tcpcal, temp_dir, text};
    let dir = temp_dir("outliers-cli");
    let path = dir.join("touches.csv");
    let mut c = clean(910, 5);
    // The file's lines: the writer's own numbering (comments, then the header).
    tcpcal::touchlog::write_touch_log(&c.log, &path).unwrap();
    let read = tcpcal::touchlog::read_touch_log(&path).unwrap();
    c.log.lines = read.lines.clone();
    let line = plant(&mut c, 1, 2);
    tcpcal::touchlog::write_touch_log(&c.log, &path).unwrap();
    let file = path.to_str().unwrap();
    let (out, err) = text(&tcpcal(&["calibrate", file]));
    assert!(
        out.contains(&format!("touch at line {line} ")),
        "{out}{err}"
    );
    assert!(out.contains(&format!("`--exclude {line}`")), "{out}");

    let (out, err) = text(&tcpcal(&[
        "calibrate",
        file,
        "--exclude",
        &line.to_string(),
    ]));
    assert!(
        out.contains(&format!("excluded lines: {line} (--exclude)")),
        "{out}{err}"
    );
    assert!(!out.contains("an outlier"), "{out}");
    let json = tcpcal(&["calibrate", file, "--json", "--exclude", &line.to_string()]);
    let v: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    assert_eq!(v["excluded_lines"], serde_json::json!([line]));
    assert!(
        v.get("outliers").is_none() && v.get("robust").is_none(),
        "{v}"
    );

    let (out, err) = text(&tcpcal(&["calibrate", file, "--robust"]));
    assert!(
        out.contains(&format!(
            "robust refit (iteratively trimmed): removed lines {line}\n"
        )),
        "{out}{err}"
    );
    let json = tcpcal(&["calibrate", file, "--json", "--robust"]);
    let v: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    assert_eq!(
        v["robust"]["removed_lines"],
        serde_json::json!([line]),
        "{v}"
    );
    assert_eq!(v["robust"]["refit"], "iteratively trimmed");

    let json = tcpcal(&["calibrate", file, "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    assert_eq!(v["outliers"][0]["line"], serde_json::json!(line), "{v}");
    assert_eq!(v["outliers"][0]["test"], "t");

    let o = tcpcal(&["calibrate", file, "--exclude", "1"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("--exclude"), "{:?}", text(&o));
}

/// The measurement behind the stated rate (slow: `cargo test -- --ignored
/// false_alarm_rate_on_5000_logs --nocapture`).
#[test]
#[ignore]
fn false_alarm_rate_on_5000_logs() {
    let n = 5000u64;
    let flagged = (0..n)
        .filter(|&seed| {
            let spec = CellSpec {
                orientations: 6 + (seed % 3) as usize,
                noise_m: mm(0.005),
                points: true,
                ..CellSpec::default()
            };
            !run(&cell(seed + 10_000, &spec), "four-point", false)
                .outliers
                .is_empty()
        })
        .count();
    eprintln!("four-point: {flagged} of {n} clean logs flagged");
    for touches in [5, 6, 9] {
        for name in ["virtual-reference", "joint"] {
            let n = 5000;
            let flagged = (0..n)
                .filter(|&seed| {
                    !run(&clean(seed + 10_000, touches), name, false)
                        .outliers
                        .is_empty()
                })
                .count();
            eprintln!("{touches} touches per group, {name}: {flagged} of {n} clean logs flagged");
            assert!(flagged <= n as usize * 3 / 200, "{flagged} of {n}");
        }
    }
}

/// `four-point`: each alignment's misfit vector against the others' scatter (F on 3 and
/// `3n − 9` degrees of freedom): clean logs at the stated rate, a 0.2 mm misalignment named
/// by its line.
#[test]
fn four_point_outliers_are_calibrated_and_named() {
    let spec = |seed: u64| CellSpec {
        orientations: 6 + (seed % 3) as usize,
        noise_m: mm(0.005),
        points: true,
        ..CellSpec::default()
    };
    let mut flagged = 0;
    let mut hits = 0;
    for seed in 0..300 {
        let mut c = cell(seed, &spec(seed));
        c.log.lines = (2..2 + c.log.len() as u64).collect();
        flagged += usize::from(!run(&c, "four-point", false).outliers.is_empty());
        if seed < 40 {
            let g = c
                .log
                .groups
                .iter()
                .position(|g| g.kind == tcpcal::touchlog::TouchKind::Point)
                .unwrap()
                + 2 * (seed as usize % 3);
            let i = c.log.groups[g].start;
            c.log.positions[i] += tcpcal::math::Vec3::new(0.6, -0.8, 0.0) * mm(0.2);
            let r = run(&c, "four-point", false);
            hits += usize::from(named(&r) == Some(Ok(c.log.lines[i])));
        }
    }
    eprintln!("four-point: {flagged} of 300 clean logs flagged; planted named in {hits} of 40");
    assert!(flagged <= 6, "{flagged} of 300");
    assert!(hits >= 38, "{hits} of 40");
}
