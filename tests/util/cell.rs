//! Synthetic calibration cells for tests and benchmarks: a sphere, styli, orientations
//! and touch points, built directly from the geometry (no robot), optionally with
//! Gaussian noise on the flange positions.

#![allow(dead_code)]

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, StandardNormal};
use std::f64::consts::TAU;
use tcpcal::math::{Mat3, Vec3, abc_to_matrix, mm, rot_x};
use tcpcal::touchlog::{TouchKind, TouchLog, TouchLogBuilder, TouchRow};

/// A cell's truth and the touch log it produced.
#[derive(Debug, Clone)]
pub struct Cell {
    /// The touch log.
    pub log: TouchLog,
    /// True TCPs (metres), by stylus index.
    pub tcp: Vec<Vec3>,
    /// True sphere centre.
    pub center: Vec3,
    /// Orientations, per stylus, per group.
    pub orientations: Vec<Vec<Mat3>>,
}

/// What to build.
#[derive(Debug, Clone)]
pub struct CellSpec {
    /// Number of styli.
    pub styli: usize,
    /// Orientations per stylus.
    pub orientations: usize,
    /// Touches per group.
    pub touches: usize,
    /// Largest tilt of an orientation from "tool down", degrees.
    pub max_tilt_deg: f64,
    /// Polar half-angle of the touch pattern around the pole, degrees.
    pub cap_deg: f64,
    /// Flange position noise, standard deviation per axis, metres.
    pub noise_m: f64,
    /// Write the radii into the log.
    pub radii_known: bool,
    /// Also add `point` rows (four-point alignments on the sphere centre), one per
    /// orientation, with the same noise.
    pub points: bool,
}

impl Default for CellSpec {
    fn default() -> Self {
        CellSpec {
            styli: 1,
            orientations: 4,
            touches: 5,
            max_tilt_deg: 45.0,
            cap_deg: 45.0,
            noise_m: 0.0,
            radii_known: true,
            points: false,
        }
    }
}

fn random_unit(rng: &mut StdRng) -> Vec3 {
    loop {
        let v = Vec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        let n = v.norm();
        if n > 0.1 && n <= 1.0 {
            return v / n;
        }
    }
}

/// A rotation by a random angle in `[0, max]` about a random axis.
pub fn random_tilt(rng: &mut StdRng, max_rad: f64) -> Mat3 {
    let axis = random_unit(rng);
    let angle = rng.random_range(0.0..=max_rad);
    *tcpcal::math::Rot3::from_axis_angle(&tcpcal::math::UnitVec3::new_normalize(axis), angle)
        .matrix()
}

pub use tcpcal::probing::procedure::around;

/// Gaussian noise, σ per axis.
fn noise(rng: &mut StdRng, sigma: f64) -> Vec3 {
    Vec3::from_fn(|_, _| {
        let z: f64 = StandardNormal.sample(rng);
        z * sigma
    })
}

/// Builds a cell from a seed.
pub fn cell(seed: u64, spec: &CellSpec) -> Cell {
    let mut rng = StdRng::seed_from_u64(seed);
    let center = Vec3::new(
        mm(rng.random_range(-600.0..600.0)),
        mm(rng.random_range(200.0..900.0)),
        mm(rng.random_range(0.0..600.0)),
    );
    let sphere_radius = mm(rng.random_range(5.0..25.0));
    let names = ["main", "upper", "lower", "side", "fifth"];
    let mut builder = TouchLogBuilder::new();
    let mut tcps = Vec::new();
    let mut all_orientations = Vec::new();
    let mut balls = Vec::new();
    for name in names.iter().take(spec.styli) {
        // TCP up to 400 mm long, pointing roughly along the flange z axis.
        let length = mm(rng.random_range(50.0..400.0));
        let dir = around(
            &Vec3::z(),
            rng.random_range(0.0..0.6),
            rng.random_range(0.0..TAU),
        );
        let tcp = dir * length;
        let ball = mm(rng.random_range(0.5..3.0));
        let rho = sphere_radius + ball;
        let down = rot_x(std::f64::consts::PI);
        let mut orientations = Vec::new();
        for g in 0..spec.orientations {
            let r = random_tilt(&mut rng, spec.max_tilt_deg.to_radians()) * down;
            orientations.push(r);
            // The pole of the touch pattern: from the sphere centre toward the flange.
            let pole = -(r * tcp).normalize();
            let offset = rng.random_range(0.0..TAU);
            for j in 0..spec.touches {
                let d = if j == 0 {
                    pole
                } else {
                    let az = offset + TAU * (j - 1) as f64 / (spec.touches - 1) as f64;
                    around(
                        &pole,
                        spec.cap_deg.to_radians() * rng.random_range(0.6..1.0),
                        az,
                    )
                };
                let ball_center = center + d * rho;
                let p = ball_center - r * tcp + noise(&mut rng, spec.noise_m);
                builder
                    .push(
                        name,
                        &(g + 1).to_string(),
                        TouchKind::Sphere,
                        TouchRow::pose(p, r),
                    )
                    .expect("consistent rows");
            }
            if spec.points {
                let p = center - r * tcp + noise(&mut rng, spec.noise_m);
                builder
                    .push(
                        name,
                        &format!("p{}", g + 1),
                        TouchKind::Point,
                        TouchRow::pose(p, r),
                    )
                    .expect("consistent rows");
            }
        }
        tcps.push(tcp);
        balls.push(ball);
        all_orientations.push(orientations);
    }
    let mut log = builder.finish().expect("consistent rows");
    if spec.radii_known {
        log.sphere_radius = Some(sphere_radius);
        for (s, b) in log.styli.iter_mut().zip(&balls) {
            s.ball_radius = Some(*b);
        }
    }
    Cell {
        log,
        tcp: tcps,
        center,
        orientations: all_orientations,
    }
}

/// The paper's Table 1 orientations (degrees A, B, C).
pub const PAPER_TABLE1_ABC_DEG: [[f64; 3]; 4] = [
    [-180.0, 0.0, -180.0],
    [0.0, 0.0, -180.0],
    [-180.0, 0.0, 180.0],
    [-180.0, 0.0, 90.0],
];

/// The paper's orientations as matrices.
pub fn paper_orientations() -> Vec<Mat3> {
    PAPER_TABLE1_ABC_DEG
        .iter()
        .map(|a| abc_to_matrix(a[0].to_radians(), a[1].to_radians(), a[2].to_radians()))
        .collect()
}
