//! The world: analytic casts against parry, tool files, contact queries, the pose-set
//! check on the paper's setup.

use super::robot::{PAPER_TABLE1_ABC_DEG, load, robot_path};
use proptest::prelude::*;
use std::path::{Path, PathBuf};
use tcpcal::math::parry_convert::{to_parry_pose, to_parry_vector};
use tcpcal::math::{Mat3, Vec3, abc_to_matrix, deg, mm};
use tcpcal::robot::{Joints, Pose, Robot};
use tcpcal::tool::Tool;
use tcpcal::world::{
    FormError, MovingPart, SceneConfig, SceneItem, TouchPlan, World, ray_ball, ray_capsule,
};

pub fn tool_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tools")
        .join("paper_probe.toml")
}

pub fn paper_world() -> World {
    let robot = Robot::new(load("ur10e.urdf"));
    let tool = Tool::load(&tool_path()).expect("paper probe loads");
    World::new(robot, tool, SceneConfig::paper()).expect("world builds")
}

/// An elbow-up UR10e configuration above the paper's sphere.
pub fn paper_seed() -> Joints {
    Joints::from([
        deg(-20.0),
        deg(-60.0),
        deg(-100.0),
        deg(-110.0),
        deg(90.0),
        0.0,
    ])
}

/// The paper's Table 1 orientations as matrices.
pub fn table1_orientations() -> Vec<Mat3> {
    PAPER_TABLE1_ABC_DEG
        .iter()
        .map(|a| abc_to_matrix(deg(a[0]), deg(a[1]), deg(a[2])))
        .collect()
}

