//! The robots and tools shipped with tcpcal, built into the binary: a scenario names one
//! by its bare name (`urdf = "ur10e"`, `file = "paper_probe"`) and finds it wherever the
//! scenario and the binary are.

/// A data file built into the binary.
#[derive(Debug, PartialEq, Eq)]
pub struct ShippedFile {
    /// The name a scenario gives it: the file name without its extension (`ur10e`).
    pub name: &'static str,
    /// Where it lives in the tcpcal source tree (`robots/ur10e.urdf`); named in messages.
    pub source: &'static str,
    /// Its text.
    pub text: &'static str,
}

/// The shipped robots (`robots/*.urdf`; see `robots/README.md`).
pub const ROBOTS: &[ShippedFile] = &[
    ShippedFile {
        name: "ur10e",
        source: "robots/ur10e.urdf",
        text: include_str!("../robots/ur10e.urdf"),
    },
    ShippedFile {
        name: "ur5e",
        source: "robots/ur5e.urdf",
        text: include_str!("../robots/ur5e.urdf"),
    },
    ShippedFile {
        name: "kr6_r900_sixx",
        source: "robots/kr6_r900_sixx.urdf",
        text: include_str!("../robots/kr6_r900_sixx.urdf"),
    },
];

/// The shipped tools (`tools/*.toml`).
pub const TOOLS: &[ShippedFile] = &[ShippedFile {
    name: "paper_probe",
    source: "tools/paper_probe.toml",
    text: include_str!("../tools/paper_probe.toml"),
}];

/// Whether `name` is a bare name (no path separator, no extension): how a scenario names
/// a shipped file rather than a path.
pub fn is_bare_name(name: &str) -> bool {
    !name.is_empty() && !name.contains(['/', '\\', '.'])
}

/// The file of `files` called `name`.
pub fn find(files: &'static [ShippedFile], name: &str) -> Option<&'static ShippedFile> {
    files.iter().find(|f| f.name == name)
}

/// The names of `files`, comma-separated (for messages).
pub fn names(files: &[ShippedFile]) -> String {
    files.iter().map(|f| f.name).collect::<Vec<_>>().join(", ")
}
