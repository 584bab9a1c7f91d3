//! The Mechanical System Information of a study (docs/mechanics.md §3): segments and their degrees of
//! freedom, joints, drivers and other constraints with their counts, the reaction forces with
//! how many are active, and the two verdicts (kinematically determinate or not; statically
//! determinate, indeterminate, or needing muscles). [`ModelInformation`] serialises to the
//! `model_information` object of `docs/contracts.md` §4; [`ModelInformation::text`] renders the AMS 8
//! layout of §3.1; [`ModelInformation::load_warnings`] gives the load-time warnings in
//! AnyBody's words.
//!
//! Counting only: nothing here evaluates positions or forces.

use serde::Serialize;

use super::system::{ConstraintRole, ConstraintType, MechSystem};

/// Constraint counts by type: `(Total:Hard,Soft,ForceDep)`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct TypeCounts {
    /// All constraints.
    pub total: usize,
    /// Solved exactly.
    pub hard: usize,
    /// Least squares.
    pub soft: usize,
    /// Force-dependent.
    pub force_dep: usize,
}

impl TypeCounts {
    fn add(&mut self, kind: ConstraintType) {
        self.total += 1;
        match kind {
            ConstraintType::Hard => self.hard += 1,
            ConstraintType::Soft => self.soft += 1,
            ConstraintType::ForceDep => self.force_dep += 1,
        }
    }

    fn merge(&mut self, other: TypeCounts) {
        self.total += other.total;
        self.hard += other.hard;
        self.soft += other.soft;
        self.force_dep += other.force_dep;
    }

    /// `5` when all are Hard, else `12:10,2,0`.
    fn render(self) -> String {
        if self.hard == self.total {
            self.total.to_string()
        } else {
            format!(
                "{}:{},{},{}",
                self.total, self.hard, self.soft, self.force_dep
            )
        }
    }
}

/// The totals of constraints.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct ConstraintTotals {
    /// Joint constraints.
    pub joints: usize,
    /// Driver constraints.
    pub drivers: usize,
    /// Other kinematic constraints (`AnyKinEq`).
    pub other: usize,
    /// All of them.
    pub total: usize,
}

/// The totals of reaction forces.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct ReactionTotals {
    /// Active reactions (unknowns of the inverse dynamics).
    pub active: usize,
    /// All reaction components, active or not.
    pub total: usize,
}

/// Whether the constraints determine the positions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Kinematics {
    /// As many constraints as degrees of freedom.
    Determinate,
    /// Fewer constraints than degrees of freedom.
    TooFew,
    /// More constraints than degrees of freedom.
    TooMany,
}

/// Whether the reactions alone can carry the loads (docs/mechanics.md §3.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Statics {
    /// Fewer active reactions than degrees of freedom: muscles carry the rest.
    NeedsMuscles,
    /// As many active reactions as degrees of freedom: muscles are not loaded.
    Determinate,
    /// More active reactions than degrees of freedom.
    Indeterminate,
}

/// One constraint object touching a segment: its short name and counts.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct SegmentConstraint {
    /// Short name (`Shoulder`).
    pub name: String,
    /// Its constraints, by type.
    pub constraints: TypeCounts,
}

/// A line of the list of segments.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct SegmentEntry {
    /// Absolute name.
    pub name: String,
    /// Every constraint on the segment, by type.
    pub constraints: TypeCounts,
    /// The constraint objects touching the segment, in list order.
    pub by: Vec<SegmentConstraint>,
}

/// A line of the lists of joints, drivers and other constraints.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct ConstraintEntry {
    /// Absolute name.
    pub name: String,
    /// Class as written.
    pub class: String,
    /// Number of constraint equations.
    pub constraints: usize,
    /// For a joint: its coordinates (6 − constraints).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub coordinates: Option<usize>,
    /// Short names of the segments it depends on.
    pub segments: Vec<String>,
}

/// A line of the list of reaction forces.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct ReactionEntry {
    /// Absolute name of the reaction object.
    pub name: String,
    /// Active components.
    pub active: usize,
    /// All components.
    pub total: usize,
    /// Short names of the segments it acts on.
    pub segments: Vec<String>,
}

/// The Mechanical System Information of a study.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct ModelInformation {
    /// Absolute name of the study.
    pub study: String,
    /// Number of segments.
    pub segments: usize,
    /// Rigid-body degrees of freedom: 6 per segment.
    pub dof: usize,
    /// Constraint totals.
    pub constraints: ConstraintTotals,
    /// Total joint coordinates.
    pub joint_coordinates: usize,
    /// Reaction totals.
    pub reactions: ReactionTotals,
    /// Kinematic verdict.
    pub kinematics: Kinematics,
    /// Static verdict.
    pub statics: Statics,
    /// List of segments.
    pub segment_list: Vec<SegmentEntry>,
    /// List of joints.
    pub joint_list: Vec<ConstraintEntry>,
    /// List of drivers.
    pub driver_list: Vec<ConstraintEntry>,
    /// List of other constraints.
    pub other_list: Vec<ConstraintEntry>,
    /// List of reaction forces.
    pub reaction_list: Vec<ReactionEntry>,
    /// Whether the study solves its kinematics with `KinSolOverDeterminate` (then more
    /// constraints than degrees of freedom are expected, not a warning).
    #[serde(skip)]
    pub over_determinate: bool,
}

