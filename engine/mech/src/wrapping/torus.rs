//! A string over a torus ([`crate::torus`] finds it), warm-started from the last step.

use super::{Wrap, over_curved};
use crate::diff::Vec3;
use crate::state::State;
use crate::system::{MechSystem, WrapSurface};
use crate::torus::{Torus, string_over_torus};

/// The string over a torus ([`crate::torus`]), warm-started from the last step's string.
pub(super) fn over_torus(
    system: &MechSystem,
    state: &State,
    a: &Vec3,
    b: &Vec3,
    surface: &WrapSurface,
    major: f64,
    minor: f64,
) -> Wrap {
    let torus = Torus { major, minor };
    over_curved(system, state, a, b, surface, |p, q, warm| {
        string_over_torus(p, q, &torus, surface.hint, warm, surface.mesh)
    })
}
