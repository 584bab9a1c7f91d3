//! AMMR's full-body models through the mechanics (`ANYSCRIPT_CORPUS`, the folder that holds
//! `AnyBody+ammr`; without it every benchmark says so and measures nothing):
//! * `standing_model_inverse_dynamics_one_step`: `StandingModel.Main.any`'s `Main.Study`
//!   (1 step, 112 segments, 1,249 muscle columns over cylinders, ellipsoids and tori, the
//!   over-determinate kinematics of the mannequin's weak drivers), the run only: the model is
//!   analysed once, outside the measurement;
//! * `cross_trainer_inverse_dynamics_full_motion`: `CrossTrainer.main.any`'s 61 steps of a
//!   whole-body cyclic motion. The gait example `Plug-in-gait_Simple/FullBody.main.any` does
//!   not run its kinematics yet (its force plates are placed from the C3D file's values,
//!   which the system's collection does not have at load time), so the longest AMMR
//!   full-body motion whose inverse dynamics runs stands in for it.
//!
//! `ANYSCRIPT_CORPUS=... cargo bench -p engine --bench mech_ammr`; figures in the README.

#[path = "../examples/common/ammr.rs"]
mod ammr;
#[allow(dead_code)]
#[path = "../examples/common/mod.rs"]
mod common;

use std::hint::black_box;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use engine::analysis::Analysis;
use engine::mech::{self, Operation, RunStatus};

/// Runs the inverse dynamics of `study`; the steps it ran.
fn inverse_dynamics(analysis: &Analysis, study: &str) -> usize {
    let cancel = AtomicBool::new(false);
    let result = mech::run(
        analysis,
        study,
        Operation::InverseDynamics,
        &cancel,
        &mut |_, _| {},
    );
    assert_eq!(result.status, RunStatus::Ok, "{:#?}", result.messages);
    result.steps
}

fn full_body(c: &mut Criterion) {
    let Some(folder) = ammr::ammr_folder() else {
        return;
    };
    let models = [
        (
            "standing_model_inverse_dynamics_one_step",
            "Application/Examples/StandingModel/StandingModel.Main.any",
        ),
        (
            "cross_trainer_inverse_dynamics_full_motion",
            "Application/Examples/CrossTrainer/CrossTrainer.main.any",
        ),
    ];
    let mut group = c.benchmark_group("ammr");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(30));
    for (name, main) in models {
        let analysis = match ammr::analyse(&folder, main) {
            Ok(analysis) => analysis,
            Err(text) => {
                eprintln!("{name}: skipped ({text})");
                continue;
            }
        };
        group.bench_function(name, |b| {
            b.iter(|| black_box(inverse_dynamics(&analysis, "Main.Study")))
        });
    }
    group.finish();
    ammr::clean_up();
}

criterion_group!(benches, full_body);
criterion_main!(benches);
