//! One inverse-dynamics time step: equilibrium, recruitment and the reactions.

use nalgebra::DVector;

use crate::outputs::Output;
use crate::runner::Runner;
use crate::state::State;
use crate::system::Quantity;
use crate::timing::{self, Phase};
use crate::{dynamics, linalg, recruit, system};
use anyscript_syntax::diagnostics::Severity;

impl Runner<'_, '_> {
    pub(super) fn dynamics_step(&mut self, state: &State, i: usize, t: f64) -> bool {
        let system = self.system;
        let Some(equations) = timing::timed(Phase::Assembly, || {
            // What the loads read of the state (a spring's `lin.Pos`).
            if !self.fill_outputs(state, i, t) {
                return None;
            }
            let mut value = |q: &Quantity, t: f64| self.quantity(q, t);
            Some(dynamics::equations(system, state, t, &mut value))
        }) else {
            return false;
        };
        let mut equations = match equations {
            Ok(equations) => equations,
            Err(text) => {
                self.error(None, text, Some((i, t)));
                return false;
            }
        };
        // The equations of a full body take a while (its muscles' paths), and so does its
        // recruitment: a cancelled run stops between the two.
        if self.cancelled() {
            return false;
        }
        let recruits = dynamics::recruits_anything(&equations, self.recruits);
        let recruitment = timing::timed(Phase::Recruitment, || {
            self.recruitment(&mut equations, recruits, i, t)
        });
        let Some((reactions, activities)) = recruitment else {
            return false;
        };
        timing::timed(Phase::DynamicOutputs, || {
            self.record_forces(&equations, &reactions, &activities);
            self.record_force_measures(state, &equations, &reactions, &activities);
            self.record_applied(&equations);
        });
        true
    }

    /// The reactions and the muscles' activities of one step's equations; `None` (with the
    /// error said) when there are none.
    fn recruitment(
        &mut self,
        equations: &mut dynamics::Equations,
        recruits: bool,
        i: usize,
        t: f64,
    ) -> Option<(DVector<f64>, DVector<f64>)> {
        let system = self.system;
        let neq = equations.rhs.len();
        let nr = equations.reactions.ncols();
        // In an AnyMechStudy the muscles are known forces (none here: their passive parts are
        // not modelled), so only the reactions are unknown (the one-sided ones recruited).
        let nm = if self.recruits {
            equations.muscles.ncols()
        } else {
            0
        } + equations.one_sided.ncols();
        let scale = equations.rhs.amax().max(1.0);
        let solution = if !recruits || nr >= neq {
            if nr + nm < neq || !recruits && nr < neq {
                self.error(
                    Some("OBJ1"),
                    "No solution found: There are fewer unknown forces (muscles and reactions) than dynamic equations.".to_owned(),
                    Some((i, t)),
                );
                return None;
            }
            let (reactions, residual) =
                linalg::solve_reactions(&equations.reactions, &equations.rhs);
            if residual > 1e-8 * scale {
                self.error(
                    None,
                    format!("No solution found: the reactions cannot balance the loads (residual {residual:e})."),
                    Some((i, t)),
                );
                return None;
            }
            // The reactions carry every load: the one-sided ones at zero.
            let reactions = equations.absorb_one_sided(&reactions, &[]);
            (reactions, DVector::zeros(equations.muscles.ncols()))
        } else {
            let settings = &system.settings;
            let mut solved = dynamics::recruit_equations(
                equations,
                self.recruits,
                settings.criterion,
                settings.upper_bound,
                self.warm.as_ref(),
            );
            if self.cancelled() {
                return None;
            }
            if matches!(solved, Err(recruit::RecruitError::Infeasible)) && settings.upper_bound {
                // Too weak: AnyBody warns and recruits by min/max without bounds for the step
                // (docs/mechanics.md §5).
                let unbounded = dynamics::recruit_equations(
                    equations,
                    self.recruits,
                    system::Criterion::MinMax,
                    false,
                    None,
                );
                if unbounded.is_ok() {
                    self.message(
                        Severity::Warning,
                        Some("OBJ.MCH.MUS3"),
                        true,
                        "Overloaded muscle configuration.".to_owned(),
                        Some((i, t)),
                    );
                }
                solved = unbounded;
            }
            match solved {
                Ok(recruited) => {
                    self.warm = recruited.multipliers;
                    let reactions =
                        equations.absorb_one_sided(&recruited.reactions, &recruited.one_sided);
                    (reactions, recruited.activities)
                }
                Err(recruit::RecruitError::Infeasible)
                    if !self.recruits || equations.muscles.ncols() == 0 =>
                {
                    self.error(
                        None,
                        "No solution found: the reactions cannot balance the loads, as the one-sided ones (NonNegative, NonPositive) may only act one way."
                            .to_owned(),
                        Some((i, t)),
                    );
                    return None;
                }
                Err(recruit::RecruitError::Infeasible) => {
                    // AnyBody's message names no object; a notice before it says where.
                    if let Some(diagnosis) = self.unbalanced_loads(equations) {
                        self.message(Severity::Info, None, true, diagnosis, Some((i, t)));
                    }
                    self.error(
                        Some("OBJ.MCH.MUS4"),
                        "Muscle recruitment solver: infeasible problem with upper bounds"
                            .to_owned(),
                        Some((i, t)),
                    );
                    return None;
                }
                Err(recruit::RecruitError::Failed(status)) => {
                    self.error(
                        None,
                        format!("Muscle recruitment solver failed ({status})."),
                        Some((i, t)),
                    );
                    return None;
                }
            }
        };
        Some(solution)
    }

