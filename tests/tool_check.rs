//! `calibrate --tool FILE`: which ball is which. Every stylus's calibrated TCP against
//! its nominal ball centre in the tool file: a swapped or mislabelled stylus, a TCP
//! beyond the stylus's `tolerance_mm`.

use crate::util::{tcpcal, temp_dir, text};
use std::path::{Path, PathBuf};

/// The simulator's export of `scenarios/exact.toml` (styli main, upper, lower at their
/// tool-file TCPs) in `dir`.
fn export(dir: &Path) -> PathBuf {
    let path = dir.join("export.csv");
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/exact.toml");
    tcpcal::commands::simulate::simulate(&scenario, &path, None).expect("simulate");
    path
}

/// The shipped paper probe's tool file with `edit` applied, written to `dir/name`.
fn tool(dir: &Path, name: &str, edit: impl Fn(String) -> String) -> PathBuf {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/paper_probe.toml"),
    )
    .unwrap();
    let path = dir.join(name);
    std::fs::write(&path, edit(text)).unwrap();
    path
}

fn calibrate(args: &[&str]) -> (Option<i32>, String, String) {
    let mut all = vec!["calibrate"];
    all.extend(args);
    let o = tcpcal(&all);
    let (out, err) = text(&o);
    (o.status.code(), out, err)
}

#[test]
fn the_right_tool_file_gives_no_tool_warning() {
    let dir = temp_dir("tool-check-right");
    let log = export(&dir);
    let (code, out, err) = calibrate(&[log.to_str().unwrap(), "--tool", "paper_probe"]);
    assert_eq!(code, Some(0), "{err}");
    assert!(
        !out.contains("swapped") && !out.contains("tolerance_mm"),
        "{out}"
    );
    // Within a stated tolerance: still none.
    let t = tool(&dir, "tolerant.toml", |t| {
        t.replace(
            "stem_radius_mm = 2.0",
            "stem_radius_mm = 2.0\ntolerance_mm = 0.01",
        )
    });
    let (code, out, _) = calibrate(&[log.to_str().unwrap(), "--tool", t.to_str().unwrap()]);
    assert_eq!(code, Some(0));
    assert!(!out.contains("tolerance_mm"), "{out}");
}

#[test]
fn a_swapped_stylus_is_named_in_the_text_and_the_json() {
    let dir = temp_dir("tool-check-swapped");
    let log = export(&dir);
    let t = tool(&dir, "swapped.toml", |t| {
        t.replace("name = \"upper\"", "name = \"TMP\"")
            .replace("name = \"lower\"", "name = \"upper\"")
            .replace("name = \"TMP\"", "name = \"lower\"")
    });
    let (code, out, err) = calibrate(&[log.to_str().unwrap(), "--tool", t.to_str().unwrap()]);
    assert_eq!(code, Some(0), "warnings keep the exit status: {err}");
    assert!(
        out.contains("stylus `upper`: its calibrated TCP (29.000,")
            && out.contains("is nearer the nominal of stylus `lower` (29.000, 0.000, 330.000) mm (0.000 mm) than its own (0.000, -29.000, 350.000) mm (45.629 mm)"),
        "{out}"
    );
    assert!(out.contains("stylus `lower`: its calibrated TCP"), "{out}");
    assert!(!out.contains("stylus `main`: its calibrated TCP"), "{out}");
    let (code, json, _) = calibrate(&[
        log.to_str().unwrap(),
        "--tool",
        t.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, Some(0));
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    let warnings: Vec<&str> = v["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|w| w.as_str())
        .filter(|w| w.contains("swapped or mislabelled"))
        .collect();
    assert_eq!(warnings.len(), 2, "{json}");
}

#[test]
fn a_tcp_beyond_its_tolerance_is_flagged_and_a_stylus_without_one_is_not() {
    let dir = temp_dir("tool-check-tolerance");
    let log = export(&dir);
    // The nominal main TCP 0.5 mm off the true one: beyond 0.2 mm, within 1 mm.
    let shifted = |tolerance: &str| {
        let tolerance = tolerance.to_string();
        move |t: String| {
            t.replace("[-1.870, -0.023, 389.313]", "[-1.870, -0.023, 389.813]")
                .replace(
                    "stem_radius_mm = 2.0",
                    &format!("stem_radius_mm = 2.0\n{tolerance}"),
                )
        }
    };
    let tight = tool(&dir, "tight.toml", shifted("tolerance_mm = 0.2"));
    let (code, out, _) = calibrate(&[log.to_str().unwrap(), "--tool", tight.to_str().unwrap()]);
    assert_eq!(code, Some(0));
    assert!(
        out.contains("differs from the tool file's nominal (-1.870, -0.023, 389.813) mm by 0.500 mm, more than its tolerance_mm = 0.2"),
        "{out}"
    );
    let loose = tool(&dir, "loose.toml", shifted("tolerance_mm = 1.0"));
    let (_, out, _) = calibrate(&[log.to_str().unwrap(), "--tool", loose.to_str().unwrap()]);
    assert!(!out.contains("tolerance_mm"), "{out}");
    let none = tool(&dir, "none.toml", shifted(""));
    let (_, out, _) = calibrate(&[log.to_str().unwrap(), "--tool", none.to_str().unwrap()]);
    assert!(
        !out.contains("tolerance_mm"),
        "no tolerance_mm, no check: {out}"
    );
}

#[test]
fn a_bad_tolerance_or_tool_name_is_an_error_naming_it() {
    let dir = temp_dir("tool-check-bad");
    let log = export(&dir);
    let bad = tool(&dir, "bad.toml", |t| {
        t.replace(
            "stem_radius_mm = 2.0",
            "stem_radius_mm = 2.0\ntolerance_mm = -1",
        )
    });
    let (code, _, err) = calibrate(&[log.to_str().unwrap(), "--tool", bad.to_str().unwrap()]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("stylus[0].tolerance_mm"), "{err}");
    let (code, _, err) = calibrate(&[log.to_str().unwrap(), "--tool", "no_such_probe"]);
    assert_eq!(code, Some(2));
    assert!(err.contains("not a shipped tool"), "{err}");
}
