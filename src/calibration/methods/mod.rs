//! The registered calibration methods: one file each, one line each in the list below.
//!
//! To add a method, write `methods/my_method.rs` with a unit struct implementing
//! [`super::CalibrationMethod`] and add `my_method::MyMethod,` to `register!`: the CLI's
//! `--method`, `calibrate`'s reports and the studies' `methods = [...]` then know it.

use super::CalibrationMethod;

/// Declares each method's module and lists the methods in [`METHODS`].
macro_rules! register {
    ($($module:ident :: $method:ident),+ $(,)?) => {
        $(mod $module; pub use $module::$method;)+
        /// Every calibration method, in the order `--help` and the docs list them.
        pub static METHODS: &[&dyn CalibrationMethod] = &[$(&$module::$method),+];
    };
}

register! {
    virtual_reference::VirtualReference,
    stacked::Stacked,
    joint::Joint,
    four_point::FourPoint,
}
