//! One random stream per purpose: a parameter at exactly 0 consumes the same draws as a
//! tiny one (sweep points share their random numbers), and adding a method or a stylus
//! changes nobody else's numbers.

use std::path::Path;
use tcpcal::math::Vec3;
use tcpcal::scenario::Scenario;
use tcpcal::study::trial::{TrialContext, TrialOutcome, TrialWorlds};

fn scenario(text: &str) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/test.toml");
    Scenario::from_toml_str(text, &path).unwrap_or_else(|e| panic!("{e}"))
}

fn outcomes(s: &Scenario, trials: u64) -> Vec<TrialOutcome> {
    let ctx = TrialContext::new(s, 99);
    let mut worlds = TrialWorlds::new(s).unwrap();
    (0..trials).map(|i| ctx.run(&mut worlds, i)).collect()
}

/// Every calibrated TCP of method `m`, stylus `k` over the outcomes, metres.
fn tcps(o: &[TrialOutcome], m: usize, k: usize) -> Vec<Vec3> {
    o.iter()
        .flat_map(|t| t.results[m][k].repeats.iter().map(|r| r.unwrap().tcp))
        .collect()
}

/// The Table 2 cell with every noise source at `zero` (0 or a tiny value), on top of
/// lobing and pretravel (the same in both).
fn cell(zero: &str, methods: &str, styli: &str) -> String {
    format!(
        r#"
[tool]
styli = {styli}
[probe]
lobe_amplitude_um = 1.0
pretravel_lateral_um = 5.0
repeatability_2sigma_um = {zero}
[robot]
kinematic_errors = {{ origin_translation_mm = {{ normal = {{ mean = 0.0, std = {zero} }} }} }}
[robot_noise]
repeatability_rp_mm = {zero}
[controller]
cycle_ms = {zero}
[operator]
lateral_sigma_mm = {zero}
depth_sigma_mm = {zero}
pin_wobble_sigma_mm = {zero}
jog_increment_mm = {zero}
[study]
trials = 4
repeats = 2
methods = {methods}
[verification]
measurements = 2
"#
    )
}

#[test]
fn a_parameter_at_zero_shares_its_random_numbers_with_a_tiny_one() {
    // A σ or cycle of exactly 0 used to skip its draws and shift every later one, so a
    // sweep's zero point shared no random numbers with the others. Now the two cells
    // differ by 1e-12 in every noise parameter and must agree to first order: any
    // difference beyond ~1e-12 relative would be a different draw.
    let methods = r#"["four-point", "virtual-reference", "joint"]"#;
    let zero = outcomes(&scenario(&cell("0.0", methods, r#"["main"]"#)), 3);
    let tiny = outcomes(&scenario(&cell("1e-12", methods, r#"["main"]"#)), 3);
    for m in 0..3 {
        let (a, b) = (tcps(&zero, m, 0), tcps(&tiny, m, 0));
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).norm() < 1e-12, "method {m}: {x:?} vs {y:?}");
        }
    }
    // The verification measurements too.
    for (x, y) in zero.iter().zip(&tiny) {
        let (cx, cy) = (
            &x.results[1][0].verification_centers,
            &y.results[1][0].verification_centers,
        );
        assert_eq!(cx.len(), 2);
        for (p, q) in cx.iter().zip(cy) {
            assert!((p - q).norm() < 1e-12, "{p:?} vs {q:?}");
        }
    }
}

#[test]
fn adding_a_method_or_a_stylus_leaves_the_others_bit_identical() {
    let noisy = "0.01";
    let base = outcomes(
        &scenario(&cell(noisy, r#"["virtual-reference"]"#, r#"["main"]"#)),
        4,
    );
    // Adding four-point makes the trial simulate pin alignments too; adding a method
    // before the others moves their index; adding a stylus adds touches.
    let more = outcomes(
        &scenario(&cell(
            noisy,
            r#"["four-point", "joint", "virtual-reference"]"#,
            r#"["upper", "main"]"#,
        )),
        4,
    );
    for (a, b) in base.iter().zip(&more) {
        let (x, y) = (&a.results[0][0], &b.results[2][1]);
        assert_eq!(x.repeats, y.repeats, "trial {}", a.index);
        assert_eq!(x.verification_centers, y.verification_centers);
    }
    // ...and the numbers are really random: two trials differ.
    assert_ne!(base[0].results[0][0].repeats, base[1].results[0][0].repeats);
}