impl ModelInformation {
    /// Counts the system.
    pub fn of(system: &MechSystem) -> ModelInformation {
        let short = |segments: Vec<usize>| -> Vec<String> {
            segments
                .into_iter()
                .map(|s| system.segments[s].short.clone())
                .collect()
        };
        let mut totals = ConstraintTotals::default();
        let mut joint_list = Vec::new();
        let mut driver_list = Vec::new();
        let mut other_list = Vec::new();
        let mut joint_coordinates = 0;
        let mut segment_list: Vec<SegmentEntry> = system
            .segments
            .iter()
            .map(|segment| SegmentEntry {
                name: segment.name.clone(),
                constraints: TypeCounts::default(),
                by: Vec::new(),
            })
            .collect();
        // The segment list names joints first, then drivers, then the others (§3.1).
        let ordered = [
            ConstraintRole::Joint,
            ConstraintRole::Driver,
            ConstraintRole::Other,
        ];
        for role in ordered {
            for constraint in system.constraints.iter().filter(|c| c.role == role) {
                let count = constraint.count();
                let segments = constraint.segments(&system.frames);
                let mut counts = TypeCounts::default();
                for &kind in &constraint.types {
                    counts.add(kind);
                }
                for &segment in &segments {
                    segment_list[segment].constraints.merge(counts);
                    segment_list[segment].by.push(SegmentConstraint {
                        name: constraint.short.clone(),
                        constraints: counts,
                    });
                }
                let coordinates = constraint.joint.map(|joint| joint.kind.coordinates());
                let entry = ConstraintEntry {
                    name: constraint.name.clone(),
                    class: constraint.class.clone(),
                    constraints: count,
                    coordinates,
                    segments: short(segments),
                };
                match role {
                    ConstraintRole::Joint => {
                        totals.joints += count;
                        joint_coordinates += coordinates.unwrap_or(0);
                        joint_list.push(entry);
                    }
                    ConstraintRole::Driver => {
                        totals.drivers += count;
                        driver_list.push(entry);
                    }
                    ConstraintRole::Other => {
                        totals.other += count;
                        other_list.push(entry);
                    }
                }
            }
        }
        totals.total = totals.joints + totals.drivers + totals.other;
        let mut reaction_list = Vec::new();
        for role in ordered {
            for constraint in system.constraints.iter().filter(|c| c.role == role) {
                reaction_list.push(ReactionEntry {
                    name: constraint.reaction_name.clone(),
                    active: constraint.reactions.iter().filter(|&&on| on).count(),
                    total: constraint.reactions.len(),
                    segments: short(constraint.segments(&system.frames)),
                });
            }
        }
        for force in &system.reaction_forces {
            reaction_list.push(ReactionEntry {
                name: force.name.clone(),
                active: force.active.iter().filter(|&&on| on).count(),
                total: force.active.len(),
                segments: short(force.measure.segments(&system.frames)),
            });
        }
        let reactions = ReactionTotals {
            active: reaction_list.iter().map(|r| r.active).sum(),
            total: reaction_list.iter().map(|r| r.total).sum(),
        };
        let dof = system.dof();
        let kinematics = match totals.total.cmp(&dof) {
            std::cmp::Ordering::Less => Kinematics::TooFew,
            std::cmp::Ordering::Equal => Kinematics::Determinate,
            std::cmp::Ordering::Greater => Kinematics::TooMany,
        };
        // One-sided reactions (`Type = NonNegative`) cannot carry every load, so only the free
        // ones decide whether the reactions alone balance the model (**I**: AnyBody's rule
        // for them is not documented; they are listed and counted as reactions above).
        let one_sided: usize = system
            .reaction_forces
            .iter()
            .map(|force| {
                force
                    .active
                    .iter()
                    .zip(&force.one_sided)
                    .filter(|(on, sense)| **on && sense.is_some())
                    .count()
            })
            .sum();
        let statics = match (reactions.active - one_sided).cmp(&dof) {
            std::cmp::Ordering::Less => Statics::NeedsMuscles,
            std::cmp::Ordering::Equal => Statics::Determinate,
            std::cmp::Ordering::Greater => Statics::Indeterminate,
        };
        ModelInformation {
            study: system.study_name.clone(),
            segments: system.segments.len(),
            dof,
            constraints: totals,
            joint_coordinates,
            reactions,
            kinematics,
            statics,
            segment_list,
            joint_list,
            driver_list,
            other_list,
            reaction_list,
            over_determinate: system.settings.over_determinate,
        }
    }

