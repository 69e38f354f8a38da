//! Benchmarks of the world: forward kinematics, closed-form and damped-least-squares
//! inverse kinematics, and a shape cast of the whole tool against the scene.
//!
//! Targets (one core): FK ≥ 10 M/s; closed-form UR IK, all branches ≥ 2 M/s; warm-started
//! DLS for a 1 mm move ≥ 500 k/s; whole-tool cast ≥ 1 M/s.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::path::Path;
use tcpcal::math::{Vec3, abc_to_matrix, deg, mm};
use tcpcal::robot::{
    ChainEnds, DlsOptions, Joints, Pose, Robot, UrGeometry, load_urdf_file, solve_dls,
};
use tcpcal::tool::Tool;
use tcpcal::world::{SceneConfig, World};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn ur10e() -> Robot {
    Robot::new(
        load_urdf_file(&root().join("robots/ur10e.urdf"), &ChainEnds::default())
            .expect("UR10e loads"),
    )
}

fn kinematics(c: &mut Criterion) {
    let robot = ur10e();
    let chain = robot.nominal;
    let q = Joints::from([0.3, -1.1, 1.4, -1.9, -1.5, 0.2]);
    c.bench_function("fk_ur10e", |b| b.iter(|| chain.forward(black_box(&q))));

    let geometry = UrGeometry::from_chain(&chain).expect("UR");
    let target = chain.forward(&q);
    c.bench_function("ik_ur10e_closed_form_all_branches", |b| {
        b.iter(|| geometry.solve_all(black_box(&target), 0.0))
    });

    let kuka = load_urdf_file(
        &root().join("robots/kr6_r900_sixx.urdf"),
        &ChainEnds::default(),
    )
    .expect("KUKA loads")
    .chain;
    let kq = Joints::from([0.2, -0.9, 0.8, 0.3, 0.7, 0.1]);
    let moved = kuka.forward(&kq).translated(&Vec3::new(mm(1.0), 0.0, 0.0));
    let options = DlsOptions::default();
    c.bench_function("ik_dls_kr6_1mm_warm_start", |b| {
        b.iter(|| solve_dls(&kuka, black_box(&moved), black_box(&kq), &options))
    });
    let moved_ur = chain.forward(&q).translated(&Vec3::new(mm(1.0), 0.0, 0.0));
    c.bench_function("ik_dls_ur10e_1mm_warm_start", |b| {
        b.iter(|| solve_dls(&chain, black_box(&moved_ur), black_box(&q), &options))
    });
}

fn tool_cast(c: &mut Criterion) {
    let tool = Tool::load(&root().join("tools/paper_probe.toml")).expect("probe loads");
    let world = World::new(ur10e(), tool, SceneConfig::paper()).expect("world");
    let main = world.tool.styli[0].clone();
    let r = abc_to_matrix(deg(-180.0), 0.0, deg(-180.0));
    // A 45° touch on the top of the sphere from 5 mm away, 7 mm of travel.
    let d = Vec3::new(0.0, 1.0, -1.0).normalize();
    let ball =
        world.scene.sphere_center - d * (world.scene.sphere_radius + main.ball_radius + mm(5.0));
    let flange = Pose::new(r, ball - r * main.ball_center);
    let travel = d * mm(7.0);
    assert!(
        world
            .cast_tool(&flange, &travel)
            .is_some_and(|h| h.is_ball_on_sphere(0))
    );
    c.bench_function("cast_whole_tool_against_scene", |b| {
        b.iter(|| world.cast_tool(black_box(&flange), black_box(&travel)))
    });
}

fn arm_cast(c: &mut Criterion) {
    let tool = Tool::load(&root().join("tools/paper_probe.toml")).expect("probe loads");
    let world = World::new(ur10e(), tool, SceneConfig::paper()).expect("world");
    let main = world.tool.styli[0].clone();
    let r = abc_to_matrix(deg(-180.0), 0.0, deg(-180.0));
    let d = Vec3::new(0.0, 0.0, -1.0);
    let ball =
        world.scene.sphere_center - d * (world.scene.sphere_radius + main.ball_radius + mm(5.0));
    let start = Pose::new(r, ball - r * main.ball_center);
    let seed = Joints::from([
        deg(85.0),
        deg(-112.0),
        deg(-63.0),
        deg(-94.0),
        deg(90.0),
        deg(175.0),
    ]);
    let q0 = world
        .robot
        .inverse_nominal(&start, &seed)
        .expect("reachable");
    let q1 = world
        .robot
        .inverse_nominal(&start.translated(&(d * mm(7.0))), &q0)
        .expect("reachable");
    // The whole touch move: tool and every link, as the pose check and probing ask it.
    c.bench_function("first_contact_tool_and_links_7mm_touch", |b| {
        b.iter(|| world.first_contact(black_box(&q0), black_box(&q1)))
    });
}

criterion_group!(benches, kinematics, tool_cast, arm_cast);
criterion_main!(benches);
