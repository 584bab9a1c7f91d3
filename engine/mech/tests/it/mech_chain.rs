//! The generated chain of the mechanics benchmark (`benches/common/chain.rs`): a planar chain
//! of segments on driven revolute joints with via-point muscles across every joint. It must
//! run, and its recruitment must not depend on the warm start: the forces of a run are those of
//! the same model solved step by step from scratch (one time point per run).

use anyscript_mech::{Operation, RunResult};

use crate::common;

#[path = "../../benches/common/chain.rs"]
pub(crate) mod chain;

fn run(text: &str) -> RunResult {
    common::run("chain.any", text, Operation::InverseDynamics)
}

#[test]
fn the_chain_runs_and_warm_starts_change_nothing() {
    let n = 6;
    let steps = 11;
    let result = run(&chain::chain(n, 10, steps));
    assert_eq!(result.steps, steps);
    let info = result.model_information.as_ref().expect("information");
    assert_eq!((info.dof, info.constraints.total), (6 * n, 6 * n));
    // The last step alone: tStart = tEnd = 1, one time point, a cold solve.
    let alone = chain::chain(n, 10, 1).replace("nStep = 1;", "nStep = 1; tStart = 1;");
    let cold = run(&alone);
    let mut checked = 0;
    for (name, series) in &result.series {
        if !name.ends_with(".Fm") {
            continue;
        }
        let warm = series[steps - 1].as_f64().expect("number");
        let single = cold.series[name][0].as_f64().expect("number");
        assert!(
            (warm - single).abs() <= 1e-7 * (1.0 + single.abs()),
            "{name}: {warm} vs {single}"
        );
        checked += 1;
    }
    assert_eq!(checked, 10 * n);
}
