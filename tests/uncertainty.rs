//! The reported uncertainty against the empirical scatter of repeated noisy calibrations.

use crate::util::cell::{CellSpec, cell};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use tcpcal::calibration::{CalibrationOptions, Method, calibrate};
use tcpcal::math::{Vec3, mm};

#[test]
fn reported_std_matches_scatter_and_95_percent_region_covers() {
    const REPEATS: usize = 1000;
    let spec = CellSpec {
        orientations: 6,
        touches: 10,
        max_tilt_deg: 50.0,
        points: true,
        ..CellSpec::default()
    };
    let exact = cell(99, &spec);
    let noise = Normal::new(0.0, mm(0.005)).unwrap();
    let mut rng = rand::rngs::StdRng::seed_from_u64(2026);
    for method in Method::all() {
        let mut estimates = Vec::with_capacity(REPEATS);
        let mut reported_variance = Vec3::zeros();
        let mut covered = 0usize;
        for _ in 0..REPEATS {
            let mut log = exact.log.clone();
            for p in &mut log.positions {
                *p += Vec3::from_fn(|_, _| noise.sample(&mut rng));
            }
            let r = calibrate(
                &log,
                &CalibrationOptions {
                    method,
                    ..Default::default()
                },
            )
            .unwrap();
            let s = &r.styli[0];
            estimates.push(s.tcp);
            reported_variance += s.covariance.diagonal();
            if s.covers_95(&exact.tcp[0]) {
                covered += 1;
            }
        }
        let mean = estimates.iter().sum::<Vec3>() / REPEATS as f64;
        let empirical = estimates
            .iter()
            .map(|e| (e - mean).component_mul(&(e - mean)))
            .sum::<Vec3>()
            / (REPEATS - 1) as f64;
        for axis in 0..3 {
            let ratio = (reported_variance[axis] / REPEATS as f64).sqrt() / empirical[axis].sqrt();
            assert!(
                (0.85..=1.15).contains(&ratio),
                "{method} axis {axis}: reported/empirical std = {ratio:.3}"
            );
        }
        let coverage = covered as f64 / REPEATS as f64;
        eprintln!(
            "{method}: std ratio {:?}, coverage {coverage:.3}",
            (0..3)
                .map(
                    |a| ((reported_variance[a] / REPEATS as f64).sqrt() / empirical[a].sqrt()
                        * 1000.0)
                        .round()
                        / 1000.0
                )
                .collect::<Vec<_>>()
        );
        assert!(
            (0.93..=0.97).contains(&coverage),
            "{method}: 95 % region covers {coverage:.3}"
        );
    }
}
