//! `calibrate --tcp-format NAME`: each stylus's TCP in a controller's own syntax and
//! units, ready to paste into its tool definition, with the 95 % region's half-width
//! beside it. One type implementing [`TcpFormat`] per controller, listed in
//! [`TCP_FORMATS`]; `--tcp-format NAME` finds them there (a second output axis beside
//! `--format`, see [`super::calibration_format`]).
//!
//! A touch-probe calibration determines the TCP's position in the flange frame, not a
//! tool orientation, so every line carries the flange's orientation (identity). When a
//! tool frame has a deliberate orientation, change only its X, Y, Z: every one of these
//! controllers gives the tool frame's origin in flange coordinates.

use crate::calibration::StylusCalibration;
use crate::math::to_mm;
use crate::registry::{Registered, Registry};

/// A controller's syntax for a tool centre point.
pub trait TcpFormat: Sync + Send + std::panic::RefUnwindSafe + 'static {
    /// The name `--tcp-format` takes.
    fn name(&self) -> &'static str;
    /// One line for `--help`: the syntax and units.
    fn summary(&self) -> &'static str;
    /// The TCP of one stylus in the controller's syntax (one line, no newline).
    fn render(&self, stylus: &StylusCalibration) -> String;
    /// A reminder printed once under the lines, when the pasted value is only part of
    /// what the controller stores (default: none).
    fn note(&self) -> Option<&'static str> {
        None
    }
}

/// Every controller syntax of `--tcp-format`.
pub static TCP_FORMATS: &[&dyn TcpFormat] = &[&Ur, &Kuka, &Abb, &Fanuc];

/// A registered controller syntax, by name (`"ur".parse::<ControllerFormat>()`).
pub type ControllerFormat = Registered<dyn TcpFormat>;

impl Registry for dyn TcpFormat {
    const KIND: &'static str = "tcp format";
    fn entries() -> &'static [&'static Self] {
        TCP_FORMATS
    }
    fn entry_name(&self) -> &'static str {
        self.name()
    }
    fn entry_summary(&self) -> &'static str {
        self.summary()
    }
}

/// The half-width of the TCP's 95 % coverage region, metres: the largest semi-axis of
/// the ellipsoid `(x − t)ᵀ Σ⁻¹ (x − t) ≤ k²` of [`StylusCalibration::covers_95`],
/// `sqrt(λ_max(Σ)·k²)` with `k² = coverage_radius_squared(0.95, 3, dof)`. `None` when it
/// cannot be estimated (no residual degrees of freedom, or a covariance that is not
/// finite): never a misleading 0.
pub fn half_width_95(stylus: &StylusCalibration) -> Option<f64> {
    let k2 = crate::stats::coverage_radius_squared(0.95, 3, stylus.dof);
    if !k2.is_finite() || stylus.covariance.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let lambda_max = stylus
        .covariance
        .symmetric_eigenvalues()
        .iter()
        .copied()
        .fold(0.0_f64, f64::max);
    let h = (lambda_max * k2).sqrt();
    h.is_finite().then_some(h)
}

/// A half-width for people: `0.0123 mm`, `3.1e-14 mm` below 0.0001 mm (an exact log),
/// `unknown` when it cannot be estimated.
pub fn format_half_width(half_width: Option<f64>) -> String {
    match half_width.map(to_mm) {
        None => "unknown".into(),
        Some(h) if h >= 1e-4 => format!("{h:.4} mm"),
        Some(h) => format!("{h:.1e} mm"),
    }
}

/// `v` with `decimals` decimals, without a `-0.000` look.
fn fixed(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

/// `v` with `decimals` decimals, trailing zeros dropped (`-0.00187`, `0.389313`, `0`).
fn trimmed(v: f64, decimals: usize) -> String {
    let s = fixed(v, decimals);
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// The decimals that give the largest of `values` `digits` significant digits (the
/// others get the same resolution, not sub-picometre digits of their own).
fn decimals_for(values: &[f64], digits: i32) -> usize {
    let largest = values.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    if largest == 0.0 || !largest.is_finite() {
        return 0;
    }
    usize::try_from(digits - 1 - largest.log10().floor() as i32).unwrap_or(0)
}

/// The TCP's components in millimetres.
fn tcp_mm(stylus: &StylusCalibration) -> [f64; 3] {
    [
        to_mm(stylus.tcp.x),
        to_mm(stylus.tcp.y),
        to_mm(stylus.tcp.z),
    ]
}

/// Universal Robots: a URScript pose `p[x, y, z, rx, ry, rz]` for the TCP setting or
/// `set_tcp(…)`. facts.md ("Orientation conventions"): "URScript poses are metres and
/// radians (`p[x, y, z, rx, ry, rz]`)"; the rotation vector is zero (the flange's
/// orientation). Metres, 9 significant digits on the largest component (1 nm for a TCP
/// under 1 m; the others at the same resolution), trailing zeros dropped.
#[derive(Debug, Clone, Copy)]
pub struct Ur;

impl TcpFormat for Ur {
    fn name(&self) -> &'static str {
        "ur"
    }
    fn summary(&self) -> &'static str {
        "Universal Robots: URScript pose p[x, y, z, 0, 0, 0], metres"
    }
    fn render(&self, stylus: &StylusCalibration) -> String {
        let t = [stylus.tcp.x, stylus.tcp.y, stylus.tcp.z];
        let d = decimals_for(&t, 9);
        format!(
            "p[{}, {}, {}, 0, 0, 0]",
            trimmed(t[0], d),
            trimmed(t[1], d),
            trimmed(t[2], d)
        )
    }
}

