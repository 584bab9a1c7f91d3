//! A cancelled run stops inside a long time step, not at its end: the flag is checked before
//! each Newton iteration of the kinematics (a full body's first step takes seconds from its
//! load-time positions). The model is the generated chain with many segments and no muscles,
//! one time point: one step whose Newton iterations are nearly all of the run.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyscript_mech::{self as mech, Operation, RunStatus};

use crate::common;
use crate::mech_chain::chain;

/// Segments of the chain: enough for one step to take a good part of a second.
const SEGMENTS: usize = 90;

#[test]
fn a_cancel_during_a_long_step_stops_it_within_an_iteration() {
    let analysis = common::loaded("chain.any", &chain::chain(SEGMENTS, 0, 1));
    let study = mech::find_object(
        &analysis.model,
        anyscript_model::catalog::catalog(),
        "Main.Study",
    )
    .expect("the study");
    // What comes before the step: the system's collection (the run does it once more).
    let started = Instant::now();
    mech::study_information(&analysis, study).expect("a mechanical system");
    let before_step = started.elapsed();
    let started = Instant::now();
    let whole = common::run_analysis(&analysis, "Main.Study", Operation::InitialConditions);
    let whole_time = started.elapsed();
    assert_eq!(whole.status, RunStatus::Ok, "{:#?}", whole.messages);
    assert_eq!(whole.steps, 1);
    let step_time = whole_time.saturating_sub(before_step);
    assert!(
        step_time > 4 * before_step,
        "the step ({step_time:?}) must be most of the run ({before_step:?} before it)"
    );

    // Cancelled a quarter into the step.
    let cancel = AtomicBool::new(false);
    let cancel_at = before_step + step_time / 4;
    let (result, stopped_after) = std::thread::scope(|scope| {
        let setter = scope.spawn(|| {
            std::thread::sleep(cancel_at);
            cancel.store(true, Ordering::Relaxed);
            Instant::now()
        });
        let result = mech::run(
            &analysis,
            "Main.Study",
            Operation::InitialConditions,
            &cancel,
            &mut |_, _| {},
        );
        let ended = Instant::now();
        let set = setter.join().expect("the setter");
        (result, ended.saturating_duration_since(set))
    });
    assert_eq!(
        result.status,
        RunStatus::Cancelled,
        "{:#?}",
        result.messages
    );
    assert_eq!(result.steps, 0);
    assert!(
        result
            .messages
            .iter()
            .all(|m| m.severity != anyscript_syntax::diagnostics::Severity::Error),
        "a cancel is no failure: {:#?}",
        result.messages
    );
    // Well before the step's end (three quarters of it were left when the flag was set): within
    // an iteration or two (one LU factorisation of 540 coordinates each).
    assert!(
        stopped_after < step_time / 2,
        "stopped {stopped_after:?} after the cancel, in a step of {step_time:?}"
    );
}
