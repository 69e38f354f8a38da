//! `--controller` presets: what each robot controller's own pose export calls its columns,
//! in which units and orientation convention, and which canonical touch-log columns they
//! are. This table is the one source of truth: the reader maps a preset's native names,
//! `--help` lists the presets with their summaries, and the README's "Which columns does
//! my controller write?" table repeats it.
//!
//! **To add a controller**, add one `ControllerPreset` constant below and list it in
//! `PRESETS`.
//!
//! The conventions are from `shared/facts.md` ("Orientation conventions"); what is not
//! there (the native column names, the units of a pendant's export) is marked
//! *assumed* in [`ControllerPreset::assumption`].

use super::{OrientationFormat, PositionUnit};
use crate::registry::{Registered, Registry};

/// A robot controller's pose export, by name (`--controller ur|kuka|…`).
pub type Controller = Registered<ControllerPreset>;

/// What one controller's export looks like and how it maps onto the canonical columns.
#[derive(Debug)]
pub struct ControllerPreset {
    /// The preset's name on the command line (`fanuc`).
    pub name: &'static str,
    /// The manufacturer, as people write it.
    pub brand: &'static str,
    /// The unit of its positions; its native `x,y,z` become `x_mm,…` or `x_m,…`.
    pub positions: PositionUnit,
    /// Its orientation convention; its native orientation names become this format's
    /// columns, in order.
    pub orientation: OrientationFormat,
    /// What its export calls the position columns (lower case).
    pub native_position: [&'static str; 3],
    /// What its export calls the orientation columns (lower case, in the order of
    /// `orientation.columns()`).
    pub native_orientation: &'static [&'static str],
    /// The export's columns and convention in one line (for `--help` and messages); it
    /// starts with [`ControllerPreset::native_columns`].
    pub convention: &'static str,
    /// What the preset assumes beyond `shared/facts.md`, if anything.
    pub assumption: Option<&'static str>,
}

impl ControllerPreset {
    /// The canonical column that the native column `name` (lower case) stands for.
    pub fn canonical(&self, name: &str) -> Option<&'static str> {
        let positions = self.positions.columns();
        if let Some(i) = self.native_position.iter().position(|n| *n == name) {
            return Some(positions[i]);
        }
        self.native_orientation
            .iter()
            .position(|n| *n == name)
            .map(|i| self.orientation.columns()[i])
    }

    /// The native export's pose columns, `x,y,z,w,p,r`.
    pub fn native_columns(&self) -> String {
        let mut v: Vec<&str> = self.native_position.to_vec();
        v.extend(self.native_orientation);
        v.join(",")
    }

    /// The canonical columns the native ones become, `x_mm,…,w_deg,…`.
    pub fn canonical_columns(&self) -> String {
        let mut v: Vec<&str> = self.positions.columns().to_vec();
        v.extend(self.orientation.columns());
        v.join(",")
    }
}

/// Universal Robots: `get_actual_tcp_pose()` is `p[x, y, z, rx, ry, rz]` in metres and
/// radians ("URScript poses are metres and radians").
pub const UR: ControllerPreset = ControllerPreset {
    name: "ur",
    brand: "Universal Robots",
    positions: PositionUnit::Metre,
    orientation: OrientationFormat::RotationVector,
    native_position: ["x", "y", "z"],
    native_orientation: &["rx", "ry", "rz"],
    convention: "x,y,z,rx,ry,rz: metres; rotation vector in radians (angle |r|, axis r/|r|)",
    assumption: None,
};

/// KUKA: `A, B, C` with `R = Rz(A)·Ry(B)·Rx(C)`.
pub const KUKA: ControllerPreset = ControllerPreset {
    name: "kuka",
    brand: "KUKA",
    positions: PositionUnit::Millimetre,
    orientation: OrientationFormat::Abc,
    native_position: ["x", "y", "z"],
    native_orientation: &["a", "b", "c"],
    convention: "x,y,z,a,b,c: millimetres; degrees, R = Rz(A)·Ry(B)·Rx(C)",
    assumption: Some("positions in millimetres and angles in degrees, as the pendant shows them"),
};

/// ABB: quaternion `q1..q4`, scalar first.
pub const ABB: ControllerPreset = ControllerPreset {
    name: "abb",
    brand: "ABB",
    positions: PositionUnit::Millimetre,
    orientation: OrientationFormat::AbbQuaternion,
    native_position: ["x", "y", "z"],
    native_orientation: &["q1", "q2", "q3", "q4"],
    convention: "x,y,z,q1,q2,q3,q4: millimetres; quaternion, q1 the scalar part",
    assumption: Some("positions in millimetres, as in a RAPID robtarget"),
};

