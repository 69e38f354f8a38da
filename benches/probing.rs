//! Probing benchmarks: one full simulated touch (IK, contact query, refinement, trigger,
//! recording) on the UR10e with the closed-form IK, and one whole calibration (4 groups ×
//! 5 touches of the main stylus).

#![allow(missing_docs)]

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;
use std::path::Path;
use tcpcal::probing::simulate::{CalibrationKinds, simulate_calibration};
use tcpcal::probing::streams::TrialStreams;
use tcpcal::probing::touch::{ProbingModels, simulate_touch};
use tcpcal::scenario::Scenario;

fn benches(c: &mut Criterion) {
    let text = "[robot_noise]\nrepeatability_rp_mm = 0.05\n[controller]\ncycle_ms = 2.0\n[probe]\nrepeatability_2sigma_um = 1.0\n[robot.kinematic_errors]\norigin_translation_mm = { normal = { mean = 0.0, std = 0.1 } }\n";
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/bench.toml");
    let s = Scenario::from_toml_str(text, &path).expect("scenario");
    let streams = TrialStreams::new(1, 0);
    let world = s.trial_world(&mut streams.robot()).expect("world");
    let calibration = streams.calibration(0);
    let mut rng = calibration.touch(0, 0, 0);
    // Each touch is simulated afresh and refined once, so its contact carries no model
    // of the kinematic error (a study's repeats would reuse it: `repeated_contacts`).
    let models = ProbingModels {
        record_joints: true,
        repeated_contacts: false,
        ..ProbingModels::from(&s)
    };
    let stylus = &world.tool.styli[0];
    let axis = (stylus.ball_center - stylus.stem_from).normalize();
    let targets: Vec<_> = (0..s.procedure.orientations.len())
        .flat_map(|g| s.procedure.group_targets(g, &axis).collect::<Vec<_>>())
        .collect();
    let mut g = c.benchmark_group("probing");
    g.throughput(Throughput::Elements(targets.len() as u64));
    g.bench_function("touches_ur10e_closed_form", |b| {
        b.iter(|| {
            let mut seed = s.procedure.ik_seed;
            for t in &targets {
                let _ = black_box(simulate_touch(
                    &world,
                    &models,
                    0,
                    t,
                    s.procedure.standoff,
                    &mut seed,
                    &mut rng,
                ));
            }
        })
    });
    // As studies run it: the recorded pose without solving the recorded joints (exact
    // without encoder noise, see `ProbingModels::record_joints`).
    let study_models = ProbingModels {
        record_joints: false,
        ..models.clone()
    };
    g.bench_function("touches_ur10e_closed_form_study", |b| {
        b.iter(|| {
            let mut seed = s.procedure.ik_seed;
            for t in &targets {
                let _ = black_box(simulate_touch(
                    &world,
                    &study_models,
                    0,
                    t,
                    s.procedure.standoff,
                    &mut seed,
                    &mut rng,
                ));
            }
        })
    });
    g.throughput(Throughput::Elements(1));
    g.bench_function("calibration_log_paper_case", |b| {
        b.iter(|| {
            simulate_calibration(
                &world,
                &s.procedure,
                &models,
                &s.operator,
                &s.styli,
                CalibrationKinds {
                    sphere: true,
                    pin: true,
                },
                &calibration,
            )
            .map(|c| c.log.len())
        })
    });
    g.finish();
}

criterion_group!(probing, benches);
criterion_main!(probing);