    /// The segments whose loads no muscle or reaction can balance, for the message of an
    /// infeasible recruitment: the largest parts of the least change of the loads that would
    /// make the step solvable (docs/mechanics.md §5), or `None` when none stands out.
    fn unbalanced_loads(&self, equations: &dynamics::Equations) -> Option<String> {
        let residual = dynamics::unbalanced(equations, self.recruits, false)?;
        let segments = &self.system.segments;
        let mut loads: Vec<(f64, f64, &str)> = (0..segments.len().min(residual.len() / 6))
            .map(|s| {
                let force = residual.fixed_rows::<3>(6 * s).norm();
                let moment = residual.fixed_rows::<3>(6 * s + 3).norm();
                (force, moment, segments[s].name.as_str())
            })
            .collect();
        let size = |load: &(f64, f64, &str)| load.0.max(load.1);
        let largest = loads.iter().map(size).fold(0.0, f64::max);
        if largest <= 0.0 {
            return None;
        }
        loads.retain(|load| size(load) >= 0.1 * largest);
        loads.sort_by(|a, b| size(b).total_cmp(&size(a)));
        let listed: Vec<String> = loads
            .iter()
            .take(6)
            .map(|(force, moment, name)| {
                format!("{name} (force {force:.3e} N, moment {moment:.3e} Nm)")
            })
            .collect();
        let more = loads.len().saturating_sub(listed.len());
        let more = if more > 0 {
            format!(" and {more} more")
        } else {
            String::new()
        };
        Some(format!(
            "No muscle, actuator or reaction can balance the loads on {}{more}: a degree of freedom without an actuator in the direction the loads need.",
            listed.join(", ")
        ))
    }

    /// The applied forces' outputs and the ligaments' forces of the step's equations.
    fn record_applied(&mut self, equations: &dynamics::Equations) {
        // The applied forces (docs/mechanics.md §1.6: AnyForce3D's RefFrameOutput.F; I: the moment
        // as RefFrameOutput.M, and an AnyForce's Fout).
        for (force, applied) in self.system.forces.iter().zip(&equations.applied) {
            match applied {
                dynamics::Applied::Wrench(f, m) => {
                    self.record(&force.name, Output::RefFrameF, f);
                    self.record(&force.name, Output::RefFrameM, m);
                }
                dynamics::Applied::Generalized(values) => {
                    self.record(&force.name, Output::Fout, values);
                }
                // Choice (U), docs/mechanics.md names no outputs: the force on the slave
                // (global), where it acts, and the penetration volume.
                dynamics::Applied::Contact(touch) => {
                    self.record(&force.name, Output::Fout, &touch.force);
                    self.record(&force.name, Output::CenterOfPressure, &touch.point);
                    self.record(&force.name, Output::PenetrationVolume, touch.volume);
                }
            }
        }
        // A ligament's Fin is the force on its length measure: negative, it resists
        // stretching (docs/mechanics.md §4.3); Fout is the same for a passive element (**I**).
        for (ligament, &tension) in self.system.ligaments.iter().zip(&equations.ligaments) {
            self.record(&ligament.name, Output::Fin, 0.0 - tension);
            self.record(&ligament.name, Output::Fout, 0.0 - tension);
        }
    }
}