    /// The load-time warnings, in AnyBody's words (docs/mechanics.md §3.4).
    ///
    /// Too few constraints and more reactions than degrees of freedom are AnyBody's texts
    /// (**T**). Too many constraints has no recorded load-time text; the warning given for it
    /// is this engine's, worded like the other (**I**).
    pub fn load_warnings(&self) -> Vec<String> {
        let mut out = Vec::new();
        let study = &self.study;
        match self.kinematics {
            Kinematics::TooFew => out.push(format!(
                "Model Warning: Study '{study}' contains too few kinematic constraints to be kinematically determinate."
            )),
            Kinematics::TooMany if self.over_determinate => {}
            Kinematics::TooMany => out.push(format!(
                "Model Warning: Study '{study}' contains too many kinematic constraints to be kinematically determinate."
            )),
            Kinematics::Determinate => {}
        }
        if self.statics == Statics::Indeterminate {
            out.push(format!(
                "Model Warning: Study '{study}' contains more reaction forces than rigid-body degrees of freedom of the segments. The model may be statically indeterminate. There are {} reactions and only {} rigid body degrees of freedom.",
                self.reactions.active, self.dof
            ));
        }
        out
    }

    /// The AMS 8 text of the Object Description (docs/mechanics.md §3.1), from `0) Contents:` on.
    pub fn text(&self) -> String {
        const RULE: &str = "--------------------------------";
        let mut out = String::new();
        let mut line = |text: &str| {
            out.push_str(text);
            out.push('\n');
        };
        line("0) Contents:");
        line("1) List of segments");
        line("2) List of joints and kinematic constraints");
        line("3) List of reaction forces");
        line(RULE);
        line("1) List of segments:");
        for (i, segment) in self.segment_list.iter().enumerate() {
            let mut text = format!(
                "{i}: {}  Constraints({}):",
                segment.name,
                segment.constraints.render()
            );
            for by in &segment.by {
                text.push_str(&format!(" {}({})", by.name, by.constraints.render()));
            }
            line(&text);
        }
        line("");
        line(
            "Number of constraints are given in parentheses as (Total) or by type as (Total:Hard,Soft,ForceDep).",
        );
        line(&format!("Total number of rigid-body d.o.f.: {}", self.dof));
        line(RULE);
        line("2) List of joints and kinematic constraints:");
        let list = |line: &mut dyn FnMut(&str), title: &str, entries: &[ConstraintEntry]| {
            line(title);
            if entries.is_empty() {
                line("- none!");
            }
            for (i, entry) in entries.iter().enumerate() {
                let coordinates = entry
                    .coordinates
                    .map(|c| format!(", {c}coords."))
                    .unwrap_or_default();
                line(&format!(
                    "{i}: {} ({}constr.{coordinates})  Segments({}): {}",
                    entry.name,
                    entry.constraints,
                    entry.segments.len(),
                    entry.segments.join(" ")
                ));
            }
        };
        list(&mut line, "Joints:", &self.joint_list);
        line(&format!(
            "Total number of joint coordinates: {}",
            self.joint_coordinates
        ));
        line("");
        list(&mut line, "Drivers:", &self.driver_list);
        line("");
        list(&mut line, "Other:", &self.other_list);
        line("");
        line("Total number of constraints:");
        line(&format!("Joints:  {}", self.constraints.joints));
        line(&format!("Drivers: {}", self.constraints.drivers));
        line(&format!("Other:   {}", self.constraints.other));
        line(&format!("Total:   {}", self.constraints.total));
        line(RULE);
        line("3) List of reaction forces:");
        for (i, entry) in self.reaction_list.iter().enumerate() {
            line(&format!(
                "{i}: {} ({} active of {} reactions)  Segments({}): {}",
                entry.name,
                entry.active,
                entry.total,
                entry.segments.len(),
                entry.segments.join(" ")
            ));
        }
        line("");
        line(&format!(
            "Total number of active reaction and driver forces: {}",
            self.reactions.active
        ));
        out
    }

    /// The short form for a code lens: `12 DOF · 12 constraints (joints 10, drivers 2, other 0) · 10 reactions`.
    pub fn summary(&self) -> String {
        format!(
            "{} DOF · {} constraints (joints {}, drivers {}, other {}) · {} reactions",
            self.dof,
            self.constraints.total,
            self.constraints.joints,
            self.constraints.drivers,
            self.constraints.other,
            self.reactions.active
        )
    }
}
