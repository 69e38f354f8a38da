//! Snapshots of what users read: `calibrate`'s text and JSON reports and `check`'s
//! output, compared byte for byte with `tests/snapshots/*.txt`, so that a report change
//! is a reviewed diff. After an intended change, regenerate them with
//! `TCPCAL_UPDATE_SNAPSHOTS=1 cargo test snapshots` and review `git diff tests/snapshots`.

use std::path::Path;
use std::process::Command;

/// Runs `tcpcal` in the crate's root (so paths in the output are relative and the same
/// on every machine) and returns its exit code and stdout, stderr appended.
fn run_in_root(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_tcpcal"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run tcpcal");
    let mut text = String::from_utf8_lossy(&out.stdout).into_owned();
    text.push_str(&String::from_utf8_lossy(&out.stderr));
    (out.status.code().unwrap_or(-1), text)
}

/// Compares `actual` with snapshot `name`, or writes it when asked to.
fn assert_snapshot(name: &str, actual: &str) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/snapshots")
        .join(format!("{name}.txt"));
    if std::env::var_os("TCPCAL_UPDATE_SNAPSHOTS").is_some() {
        std::fs::write(&path, actual).expect("write snapshot");
        return;
    }
    let expected = std::fs::read_to_string(&path).unwrap_or_else(|_| {
        panic!(
            "no snapshot {} (create it with TCPCAL_UPDATE_SNAPSHOTS=1)",
            path.display()
        )
    });
    if expected != actual {
        let first = expected
            .lines()
            .zip(actual.lines())
            .position(|(a, b)| a != b)
            .unwrap_or(expected.lines().count().min(actual.lines().count()));
        panic!(
            "{name}: output differs from {} at line {}:\n  expected: {:?}\n  actual:   {:?}\n(after an intended change: TCPCAL_UPDATE_SNAPSHOTS=1 cargo test snapshots)\n--- actual ---\n{actual}",
            path.display(),
            first + 1,
            expected.lines().nth(first).unwrap_or(""),
            actual.lines().nth(first).unwrap_or("")
        );
    }
}

fn snapshot(name: &str, args: &[&str], code: i32) {
    let (status, text) = run_in_root(args);
    assert_eq!(status, code, "{text}");
    assert_snapshot(name, &text);
}

#[test]
fn calibrate_text_joint() {
    snapshot(
        "calibrate_text_joint",
        &["calibrate", "examples/paper-cell.csv"],
        0,
    );
}

#[test]
fn calibrate_text_virtual_reference_geometric() {
    snapshot(
        "calibrate_text_virtual_reference_geometric",
        &[
            "calibrate",
            "examples/paper-cell.csv",
            "--method",
            "virtual-reference",
            "--sphere-fit",
            "geometric",
        ],
        0,
    );
}

#[test]
fn calibrate_text_four_point() {
    snapshot(
        "calibrate_text_four_point",
        &[
            "calibrate",
            "examples/paper-cell.csv",
            "--method",
            "four-point",
        ],
        0,
    );
}

#[test]
fn calibrate_json_stacked_three_styli() {
    snapshot(
        "calibrate_json_stacked_three_styli",
        &[
            "calibrate",
            "tests/data/three-styli-noisy-abc.csv",
            "--method",
            "stacked",
            "--format",
            "json",
        ],
        0,
    );
}

#[test]
fn calibrate_json_joint_short_flag() {
    snapshot(
        "calibrate_json_joint_two_styli",
        &[
            "calibrate",
            "tests/data/two-styli-noisy-quaternion.csv",
            "--json",
        ],
        0,
    );
}

#[test]
fn calibrate_bad_method_names_the_known_ones() {
    snapshot(
        "calibrate_bad_method",
        &["calibrate", "examples/paper-cell.csv", "--method", "nope"],
        2,
    );
}

#[test]
fn check_exact() {
    snapshot("check_exact", &["check", "scenarios/exact.toml"], 0);
}

#[test]
fn check_paper_table2() {
    snapshot(
        "check_paper_table2",
        &["check", "scenarios/paper_table2.toml"],
        0,
    );
}

/// `--tcp-format NAME`: the report followed by the controller's line (issue 11, item 7).
fn tcp_format_snapshot(format: &str) {
    snapshot(
        &format!("calibrate_tcp_format_{format}"),
        &[
            "calibrate",
            "tests/data/paper-table1-exact.csv",
            "--tcp-format",
            format,
        ],
        0,
    );
}

#[test]
fn calibrate_tcp_format_ur() {
    tcp_format_snapshot("ur");
}

#[test]
fn calibrate_tcp_format_kuka() {
    tcp_format_snapshot("kuka");
}

#[test]
fn calibrate_tcp_format_abb() {
    tcp_format_snapshot("abb");
}

#[test]
fn calibrate_tcp_format_fanuc() {
    tcp_format_snapshot("fanuc");
}

/// Several styli with a noisy log: the names aligned, each with its half-width.
#[test]
fn calibrate_tcp_format_ur_three_styli() {
    snapshot(
        "calibrate_tcp_format_ur_three_styli",
        &[
            "calibrate",
            "tests/data/three-styli-noisy-abc.csv",
            "--method",
            "stacked",
            "--tcp-format",
            "ur",
        ],
        0,
    );
}
