//! The crate's one error type. Every variant names where the problem is (file, line,
//! column, key, stylus, group) and what is wrong, so the message alone lets a user fix it.
//!
//! Exit codes (see `main.rs`): every variant here is exit status 2 ("bad input or data
//! that cannot be calibrated"); a failed accuracy gate is not an error and exits 1.

use std::path::PathBuf;

/// Everything that can go wrong in tcpcal.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read or written. Check the path and permissions.
    #[error("{path}: {action}: {source}")]
    Io {
        /// The file or directory concerned.
        path: PathBuf,
        /// What was being done ("cannot read", "cannot write", …).
        action: &'static str,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },

    /// A touch-log CSV (or another table) is malformed at a line, optionally a column.
    #[error("{}{message}", table_place(file, *line, column.as_deref()))]
    Table {
        /// The file (or `<input>` for text without a file).
        file: PathBuf,
        /// 1-based line number in the file.
        line: u64,
        /// The column concerned, when there is one.
        column: Option<String>,
        /// What is wrong.
        message: String,
    },

    /// A configuration file (scenario, tool, URDF) has a bad or unknown key or value.
    #[error("{}{}: {message}", file.display(), key.as_ref().map(|k| format!(": key `{k}`")).unwrap_or_default())]
    Config {
        /// The configuration file (scenario, tool file or URDF).
        file: PathBuf,
        /// The key (dotted path) concerned, when there is one.
        key: Option<String>,
        /// What is wrong, with the line when known.
        message: String,
    },

    /// A command-line value is invalid.
    #[error("{flag}: {message}")]
    Usage {
        /// The flag (`--ball-radius-mm`) or argument as the user typed it.
        flag: String,
        /// What is wrong.
        message: String,
    },

    /// The data cannot determine the result: too few touches, degenerate orientations,
    /// a singular system. Collect more or better-spread data.
    #[error("{at}{message}")]
    Degenerate {
        /// The stylus and group concerned (none for the whole log).
        at: DataContext,
        /// What is degenerate, with numbers.
        message: String,
    },

    /// An iterative solver did not converge (for example the paper's Jacobi iteration on
    /// a matrix that is not diagonally dominant). Use a direct solver instead.
    #[error("{what}{} did not converge after {iterations} iterations: {message}", at.suffix())]
    NotConverged {
        /// The solver ("Jacobi iteration").
        what: String,
        /// The stylus and group it was solving (none for the whole log).
        at: DataContext,
        /// Iterations spent before giving up.
        iterations: usize,
        /// The last change or residual, and a hint.
        message: String,
    },

    /// A pose of a procedure cannot be used: unreachable within the joint limits, or
    /// something other than the intended ball touches. Change the pose set or the scene.
    #[error("{pose}: {message}")]
    Pose {
        /// Which pose ("stylus `main`, orientation 2 (A, B, C = …), direction 3, contact").
        pose: String,
        /// What is wrong: the IK failure, or what is in the way.
        message: String,
    },

    /// The user cancelled a study (the cancel flag of
    /// [`RunOptions`](crate::study::RunOptions) was set): it stopped between trials and
    /// wrote no results, not even partial ones. Run it again to get them.
    #[error("cancelled by the user (Ctrl-C): no results were written")]
    Cancelled,
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// A `Degenerate` error for a named stylus.
    pub fn degenerate(stylus: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Degenerate {
            at: DataContext::stylus(stylus),
            message: message.into(),
        }
    }

    /// A `Degenerate` error about the data as a whole (no one stylus).
    pub fn degenerate_data(message: impl Into<String>) -> Self {
        Error::Degenerate {
            at: DataContext::default(),
            message: message.into(),
        }
    }

    /// The same error placed in a group of a stylus (for the errors of a data problem,
    /// `Degenerate` and `NotConverged`; any other error is returned unchanged).
    pub fn in_group(self, stylus: &str, label: &str, line: u64) -> Self {
        let place = || DataContext {
            stylus: Some(stylus.to_string()),
            group: Some(GroupContext {
                label: label.to_string(),
                line,
            }),
        };
        match self {
            Error::Degenerate { message, .. } => Error::Degenerate {
                at: place(),
                message,
            },
            Error::NotConverged {
                what,
                iterations,
                message,
                ..
            } => Error::NotConverged {
                what,
                at: place(),
                iterations,
                message,
            },
            other => other,
        }
    }
}

/// Where in a touch log a data problem is: a stylus, optionally one of its groups.
/// Empty means the log as a whole.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct DataContext {
    /// The stylus's name.
    pub stylus: Option<String>,
    /// The group, when the problem is in one.
    pub group: Option<GroupContext>,
}

/// A group of a touch log, as an error names it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GroupContext {
    /// The group's label (the `group` column).
    pub label: String,
    /// The line of its first touch.
    pub line: u64,
}

impl DataContext {
    /// A whole stylus.
    pub fn stylus(name: impl Into<String>) -> Self {
        DataContext {
            stylus: Some(name.into()),
            group: None,
        }
    }

    /// `, group `2` of stylus `main` (line 14)` (after a solver's name), or nothing.
    fn suffix(&self) -> String {
        match (&self.stylus, &self.group) {
            (Some(s), Some(g)) => {
                format!(", group `{}` of stylus `{s}` (line {})", g.label, g.line)
            }
            (Some(s), None) => format!(", stylus `{s}`"),
            (None, _) => String::new(),
        }
    }
}

impl std::fmt::Display for DataContext {
    /// `stylus `main`: group `2` (line 14): ` (before a message), or nothing.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if let Some(s) = &self.stylus {
            write!(f, "stylus `{s}`: ")?;
        }
        if let Some(g) = &self.group {
            write!(f, "group `{}` (line {}): ", g.label, g.line)?;
        }
        Ok(())
    }
}

/// Where a table error is, `file:line: column `c`: `, leaving out what is unknown (a log
/// built in memory has no file and no lines).
fn table_place(file: &std::path::Path, line: u64, column: Option<&str>) -> String {
    let mut place = file.display().to_string();
    if line > 0 {
        place = if place.is_empty() {
            format!("line {line}")
        } else {
            format!("{place}:{line}")
        };
    }
    if let Some(c) = column {
        place = if place.is_empty() {
            format!("column `{c}`")
        } else {
            format!("{place}: column `{c}`")
        };
    }
    if place.is_empty() {
        place
    } else {
        place + ": "
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_table_error_names_what_is_known_of_its_place() {
        let e = |file: &str, line: u64, column: Option<&str>| {
            Error::Table {
                file: file.into(),
                line,
                column: column.map(str::to_string),
                message: "empty value".into(),
            }
            .to_string()
        };
        assert_eq!(
            e("t.csv", 7, Some("x_mm")),
            "t.csv:7: column `x_mm`: empty value"
        );
        assert_eq!(e("t.csv", 7, None), "t.csv:7: empty value");
        // A log built in memory: no `:0:`.
        assert_eq!(e("", 0, Some("x_mm")), "column `x_mm`: empty value");
        assert_eq!(e("", 0, None), "empty value");
    }
}