/// Five approach directions for a stylus axis `axis`: straight along it and four at 45°.
pub fn five_directions(axis: &Vec3) -> Vec<Vec3> {
    let helper = if axis.x.abs() < 0.9 {
        Vec3::x()
    } else {
        Vec3::y()
    };
    let e1 = axis.cross(&helper).normalize();
    let e2 = axis.cross(&e1);
    let s = std::f64::consts::FRAC_1_SQRT_2;
    vec![
        *axis,
        (axis + e1) * s,
        (axis - e1) * s,
        (axis + e2) * s,
        (axis - e2) * s,
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn ball_sphere_cast_is_analytic_to_a_picometre(
        gap in 1e-6f64..0.05,
        offset_fraction in 0.0f64..0.95,
        theta in 0.0f64..std::f64::consts::TAU,
        phi in 0.0f64..std::f64::consts::PI,
        ball_radius in 0.5e-3f64..5e-3,
    ) {
        let center = Vec3::new(0.2451135, 0.907839, 0.2840553);
        let sphere_radius = 0.0125;
        let reach = sphere_radius + ball_radius;
        let d = Vec3::new(phi.sin() * theta.cos(), phi.sin() * theta.sin(), phi.cos());
        let helper = if d.x.abs() < 0.9 { Vec3::x() } else { Vec3::y() };
        let lateral = d.cross(&helper).normalize() * (offset_fraction * reach);
        // Ball centre: `gap` before the sphere of radius `reach` along d, offset laterally.
        let along = (reach * reach - lateral.norm_squared()).sqrt();
        let start = center - d * (along + gap) + lateral;
        let e = ray_ball(&start, &d, &center, reach).expect("hits");
        prop_assert!((e.distance - gap).abs() < 1e-12, "analytic {} vs {}", e.distance, gap);
        // parry's own ball–ball shape cast agrees.
        let hit = parry3d_f64::query::cast_shapes(
            &to_parry_pose(&Mat3::identity(), &center),
            to_parry_vector(&Vec3::zeros()),
            &parry3d_f64::shape::Ball::new(sphere_radius),
            &to_parry_pose(&Mat3::identity(), &start),
            to_parry_vector(&d),
            &parry3d_f64::shape::Ball::new(ball_radius),
            parry3d_f64::query::ShapeCastOptions::default(),
        )
        .expect("supported")
        .expect("hits");
        prop_assert!((hit.time_of_impact - e.distance).abs() < 1e-12, "parry {} vs {}", hit.time_of_impact, e.distance);
    }

    #[test]
    fn capsule_cast_agrees_with_parry(
        ax in -0.05f64..0.05, ay in -0.05f64..0.05, bz in 0.01f64..0.3,
        dx in -1.0f64..1.0, dy in -1.0f64..1.0, dz in -1.0f64..1.0,
    ) {
        let d = Vec3::new(dx, dy, dz);
        prop_assume!(d.norm() > 0.1);
        let d = d.normalize();
        let (a, b) = (Vec3::new(ax, ay, 0.0) - d * 0.2, Vec3::new(0.0, 0.0, bz) - d * 0.2);
        let radius = 0.0145;
        let mine = ray_capsule(&Vec3::zeros(), &d, &a, &b, radius).map(|e| e.distance);
        let capsule = parry3d_f64::shape::Capsule::new(to_parry_vector(&a), to_parry_vector(&b), radius);
        let parry = parry3d_f64::query::cast_shapes(
            &to_parry_pose(&Mat3::identity(), &Vec3::zeros()),
            to_parry_vector(&d),
            &parry3d_f64::shape::Ball::new(1e-9),
            &to_parry_pose(&Mat3::identity(), &Vec3::zeros()),
            to_parry_vector(&Vec3::zeros()),
            &capsule,
            parry3d_f64::query::ShapeCastOptions::default(),
        )
        .expect("supported")
        .map(|h| h.time_of_impact);
        match (mine, parry) {
            (Some(m), Some(p)) => prop_assert!((m - p).abs() < 1e-6, "{m} vs {p}"),
            (None, None) => {}
            (m, p) => prop_assert!(false, "mine {m:?}, parry {p:?}"),
        }
    }
}

#[test]
fn the_paper_probe_loads_with_the_papers_tcp() {
    let tool = Tool::load(&tool_path()).expect("loads");
    let (k, main) = tool.stylus("main").expect("main stylus");
    assert_eq!(k, 0);
    assert!((main.ball_center - Vec3::new(-1.870e-3, -0.023e-3, 389.313e-3)).norm() < 1e-15);
    assert!(tool.stylus("upper").is_some() && tool.stylus("lower").is_some());
}

fn tool_error(text: &str) -> String {
    match Tool::from_toml_str(text, Path::new("probe.toml")) {
        Ok(_) => panic!("accepted a bad tool file"),
        Err(e) => e.to_string(),
    }
}

const GOOD_STYLUS: &str = r#"
[[stylus]]
name = "main"
ball_center_mm = [0.0, 0.0, 100.0]
ball_radius_mm = 1.0
stem_from_mm = [0.0, 0.0, 10.0]
stem_radius_mm = 0.5
"#;

#[test]
fn malformed_tool_files_give_clear_errors() {
    let missing = Tool::load(Path::new("/nonexistent/probe.toml"))
        .unwrap_err()
        .to_string();
    assert!(missing.contains("/nonexistent/probe.toml"), "{missing}");

    let unknown = tool_error(&format!("name = \"t\"\n{GOOD_STYLUS}ball_radius = 1.0\n"));
    assert!(
        unknown.contains("probe.toml") && unknown.contains("ball_radius"),
        "{unknown}"
    );

    let no_ball =
        tool_error("name = \"t\"\n[[stylus]]\nname = \"m\"\nball_center_mm = [0.0, 0.0, 1.0]\n");
    assert!(no_ball.contains("ball_radius_mm"), "{no_ball}");

    let thick = tool_error(&format!(
        "name = \"t\"\n{}",
        GOOD_STYLUS.replace("0.5", "1.5")
    ));
    assert!(thick.contains("stylus[0].stem_radius_mm"), "{thick}");

    let shape = tool_error(&format!(
        "name = \"t\"\n[[body]]\nname = \"b\"\nshape = \"cone\"\n{GOOD_STYLUS}"
    ));
    assert!(
        shape.contains("body[0].shape") && shape.contains("cone"),
        "{shape}"
    );

    let cylinder = tool_error(&format!(
        "name = \"t\"\n[[body]]\nname = \"b\"\nshape = \"cylinder\"\nfrom_mm = [0.0, 0.0, 0.0]\nto_mm = [0.0, 0.0, 5.0]\n{GOOD_STYLUS}"
    ));
    assert!(cylinder.contains("body[0].radius_mm"), "{cylinder}");

    let none = tool_error("name = \"t\"\n");
    assert!(none.contains("stylus"), "{none}");

    let syntax = tool_error("name = \n");
    assert!(syntax.contains("probe.toml"), "{syntax}");
}

#[test]
fn touching_the_sphere_from_above_is_the_main_ball_at_the_analytic_distance() {
    let world = paper_world();
    let scene = world.scene;
    let main = &world.tool.styli[0];
    let down = Vec3::new(0.0, 0.0, -1.0);
    let r = abc_to_matrix(deg(-180.0), 0.0, deg(-180.0));
    let gap = mm(5.0);
    let ball = scene.sphere_center - down * (scene.sphere_radius + main.ball_radius + gap);
    let flange = Pose::new(r, ball - r * main.ball_center);
    let hit = world
        .cast_tool(&flange, &(down * mm(10.0)))
        .expect("touches");
    assert!(hit.is_ball_on_sphere(0), "{hit:?}");
    assert!((hit.distance_m - gap).abs() < 1e-12, "{}", hit.distance_m);
    assert!((hit.normal - Vec3::z()).norm() < 1e-9);
    // Too short a move: no contact.
    assert!(world.cast_tool(&flange, &(down * mm(4.0))).is_none());
}

#[test]
fn a_form_error_moves_the_contact_by_the_local_deviation() {
    let robot = Robot::new(load("ur10e.urdf"));
    let tool = Tool::load(&tool_path()).expect("loads");
    let mut scene = SceneConfig::paper();
    let form = FormError {
        amplitude_m: 1e-6,
        lobes: 3,
    };
    scene.sphere_form_error = Some(form);
    let world = World::new(robot, tool, scene).expect("builds");
    // Along -x through the centre: contact direction u = +x, deviation = +amplitude.
    let start = scene.sphere_center + Vec3::new(0.05, 0.0, 0.0);
    let e = world
        .ball_on_sphere(&start, &Vec3::new(-1.0, 0.0, 0.0), 1e-3)
        .expect("hits");
    let expected = 0.05 - (scene.sphere_radius + 1e-3 + form.deviation(&Vec3::x()));
    assert!((form.deviation(&Vec3::x()) - 1e-6).abs() < 1e-18);
    // The gap function agrees: zero at the cast's contact.
    let flange_at_contact = Pose::from_translation(start + Vec3::new(-e.distance, 0.0, 0.0));
    let gap_world = World::new(
        Robot::new(load("ur10e.urdf")),
        Tool::from_toml_str(
            "name = \"t\"\n[[stylus]]\nname = \"p\"\nball_center_mm = [0.0, 0.0, 0.0]\nball_radius_mm = 1.0\nstem_from_mm = [0.0, 0.0, -50.0]\nstem_radius_mm = 0.5\n",
            Path::new("t.toml"),
        )
        .expect("tool"),
        scene,
    )
    .expect("builds");
    assert!(gap_world.ball_gap(&flange_at_contact, 0).abs() < 1e-12);
    assert!(gap_world.ball_gap(&Pose::from_translation(start), 0) > 0.0);
    assert!(
        (e.distance - expected).abs() < 1e-12,
        "{} vs {}",
        e.distance,
        expected
    );
}

#[test]
fn ur10e_paper_pose_set_is_reachable_and_collision_free() {
    let world = paper_world();
    let orientations = table1_orientations();
    for (i, r) in orientations.iter().enumerate() {
        let axis = (r * world.tool.styli[0].ball_center).normalize();
        let directions = five_directions(&axis);
        let plan = TouchPlan {
            stylus: "main",
            orientations: std::slice::from_ref(r),
            approach_directions: &directions,
            standoff_m: mm(5.0),
            retract_m: mm(5.0),
            seed: paper_seed(),
        };
        let touches = world
            .check_pose_set(&plan)
            .unwrap_or_else(|e| panic!("orientation {}: {e}", i + 1));
        assert_eq!(touches.len(), 5);
        for t in &touches {
            let reached = world.robot.nominal.forward(&t.contact);
            assert!((reached.translation - t.flange_contact.translation).norm() < 1e-9);
            assert!(world.robot.nominal.within_limits(&t.start));
        }
    }
}

#[test]
fn an_approach_that_drives_the_stem_into_the_sphere_is_named() {
    let world = paper_world();
    let r = abc_to_matrix(deg(-180.0), 0.0, deg(-180.0));
    let axis = (r * world.tool.styli[0].ball_center).normalize();
    let side = axis.cross(&Vec3::x()).normalize();
    // 60° from "backwards along the stylus": the contact on the ball lies where the stem
    // leaves it, so the stem reaches the sphere first.
    let d = -axis * 0.5 + side * (3.0f64.sqrt() / 2.0);
    let plan = TouchPlan {
        stylus: "main",
        orientations: &[r],
        approach_directions: &[d],
        standoff_m: mm(5.0),
        retract_m: mm(5.0),
        seed: paper_seed(),
    };
    let err = world.check_pose_set(&plan).unwrap_err().to_string();
    assert!(err.contains("the stem of stylus `main`"), "{err}");
    assert!(err.contains("the calibration sphere"), "{err}");
    assert!(
        err.contains("orientation 1") && err.contains("direction 1"),
        "{err}"
    );
}

#[test]
fn an_unknown_stylus_and_a_blocked_start_pose_are_named() {
    let world = paper_world();
    let r = abc_to_matrix(deg(-180.0), 0.0, deg(-180.0));
    let mut plan = TouchPlan {
        stylus: "side",
        orientations: &[r],
        approach_directions: &[Vec3::new(0.0, 0.0, -1.0)],
        standoff_m: mm(5.0),
        retract_m: mm(5.0),
        seed: paper_seed(),
    };
    let err = world.check_pose_set(&plan).unwrap_err().to_string();
    assert!(err.contains("`side`") && err.contains("main"), "{err}");
    // Touching from straight below: the ball's start pose is inside the sphere's stem.
    plan.stylus = "main";
    let up = abc_to_matrix(0.0, 0.0, 0.0);
    plan.orientations = std::slice::from_ref(&up);
    let upward = [Vec3::new(0.0, 0.0, 1.0)];
    plan.approach_directions = &upward;
    let err = world.check_pose_set(&plan).unwrap_err().to_string();
    assert!(
        err.contains("orientation 1") && err.contains("start pose"),
        "{err}"
    );
    assert!(err.contains("the calibration sphere's stem"), "{err}");
}

#[test]
fn a_link_driven_into_the_table_is_found() {
    let world = paper_world();
    assert!(
        world
            .cast_links(&Joints::zeros(), &Joints::zeros())
            .is_none()
    );
    let hits: Vec<_> = [1.2, -1.2]
        .iter()
        .filter_map(|q2| {
            let q = Joints::from([0.0, *q2, 0.0, 0.0, 0.0, 0.0]);
            world.cast_links(&Joints::zeros(), &q)
        })
        .collect();
    assert!(!hits.is_empty());
    for h in hits {
        assert!(matches!(h.moving, MovingPart::Link(_)), "{h:?}");
        assert_eq!(h.scene, SceneItem::Table);
        assert!(h.fraction > 0.0 && h.fraction < 1.0);
    }
}

#[test]
fn pose_robot_places_the_kinematic_bodies_by_the_true_kinematics() {
    use tcpcal::math::parry_convert::from_parry_vector;
    use tcpcal::robot::KinematicErrors;
    let mut errors = KinematicErrors::default();
    errors.origin_translation_m[2] = Vec3::new(1e-3, -2e-3, 0.5e-3);
    errors.joint_zero_offset_rad[4] = deg(0.2);
    let robot = Robot::with_errors(load("ur10e.urdf"), errors);
    let tool = Tool::load(&tool_path()).expect("loads");
    let mut world = World::new(robot, tool, SceneConfig::paper()).expect("builds");
    let q = paper_seed();
    world.pose_robot(&q);
    let main = world.tool.styli[0].clone();
    let expected = world.true_flange(&q).transform_point(&main.ball_center);
    let nominal = world
        .robot
        .nominal
        .forward(&q)
        .transform_point(&main.ball_center);
    let balls: Vec<Vec3> = world
        .colliders
        .iter()
        .filter(|(_, c)| c.parent().is_some())
        .filter(|(_, c)| {
            c.shape()
                .as_ball()
                .is_some_and(|b| b.radius == main.ball_radius)
        })
        .map(|(_, c)| from_parry_vector(c.translation()))
        .collect();
    assert_eq!(balls.len(), 1);
    assert!(
        (balls[0] - expected).norm() < 1e-12,
        "{:?} vs {expected:?}",
        balls[0]
    );
    assert!(
        (balls[0] - nominal).norm() > 1e-4,
        "the true pose differs from the nominal one"
    );
    // The scene colliders are the query pipeline's: five fixed ones.
    assert_eq!(world.scene_handles().len(), 5);
}

#[test]
fn casts_are_deterministic_to_the_bit() {
    let world = paper_world();
    let r = abc_to_matrix(deg(-180.0), 0.0, deg(90.0));
    let main = &world.tool.styli[0];
    for d in five_directions(&(r * main.ball_center).normalize()) {
        let ball = world.scene.sphere_center
            - d * (world.scene.sphere_radius + main.ball_radius + mm(3.0));
        let flange = Pose::new(r, ball - r * main.ball_center);
        let a = world.cast_tool(&flange, &(d * mm(6.0))).expect("touches");
        let b = world.cast_tool(&flange, &(d * mm(6.0))).expect("touches");
        assert!(a.is_ball_on_sphere(0), "{a:?}");
        assert_eq!(a.distance_m.to_bits(), b.distance_m.to_bits());
        assert!((a.distance_m - mm(3.0)).abs() < 1e-12);
    }
}

#[test]
fn scene_tables_read_millimetres_with_paper_defaults_and_name_bad_keys() {
    use tcpcal::world::SceneFile;
    let file: SceneFile = toml::from_str(
        "sphere_radius_mm = 10.0\nsphere_form_error = { amplitude_um = 0.2, lobes = 3 }\n",
    )
    .expect("parses");
    let scene = file.to_config(Path::new("s.toml"), "scene").expect("valid");
    assert_eq!(scene.sphere_radius, mm(10.0));
    assert_eq!(scene.sphere_center, SceneConfig::paper().sphere_center);
    assert_eq!(scene.sphere_form_error.map(|f| f.lobes), Some(3));
    assert!(toml::from_str::<SceneFile>("sphere_radius = 10.0").is_err());
    let low: SceneFile = toml::from_str("sphere_center_mm = [245.0, 907.0, 20.0]").expect("parses");
    let err = low
        .to_config(Path::new("s.toml"), "scene")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("s.toml") && err.contains("scene") && err.contains("above its base"),
        "{err}"
    );
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, failure_persistence: None, ..ProptestConfig::default() })]

    /// Corrupting any part of the shipped tool file gives an error or a tool that builds a
    /// world, never a panic.
    #[test]
    fn corrupted_tool_files_never_panic(start in 0usize..3000, len in 0usize..30, junk in "[0-9a-z\\[\\]=\" .,-]{0,10}") {
        let text = std::fs::read_to_string(tool_path()).expect("readable");
        let start = start.min(text.len());
        let end = (start + len).min(text.len());
        if text.is_char_boundary(start) && text.is_char_boundary(end) {
            let corrupted = format!("{}{}{}", &text[..start], junk, &text[end..]);
            if let Ok(tool) = Tool::from_toml_str(&corrupted, Path::new("c.toml")) {
                let world = World::new(Robot::new(load("ur10e.urdf")), tool, SceneConfig::paper());
                if let Ok(world) = world {
                    let _ = world.cast_tool(&world.true_flange(&paper_seed()), &Vec3::new(0.0, 0.0, -0.01));
                }
            }
        }
    }
}

