//! Forces declared inside a joint are part of the system: `tests/fixtures/mech/joint_reaction_force.any`
//! hangs a bar on a spherical joint whose own reactions are off and carries them by an
//! `AnyReacForce` declared in the joint (AMMR's `ProximalRadioUlnarJoint`); a driver with
//! reactions holds the bar's orientation against the moment of its weight.

use crate::common;

use anyscript_mech::{Operation, RunStatus};

const BAR: &str = include_str!("../../../../tests/fixtures/mech/joint_reaction_force.any");

#[test]
fn a_reaction_force_declared_in_a_joint_carries_the_weight() {
    let result = common::run("joint_reaction_force.any", BAR, Operation::InverseDynamics);
    assert_eq!(result.status, RunStatus::Ok, "{:#?}", result.messages);
    let weight = 2.0 * 9.81;
    for step in 0..2 {
        let pin = common::vector(&result, "Main.Model.Pin.ReacForce.Fout", step);
        common::within(pin[0], 0.0, 1e-9, "pin force x");
        common::close(pin[1], weight, 1e-9, "pin force y");
        common::within(pin[2], 0.0, 1e-9, "pin force z");
        let hold = common::vector(&result, "Main.Model.Hold.Reaction.Fout", step);
        common::close(hold[0], weight * 0.3, 1e-9, "driver moment about z");
        let own = common::vector(&result, "Main.Model.Pin.Constraints.Reaction.Fout", step);
        assert!(
            own.iter().all(|x| *x == 0.0),
            "switched-off reactions: {own:?}"
        );
    }
}
