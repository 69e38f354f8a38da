//! Sphere fits: algebraic (direct and Jacobi), geometric, known radius.

use crate::util::cell::around;
use proptest::prelude::*;
use tcpcal::Error;
use tcpcal::calibration::sphere_fit_algebraic::{AlgebraicSystem, JacobiOptions, fit_algebraic};
use tcpcal::calibration::sphere_fit_geometric::{fit_geometric, fit_known_radius};
use tcpcal::math::{Vec3, mm};

fn cap_points(center: Vec3, radius: f64, pole: Vec3, cap_deg: f64, n: usize) -> Vec<Vec3> {
    let mut points = vec![center + pole * radius];
    for j in 1..n {
        let az = std::f64::consts::TAU * j as f64 / (n - 1) as f64;
        points.push(
            center
                + around(
                    &pole,
                    cap_deg.to_radians() * (0.5 + 0.5 * (j % 2) as f64),
                    az,
                ) * radius,
        );
    }
    points
}

proptest! {
    #[test]
    fn every_fit_is_exact_on_exact_points(
        cx in -1.0f64..1.0, cy in -1.0f64..1.0, cz in 0.0f64..1.0,
        r_mm in 3.0f64..30.0, px in -1.0f64..1.0, py in -1.0f64..1.0, pz in 0.1f64..1.0,
        cap in 30.0f64..90.0, n in 5usize..16,
    ) {
        let c = Vec3::new(cx, cy, cz);
        let r = mm(r_mm);
        let points = cap_points(c, r, Vec3::new(px, py, pz).normalize(), cap, n);
        let a = fit_algebraic(&points).unwrap();
        prop_assert!((a.center - c).norm() < 1e-12 && (a.radius - r).abs() < 1e-12);
        let g = fit_geometric(&points).unwrap();
        prop_assert!((g.sphere.center - c).norm() < 1e-12 && (g.sphere.radius - r).abs() < 1e-12);
        let k = fit_known_radius(&points, r).unwrap();
        prop_assert!((k.sphere.center - c).norm() < 1e-12);
    }
}

#[test]
fn geometric_fit_beats_algebraic_on_a_small_noisy_cap() {
    // On a small cap the algebraic fit is biased toward small spheres; the geometric
    // fit (maximum likelihood) is not, so averaged over many draws it is closer.
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};
    let mut rng = rand::rngs::StdRng::seed_from_u64(3);
    let noise = Normal::new(0.0, mm(0.01)).unwrap();
    let (c, r) = (Vec3::zeros(), mm(10.0));
    let (mut bias_a, mut bias_g) = (0.0, 0.0);
    for _ in 0..400 {
        let points: Vec<Vec3> = cap_points(c, r, Vec3::z(), 25.0, 12)
            .into_iter()
            .map(|p| p + Vec3::from_fn(|_, _| noise.sample(&mut rng)))
            .collect();
        bias_a += fit_algebraic(&points).unwrap().radius - r;
        bias_g += fit_geometric(&points).unwrap().sphere.radius - r;
    }
    assert!(
        bias_a < 0.0,
        "algebraic radius should be biased low: {bias_a}"
    );
    assert!(
        bias_g.abs() < bias_a.abs(),
        "geometric bias {bias_g} vs algebraic {bias_a}"
    );
}

#[test]
fn jacobi_converges_and_matches_direct() {
    // The paper's pattern (pole + 4 around, axis-aligned) gives a diagonal system.
    let points = cap_points(
        Vec3::new(0.245, 0.907, 0.284),
        mm(13.5),
        Vec3::new(0.2, -0.1, 1.0).normalize(),
        45.0,
        9,
    );
    let system = AlgebraicSystem::new(&points).unwrap();
    assert!(system.jacobi_spectral_radius() < 1.0);
    let direct = system.solve_direct().unwrap();
    let (jacobi, iterations) = system.solve_jacobi(&JacobiOptions::default()).unwrap();
    assert!(iterations > 1);
    assert!(
        (jacobi.center - direct.center).norm() < 1e-12,
        "{:e}",
        (jacobi.center - direct.center).norm()
    );
    assert!((jacobi.radius - direct.radius).abs() < 1e-12);
}

#[test]
fn jacobi_diverges_and_says_so() {
    // Points spread mostly along (1,1,1): the scatter matrix is far from diagonally
    // dominant and the Jacobi iteration matrix has spectral radius > 1.
    let axis = Vec3::new(1.0, 1.0, 1.0).normalize();
    let c = Vec3::zeros();
    let r = mm(10.0);
    let side = axis.cross(&Vec3::x()).normalize();
    let mut points = Vec::new();
    for i in 0..9 {
        let t = -1.2 + 0.3 * i as f64;
        let wobble = 0.08 * ((i % 3) as f64 - 1.0);
        let d = (axis * t.sin()
            + side * t.cos() * 0.2
            + axis.cross(&side) * wobble
            + Vec3::new(0.0, 0.0, 0.0))
        .normalize();
        points.push(c + d * r);
    }
    let system = AlgebraicSystem::new(&points).unwrap();
    let rho = system.jacobi_spectral_radius();
    assert!(
        rho > 1.0,
        "test set-up: spectral radius {rho} must exceed 1"
    );
    assert!(system.solve_direct().is_ok());
    match system.solve_jacobi(&JacobiOptions::default()) {
        Err(Error::NotConverged { what, message, .. }) => {
            assert!(what.contains("Jacobi"), "{what}");
            assert!(message.contains("direct"), "{message}");
        }
        other => panic!("expected non-convergence, got {other:?}"),
    }
}

#[test]
fn jacobi_iteration_cap_is_an_error() {
    let points = cap_points(
        Vec3::zeros(),
        mm(10.0),
        Vec3::new(0.3, 0.5, 1.0).normalize(),
        40.0,
        8,
    );
    let system = AlgebraicSystem::new(&points).unwrap();
    let options = JacobiOptions {
        tolerance_m: 1e-30,
        max_iterations: 3,
    };
    assert!(matches!(
        system.solve_jacobi(&options),
        Err(Error::NotConverged { iterations: 3, .. })
    ));
}

#[test]
fn coplanar_points_are_degenerate() {
    let points: Vec<Vec3> = (0..6)
        .map(|i| {
            let a = i as f64;
            Vec3::new(a.cos(), a.sin(), 0.0) * mm(10.0)
        })
        .collect();
    assert!(matches!(
        fit_algebraic(&points),
        Err(Error::Degenerate { .. })
    ));
    assert!(matches!(
        fit_algebraic(&points[..3]),
        Err(Error::Degenerate { .. })
    ));
}