/// KUKA: a `FRAME` aggregate as `$TOOL` (or `TOOL_DATA[n]`) takes it,
/// `{X .., Y .., Z .., A 0, B 0, C 0}`, millimetres with 4 decimals; A, B, C in degrees
/// with facts.md's "KUKA A, B, C: R = Rz(A)·Ry(B)·Rx(C)", all 0 (the flange's
/// orientation).
#[derive(Debug, Clone, Copy)]
pub struct Kuka;

impl TcpFormat for Kuka {
    fn name(&self) -> &'static str {
        "kuka"
    }
    fn summary(&self) -> &'static str {
        "KUKA: $TOOL frame {X .., Y .., Z .., A 0, B 0, C 0}, mm"
    }
    fn render(&self, stylus: &StylusCalibration) -> String {
        let [x, y, z] = tcp_mm(stylus);
        format!(
            "{{X {}, Y {}, Z {}, A 0, B 0, C 0}}",
            fixed(x, 4),
            fixed(y, 4),
            fixed(z, 4)
        )
    }
}

/// ABB: the `tframe` part of RAPID `tooldata`, a `pose` `[[x,y,z],[q1,q2,q3,q4]]`,
/// millimetres with 4 decimals; the quaternion is the identity `[1,0,0,0]` (facts.md:
/// "ABB: quaternion [q1, q2, q3, q4] with q1 the scalar part").
#[derive(Debug, Clone, Copy)]
pub struct Abb;

impl TcpFormat for Abb {
    fn name(&self) -> &'static str {
        "abb"
    }
    fn summary(&self) -> &'static str {
        "ABB: tooldata's tframe [[x,y,z],[1,0,0,0]], mm (keep the tool's load data)"
    }
    fn render(&self, stylus: &StylusCalibration) -> String {
        let [x, y, z] = tcp_mm(stylus);
        format!(
            "[[{},{},{}],[1,0,0,0]]",
            fixed(x, 4),
            fixed(y, 4),
            fixed(z, 4)
        )
    }
    fn note(&self) -> Option<&'static str> {
        Some(
            "replace only the tframe of the tool's tooldata; keep its robhold and its load data (tload: mass, centre of gravity, inertia) as they are",
        )
    }
}

/// FANUC: the tool frame (UTOOL) as its Direct Entry screen takes it, X, Y, Z in
/// millimetres with the screen's 3 decimals; W, P, R (facts.md: "R = Rz(R)·Ry(P)·Rx(W)")
/// 0, the flange's orientation.
#[derive(Debug, Clone, Copy)]
pub struct Fanuc;

impl TcpFormat for Fanuc {
    fn name(&self) -> &'static str {
        "fanuc"
    }
    fn summary(&self) -> &'static str {
        "FANUC: UTOOL X, Y, Z (W, P, R 0), mm"
    }
    fn render(&self, stylus: &StylusCalibration) -> String {
        let [x, y, z] = tcp_mm(stylus);
        format!(
            "UTOOL X {}, Y {}, Z {}, W 0, P 0, R 0",
            fixed(x, 3),
            fixed(y, 3),
            fixed(z, 3)
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn significant_digits_drop_trailing_zeros_and_negative_zero() {
        let tcp = [-0.00187352574, -1e-20, 0.3893130000000001];
        let d = decimals_for(&tcp, 9);
        assert_eq!(d, 9);
        assert_eq!(trimmed(tcp[0], d), "-0.001873526");
        assert_eq!(trimmed(tcp[1], d), "0");
        assert_eq!(trimmed(tcp[2], d), "0.389313");
        assert_eq!(decimals_for(&[1.2345, 0.0, 0.0], 9), 8);
        assert_eq!(decimals_for(&[0.0; 3], 9), 0);
        assert_eq!(fixed(-0.00001, 4), "0.0000");
        assert_eq!(fixed(-0.5, 4), "-0.5000");
    }

    #[test]
    fn every_format_is_registered_by_name() {
        for name in ["ur", "kuka", "abb", "fanuc"] {
            let f: ControllerFormat = name.parse().unwrap();
            assert_eq!(f.name(), name);
        }
        assert!("nope".parse::<ControllerFormat>().is_err());
    }

    #[test]
    fn half_width_is_unknown_without_redundancy_never_zero() {
        assert_eq!(format_half_width(None), "unknown");
        assert_eq!(format_half_width(Some(1.23e-5)), "0.0123 mm");
        assert_eq!(format_half_width(Some(3.1e-17)), "3.1e-14 mm");
    }
}