#[test]
fn a_drawn_robot_is_reproducible_and_its_world_loads_from_files() {
    use rand::SeedableRng;
    use tcpcal::robot::{Distribution, KinematicErrorModel};
    let model = KinematicErrorModel {
        origin_translation_mm: Distribution::Normal {
            mean: 0.0,
            std: 0.2,
        },
        origin_rotation_deg: Distribution::Normal {
            mean: 0.0,
            std: 0.01,
        },
        joint_zero_offset_deg: Distribution::Uniform {
            low: -0.05,
            high: 0.05,
        },
    };
    let a = Robot::draw(
        load("ur10e.urdf"),
        &model,
        &mut rand::rngs::StdRng::seed_from_u64(3),
    );
    let b = Robot::draw(
        load("ur10e.urdf"),
        &model,
        &mut rand::rngs::StdRng::seed_from_u64(3),
    );
    assert_eq!(a.truth, b.truth);
    assert_ne!(a.truth, a.nominal);
    let world = World::load(
        &robot_path("ur10e.urdf"),
        &tool_path(),
        SceneConfig::paper(),
    )
    .expect("loads");
    assert_eq!(world.tool.styli.len(), 3);
    let err = World::load(
        &robot_path("missing.urdf"),
        &tool_path(),
        SceneConfig::paper(),
    )
    .err()
    .expect("missing file")
    .to_string();
    assert!(err.contains("missing.urdf"), "{err}");
}

