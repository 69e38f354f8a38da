//! Helpers shared by the test modules.

#![allow(dead_code)]

pub mod cell;

use std::path::PathBuf;
use std::process::{Command, Output};

/// The path of a test data file.
pub fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

/// A fresh temporary directory for one test, removed when the test passes (kept, for a
/// look, when it fails).
pub fn temp_dir(name: &str) -> TempDir {
    let dir = std::env::temp_dir().join(format!("tcpcal-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    TempDir(dir)
}

/// A test's temporary directory ([`temp_dir`]): its path, removed on drop unless the
/// test is panicking.
#[derive(Debug)]
pub struct TempDir(PathBuf);

impl std::ops::Deref for TempDir {
    type Target = PathBuf;
    fn deref(&self) -> &PathBuf {
        &self.0
    }
}

impl AsRef<std::path::Path> for TempDir {
    fn as_ref(&self) -> &std::path::Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

/// Runs the `tcpcal` binary.
pub fn tcpcal(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tcpcal"))
        .args(args)
        .output()
        .expect("run tcpcal")
}

/// stdout and stderr as text.
pub fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// The registered calibration method called `name`.
pub fn method(name: &str) -> tcpcal::calibration::Method {
    tcpcal::calibration::Method::by_name(name).expect("a registered method")
}

/// One UR export row as a recorder receives it: seq, stylus, group, kind, metres,
/// rotation vector, joints in radians (12 decimals).
pub fn ur_row(
    seq: u64,
    stylus: &str,
    group: &str,
    kind: &str,
    p: &tcpcal::math::Vec3,
    r: &tcpcal::math::Mat3,
    q: &[f64; 6],
) -> String {
    let v = tcpcal::math::matrix_to_rotvec(r);
    let mut row = format!(
        "{seq},{stylus},{group},{kind},{:.12},{:.12},{:.12},{:.12},{:.12},{:.12}",
        p.x, p.y, p.z, v.x, v.y, v.z
    );
    for j in q {
        row.push_str(&format!(",{j:.12}"));
    }
    row
}