/// FANUC: `W, P, R` with `R = Rz(R)·Ry(P)·Rx(W)`.
pub const FANUC: ControllerPreset = ControllerPreset {
    name: "fanuc",
    brand: "FANUC",
    positions: PositionUnit::Millimetre,
    orientation: OrientationFormat::Wpr,
    native_position: ["x", "y", "z"],
    native_orientation: &["w", "p", "r"],
    convention: "x,y,z,w,p,r: millimetres; degrees, R = Rz(R)·Ry(P)·Rx(W)",
    assumption: Some("positions in millimetres and angles in degrees, as the pendant shows them"),
};

/// Yaskawa: fixed X-Y-Z angles `Rx, Ry, Rz` (FANUC's W, P, R).
pub const YASKAWA: ControllerPreset = ControllerPreset {
    name: "yaskawa",
    brand: "Yaskawa (Motoman)",
    positions: PositionUnit::Millimetre,
    orientation: OrientationFormat::Wpr,
    native_position: ["x", "y", "z"],
    native_orientation: &["rx", "ry", "rz"],
    convention: "x,y,z,rx,ry,rz: millimetres; degrees about fixed X, Y, Z, R = Rz(rz)·Ry(ry)·Rx(rx) (FANUC's W,P,R)",
    assumption: Some(
        "the export calls the fixed X-Y-Z angles rx,ry,rz (W, P, R in that order); millimetres and degrees",
    ),
};

/// Stäubli: rotated X-Y′-Z″ Euler angles `rx, ry, rz` in degrees.
pub const STAUBLI: ControllerPreset = ControllerPreset {
    name: "staubli",
    brand: "Stäubli",
    positions: PositionUnit::Millimetre,
    orientation: OrientationFormat::EulerXyz,
    native_position: ["x", "y", "z"],
    native_orientation: &["rx", "ry", "rz"],
    convention: "x,y,z,rx,ry,rz: millimetres; degrees, rotated X-Y′-Z″, R = Rx(rx)·Ry(ry)·Rz(rz)",
    assumption: Some(
        "sources disagree on Stäubli's convention (RoboDK groups it with Z-Y-Z): check against the controller; millimetres and degrees",
    ),
};

/// Kawasaki: `O, A, T` rotated Z-Y′-Z″ Euler angles.
pub const KAWASAKI: ControllerPreset = ControllerPreset {
    name: "kawasaki",
    brand: "Kawasaki",
    positions: PositionUnit::Millimetre,
    orientation: OrientationFormat::EulerZyz,
    native_position: ["x", "y", "z"],
    native_orientation: &["o", "a", "t"],
    convention: "x,y,z,o,a,t: millimetres; degrees, rotated Z-Y′-Z″, R = Rz(O)·Ry(A)·Rz(T)",
    assumption: Some("O, A, T are the Z-Y′-Z″ angles in that order; millimetres and degrees"),
};

/// Comau: `A, E, R` rotated Z-Y′-Z″ Euler angles.
pub const COMAU: ControllerPreset = ControllerPreset {
    name: "comau",
    brand: "Comau",
    positions: PositionUnit::Millimetre,
    orientation: OrientationFormat::EulerZyz,
    native_position: ["x", "y", "z"],
    native_orientation: &["a", "e", "r"],
    convention: "x,y,z,a,e,r: millimetres; degrees, rotated Z-Y′-Z″, R = Rz(A)·Ry(E)·Rz(R)",
    assumption: Some("A, E, R are the Z-Y′-Z″ angles in that order; millimetres and degrees"),
};

/// Every preset, in the order `--help` lists them.
static PRESETS: [&ControllerPreset; 8] = [
    &UR, &KUKA, &ABB, &FANUC, &YASKAWA, &STAUBLI, &KAWASAKI, &COMAU,
];

impl Registry for ControllerPreset {
    const KIND: &'static str = "controller";

    fn entries() -> &'static [&'static Self] {
        &PRESETS
    }

    fn entry_name(&self) -> &'static str {
        self.name
    }

    fn entry_summary(&self) -> &'static str {
        self.convention
    }
}

#[cfg(test)]
mod unit_tests {
    use super::*;

    #[test]
    fn every_convention_line_starts_with_the_native_columns() {
        for p in PRESETS {
            assert!(
                p.convention
                    .starts_with(&format!("{}:", p.native_columns())),
                "{}",
                p.name
            );
            assert_eq!(p.native_orientation.len(), p.orientation.columns().len());
        }
    }
}
