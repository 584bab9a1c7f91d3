//! Inverse dynamics with muscle recruitment, 100 time steps (`anyscript_mech::run`):
//! * `arm2d`: the tutorial arm (`tests/fixtures/mech/arm2d.any`: 2 segments, 8 via-point
//!   muscles, MR_Polynomial p = 3), target under 20 ms;
//! * `chain30`: a generated planar chain of 30 segments on revolute joints, each joint driven,
//!   with 300 via-point muscles (ten per joint, a third of them crossing two joints through a
//!   via point), target under 3 s;
//! * `growth`: the chain with 10, 20 and 30 segments (10 muscles per joint) at 25 steps, for
//!   the growth with coordinates; the growth with steps is linear by construction (every step
//!   is the same work);
//! * `wrapping`: the one-muscle wrapping fixture (`tests/fixtures/mech/wrapping.any`) over its
//!   cylinder (closed form), a sphere and an ellipsoid (a string of 20 points placed by
//!   L-BFGS from the last step's) and a torus (20 free points, active-set Newton), 100 steps:
//!   the cost of a curved surface;
//! * `contact`: the resting block of `tests/fixtures/mech/contact.any` with finer plates (the
//!   sole 30 × 30 cells, 961 vertices; the floor 40 × 40, 3,200 triangles), its height found by
//!   force-dependent kinematics at each of 100 steps: the cost of a surface contact.
//!
//! The model is analysed once, outside the measurement: the benchmark measures the run.
//! `cargo bench -p engine --bench mech`.

use std::hint::black_box;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use anyscript_mech::{self as mech, Operation, RunStatus};
use anyscript_model::analysis::{Analysis, AnalysisOptions, analyze};
use anyscript_syntax::source::MemoryFiles;
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};

#[path = "common/chain.rs"]
mod chain;
use chain::chain;
#[path = "common/plate.rs"]
mod plate;
use plate::plate;

const ARM: &str = include_str!("../../../tests/fixtures/mech/arm2d.any");
const WRAP: &str = include_str!("../../../tests/fixtures/mech/wrapping.any");
const CONTACT: &str = include_str!("../../../tests/fixtures/mech/contact.any");

fn analyse(text: &str) -> Analysis {
    let mut files = MemoryFiles::new();
    files.insert("/bench/model.any", text);
    let analysis = analyze(&files, "/bench/model.any", &AnalysisOptions::default());
    assert_eq!(analysis.error_count(), 0, "{:#?}", analysis.diagnostics);
    analysis
}

fn run(analysis: &Analysis, study: &str) -> usize {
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

fn inverse_dynamics(c: &mut Criterion) {
    let arm = analyse(&ARM.replace("nStep = 11;", "nStep = 100;"));
    let mut group = c.benchmark_group("inverse_dynamics_100_steps");
    group.bench_function("arm2d", |b| {
        b.iter(|| black_box(run(&arm, "Main.ArmStudy")))
    });
    let chain30 = analyse(&chain(30, 10, 100));
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(20));
    group.bench_function("chain30_300_muscles", |b| {
        b.iter(|| black_box(run(&chain30, "Main.Study")))
    });
    group.finish();

    let mut growth = c.benchmark_group("inverse_dynamics_25_steps_by_segments");
    growth.sample_size(10);
    for n in [10, 20, 30] {
        let analysis = analyse(&chain(n, 10, 25));
        growth.bench_with_input(BenchmarkId::from_parameter(n), &analysis, |b, analysis| {
            b.iter(|| black_box(run(analysis, "Main.Study")))
        });
    }
    growth.finish();

    let drum = "AnySurfCylinder Drum = { Radius = 0.05; Length = 0.4; };";
    assert!(WRAP.contains(drum));
    let mut wrapping = c.benchmark_group("wrapping_100_steps");
    // The curved surfaces sit at the hinge, where the string wraps over them for the first
    // part of the motion (as the sphere test of `mech_wrapping.rs` checks).
    for (name, surface, centre) in [
        ("cylinder", drum, "sRel = {0, 0, -0.2};"),
        (
            "sphere",
            "AnySurfSphere Drum = { Radius = 0.1; };",
            "sRel = {0, 0, 0};",
        ),
        (
            "ellipsoid",
            "AnySurfEllipsoid Drum = { Radius = {0.08, 0.1, 0.3}; };",
            "sRel = {0, 0, 0};",
        ),
        (
            "torus",
            "AnySurfTorus Drum = { MajorRadius = 0.05; MinorRadius = 0.04; };",
            "sRel = {0, 0, 0};",
        ),
    ] {
        let text = WRAP
            .replace(drum, surface)
            .replace("sRel = {0, 0, -0.2};", centre)
            .replace("nStep = 21;", "nStep = 100;");
        let analysis = analyse(&text);
        wrapping.bench_function(name, |b| b.iter(|| black_box(run(&analysis, "Main.Study"))));
    }
    wrapping.finish();

    let mut files = MemoryFiles::new();
    files.insert(
        "/bench/contact.any",
        &CONTACT.replace("nStep = 3;", "nStep = 100;"),
    );
    files.insert_bytes("/bench/floor.stl", &plate(40, 0.2, true));
    files.insert_bytes("/bench/sole.stl", &plate(30, 0.1, false));
    let contact = analyze(&files, "/bench/contact.any", &AnalysisOptions::default());
    assert_eq!(contact.error_count(), 0, "{:#?}", contact.diagnostics);
    let mut group = c.benchmark_group("contact_fdk_100_steps");
    group.sample_size(10);
    group.bench_function("plates", |b| {
        b.iter(|| black_box(run(&contact, "Main.Study")))
    });
    group.finish();
}

criterion_group!(benches, inverse_dynamics);
criterion_main!(benches);
