//! `calibrate`'s output formats: one type implementing [`CalibrationFormat`] each,
//! listed in [`CALIBRATION_FORMATS`]; `--format NAME` finds them there.

use super::calibration_json::{calibration_json, write_calibration_json};
use super::calibration_text::calibration_text;
use crate::calibration::Calibration;
use crate::registry::{Registered, Registry};
use crate::touchlog::TouchLog;

/// A way to print a calibration.
pub trait CalibrationFormat: Sync + Send + std::panic::RefUnwindSafe + 'static {
    /// The name `--format` takes.
    fn name(&self) -> &'static str;
    /// One line for `--help`.
    fn summary(&self) -> &'static str;
    /// The whole output for a calibration of `log`, ending in a newline.
    fn render(&self, log: &TouchLog, calibration: &Calibration) -> String;
    /// Writes [`CalibrationFormat::render`]'s bytes to `out` (a format with a large output
    /// writes it as it goes).
    ///
    /// # Errors
    /// Any error of writing to `out`.
    fn write_to(
        &self,
        log: &TouchLog,
        calibration: &Calibration,
        out: &mut dyn std::io::Write,
    ) -> std::io::Result<()> {
        out.write_all(self.render(log, calibration).as_bytes())
    }
}

/// Every output format of `calibrate`.
pub static CALIBRATION_FORMATS: &[&dyn CalibrationFormat] = &[&Text, &Json];

/// A registered output format, by name (`"json".parse::<OutputFormat>()`).
pub type OutputFormat = Registered<dyn CalibrationFormat>;

impl Registry for dyn CalibrationFormat {
    const KIND: &'static str = "format";
    fn entries() -> &'static [&'static Self] {
        CALIBRATION_FORMATS
    }
    fn entry_name(&self) -> &'static str {
        self.name()
    }
    fn entry_summary(&self) -> &'static str {
        self.summary()
    }
}

impl Default for Registered<dyn CalibrationFormat> {
    /// The readable report.
    fn default() -> Self {
        OutputFormat::by_name("text").expect("the text format is registered")
    }
}

/// The readable report ([`calibration_text`]).
#[derive(Debug, Clone, Copy)]
pub struct Text;

impl CalibrationFormat for Text {
    fn name(&self) -> &'static str {
        "text"
    }
    fn summary(&self) -> &'static str {
        "the readable report: per stylus the TCP, its std, residuals, groups, pose design; warnings"
    }
    fn render(&self, log: &TouchLog, calibration: &Calibration) -> String {
        calibration_text(log, calibration)
    }
}

/// One pretty-printed JSON object ([`calibration_json`]).
#[derive(Debug, Clone, Copy)]
pub struct Json;

impl CalibrationFormat for Json {
    fn name(&self) -> &'static str {
        "json"
    }
    fn summary(&self) -> &'static str {
        "one JSON object (the contract other tools read; README: `--json`)"
    }
    fn render(&self, log: &TouchLog, calibration: &Calibration) -> String {
        let mut s = serde_json::to_string_pretty(&calibration_json(log, calibration))
            .unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"));
        s.push('\n');
        s
    }
    fn write_to(
        &self,
        log: &TouchLog,
        calibration: &Calibration,
        out: &mut dyn std::io::Write,
    ) -> std::io::Result<()> {
        write_calibration_json(log, calibration, None, out)
    }
}
