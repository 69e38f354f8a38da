//! The Python exceptions: `TcpcalError` and one subclass per kind of the crate's
//! [`tcpcal::Error`], each carrying the CLI's message and, as attributes, where the
//! problem is (file, line, column, key, stylus, group, argument).

use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use tcpcal::Error;

pyo3::create_exception!(
    tcpcal,
    TcpcalError,
    PyException,
    "Base class of every tcpcal error: the message is the CLI's (exit status 2)."
);
pyo3::create_exception!(
    tcpcal,
    FileError,
    TcpcalError,
    "A file could not be read or written (`path`, `action`)."
);
pyo3::create_exception!(
    tcpcal,
    InputError,
    TcpcalError,
    "A touch log (or another table) is malformed (`file`, `line`, `column`)."
);
pyo3::create_exception!(
    tcpcal,
    ConfigError,
    TcpcalError,
    "A scenario, tool file or URDF has a bad or unknown key or value (`file`, `key`)."
);
pyo3::create_exception!(
    tcpcal,
    UsageError,
    TcpcalError,
    "An argument is invalid (`argument`: the Python keyword, `flag`: the CLI flag)."
);
pyo3::create_exception!(
    tcpcal,
    DegenerateError,
    TcpcalError,
    "The data cannot determine the result (`stylus`, `group`, `line` of the group)."
);
pyo3::create_exception!(
    tcpcal,
    NotConvergedError,
    TcpcalError,
    "An iterative solver did not converge (`solver`, `iterations`, `stylus`, `group`, `line`)."
);
pyo3::create_exception!(
    tcpcal,
    PoseError,
    TcpcalError,
    "A pose cannot be used or reached (`pose`)."
);
pyo3::create_exception!(
    tcpcal,
    CancelledError,
    TcpcalError,
    "A study was cancelled and wrote no results."
);

/// `--ball-radius-mm` → `ball_radius_mm` (the Python keyword of a CLI flag).
fn keyword(flag: &str) -> String {
    flag.trim_start_matches('-').replace('-', "_")
}

/// The Python exception of a crate error: its class by variant, the CLI's message, and
/// the variant's context as attributes (`None` when unknown).
pub fn to_py(e: Error) -> PyErr {
    Python::attach(|py| {
        let message = e.to_string();
        let attrs = PyDict::new(py);
        let set = |k: &str, v: Py<PyAny>| attrs.set_item(k, v).ok();
        let none = || py.None();
        let text = |s: &str| {
            s.into_pyobject(py)
                .map(|o| o.into_any().unbind())
                .unwrap_or_else(|_| none())
        };
        let opt_text = |s: Option<&str>| s.map(text).unwrap_or_else(none);
        let int = |n: u64| {
            n.into_pyobject(py)
                .map(|o| o.into_any().unbind())
                .unwrap_or_else(|_| none())
        };
        let err = match &e {
            Error::Io { path, action, .. } => {
                set("path", text(&path.display().to_string()));
                set("action", text(action));
                FileError::new_err(message)
            }
            Error::Table {
                file, line, column, ..
            } => {
                let f = file.display().to_string();
                set("file", if f.is_empty() { none() } else { text(&f) });
                set("line", if *line == 0 { none() } else { int(*line) });
                set("column", opt_text(column.as_deref()));
                InputError::new_err(message)
            }
            Error::Config { file, key, .. } => {
                set("file", text(&file.display().to_string()));
                set("key", opt_text(key.as_deref()));
                ConfigError::new_err(message)
            }
            Error::Usage { flag, .. } => {
                set("flag", text(flag));
                set("argument", text(&keyword(flag)));
                UsageError::new_err(message)
            }
            Error::Degenerate { at, .. } | Error::NotConverged { at, .. } => {
                set("stylus", opt_text(at.stylus.as_deref()));
                set(
                    "group",
                    opt_text(at.group.as_ref().map(|g| g.label.as_str())),
                );
                set(
                    "line",
                    at.group.as_ref().map(|g| int(g.line)).unwrap_or_else(none),
                );
                if let Error::NotConverged {
                    what, iterations, ..
                } = &e
                {
                    set("solver", text(what));
                    set("iterations", int(*iterations as u64));
                    NotConvergedError::new_err(message)
                } else {
                    DegenerateError::new_err(message)
                }
            }
            Error::Pose { pose, .. } => {
                set("pose", text(pose));
                PoseError::new_err(message)
            }
            Error::Cancelled => CancelledError::new_err(message),
        };
        let value = err.value(py);
        for (k, v) in attrs.iter() {
            if let Ok(k) = k.extract::<String>() {
                let _ = value.setattr(k.as_str(), v);
            }
        }
        err
    })
}

/// A [`UsageError`] for a Python argument (`argument` is its keyword).
pub fn usage(argument: &str, message: impl Into<String>) -> PyErr {
    to_py(Error::Usage {
        flag: argument.to_string(),
        message: message.into(),
    })
}

/// Converts a crate result into a Python one.
pub trait OrRaise<T> {
    /// The value, or the error as its Python exception.
    fn or_raise(self) -> PyResult<T>;
}

impl<T> OrRaise<T> for tcpcal::Result<T> {
    fn or_raise(self) -> PyResult<T> {
        self.map_err(to_py)
    }
}

/// Registers the exception classes in the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("TcpcalError", py.get_type::<TcpcalError>())?;
    m.add("FileError", py.get_type::<FileError>())?;
    m.add("InputError", py.get_type::<InputError>())?;
    m.add("ConfigError", py.get_type::<ConfigError>())?;
    m.add("UsageError", py.get_type::<UsageError>())?;
    m.add("DegenerateError", py.get_type::<DegenerateError>())?;
    m.add("NotConvergedError", py.get_type::<NotConvergedError>())?;
    m.add("PoseError", py.get_type::<PoseError>())?;
    m.add("CancelledError", py.get_type::<CancelledError>())?;
    Ok(())
}

/// Raises the exception of one error variant with made-up context (`kind`: `io`,
/// `table`, `config`, `usage`, `degenerate`, `not_converged`, `pose`, `cancelled`), so
/// that the tests can check every class and attribute of the mapping.
#[pyfunction]
pub fn _raise_error(kind: &str) -> PyResult<()> {
    use tcpcal::error::{DataContext, GroupContext};
    let at = DataContext {
        stylus: Some("main".into()),
        group: Some(GroupContext {
            label: "2".into(),
            line: 14,
        }),
    };
    let e = match kind {
        "io" => Error::Io {
            path: "missing.csv".into(),
            action: "cannot read",
            source: std::io::Error::from(std::io::ErrorKind::NotFound),
        },
        "table" => Error::Table {
            file: "t.csv".into(),
            line: 7,
            column: Some("x_mm".into()),
            message: "empty value".into(),
        },
        "config" => Error::Config {
            file: "s.toml".into(),
            key: Some("study.trials".into()),
            message: "must be positive".into(),
        },
        "usage" => Error::Usage {
            flag: "--sphere-radius-mm".into(),
            message: "-1 must be a positive length".into(),
        },
        "degenerate" => Error::Degenerate {
            at,
            message: "too few touches".into(),
        },
        "not_converged" => Error::NotConverged {
            what: "Jacobi iteration".into(),
            at,
            iterations: 100,
            message: "not diagonally dominant".into(),
        },
        "pose" => Error::Pose {
            pose: "orientation 2".into(),
            message: "unreachable".into(),
        },
        "cancelled" => Error::Cancelled,
        other => return Err(usage("kind", format!("unknown error kind `{other}`"))),
    };
    Err(to_py(e))
}