#[test]
fn link_colliders_of_an_arm_with_non_z_axes_sit_where_the_urdf_puts_them() {
    use tcpcal::math::parry_convert::from_parry_vector;
    let robot = Robot::new(load("kr6_r900_sixx.urdf"));
    let tool = Tool::load(&tool_path()).expect("loads");
    let mut world = World::new(robot, tool, SceneConfig::paper()).expect("builds");
    // At zero joints every URDF rotation is the identity: link_2's capsule centre is its
    // origin (0.2275, −0.09, 0) plus link_2's frame at (0.025, 0, 0.4).
    world.pose_robot(&Joints::zeros());
    let upper_arm: Vec<Vec3> = world
        .colliders
        .iter()
        .filter(|(_, c)| {
            c.shape()
                .as_capsule()
                .is_some_and(|k| (k.radius - 0.06).abs() < 1e-12)
        })
        .map(|(_, c)| from_parry_vector(c.translation()))
        .collect();
    assert_eq!(upper_arm.len(), 1);
    assert!(
        (upper_arm[0] - Vec3::new(0.2525, -0.09, 0.4)).norm() < 1e-12,
        "{:?}",
        upper_arm[0]
    );
    // Turning A2 (axis +y) by −90° swings the arm upright about (0.025, 0, 0.4).
    world.pose_robot(&Joints::from([
        0.0,
        -std::f64::consts::FRAC_PI_2,
        0.0,
        0.0,
        0.0,
        0.0,
    ]));
    let moved: Vec<Vec3> = world
        .colliders
        .iter()
        .filter(|(_, c)| {
            c.shape()
                .as_capsule()
                .is_some_and(|k| (k.radius - 0.06).abs() < 1e-12)
        })
        .map(|(_, c)| from_parry_vector(c.translation()))
        .collect();
    assert!(
        (moved[0] - Vec3::new(0.025, -0.09, 0.4 + 0.2275)).norm() < 1e-12,
        "{:?}",
        moved[0]
    );
}
