//! The parts of a step that run on every core (the constraints' rows, the muscles' paths and
//! wrapping sides, the kinematic outputs) give the results of a pool of one thread, where
//! they run one after the other: the same series to the last bit, the same messages.

use anyscript_mech::{Operation, RunResult};

use crate::common;

const WRAP: &str = include_str!("../../../../tests/fixtures/mech/wrapping.any");
const ARM: &str = include_str!("../../../../tests/fixtures/mech/arm2d.any");

/// `operation` of `study` of `text`, run in a pool of `threads` threads.
fn run_in_pool(
    threads: usize,
    file: &str,
    text: &str,
    study: &str,
    operation: Operation,
) -> RunResult {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a thread pool");
    pool.install(|| common::run_study(file, text, study, operation))
}

#[test]
fn a_pool_of_two_gives_the_results_of_one_thread() {
    for (file, text, study) in [
        ("wrapping.any", WRAP, "Main.Study"),
        ("arm2d.any", ARM, "Main.ArmStudy"),
    ] {
        let one = run_in_pool(1, file, text, study, Operation::InverseDynamics);
        let two = run_in_pool(2, file, text, study, Operation::InverseDynamics);
        assert!(one.steps > 0, "{file}: {:?}", one.messages);
        assert_eq!(one.steps, two.steps, "{file}");
        assert_eq!(common::rendered(&one), common::rendered(&two), "{file}");
        assert!(one.series == two.series, "{file}: the series differ");
    }
}
