//! The `tcpcal` Python package's native module (`tcpcal._tcpcal`): the crate's touch-log
//! reader, calibration, studies, identification and kinematics, with numpy arrays in
//! and out. No second implementation: every function calls the library.

mod arrays;
mod calibration;
mod errors;
mod robot;
mod study;
mod touch_log;

use pyo3::prelude::*;

/// tcpcal: touch-probe TCP calibration for six-axis robots (the Rust library's bindings).
#[pymodule]
fn _tcpcal(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add_class::<touch_log::TouchLog>()?;
    m.add_class::<calibration::Calibration>()?;
    m.add_class::<robot::Robot>()?;
    m.add_function(wrap_pyfunction!(touch_log::read_touch_log, m)?)?;
    m.add_function(wrap_pyfunction!(calibration::calibrate, m)?)?;
    m.add_function(wrap_pyfunction!(study::run_study, m)?)?;
    m.add_function(wrap_pyfunction!(robot::identify, m)?)?;
    m.add_function(wrap_pyfunction!(errors::_raise_error, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
