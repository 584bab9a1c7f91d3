//! The mechanics of a study: its mechanical system, the Mechanical System Information, and the
//! operations `InitialConditions`, `Kinematics` and `InverseDynamics` (semantics §1–§5).
//!
//! # API
//!
//! ```text
//! engine::mech::run(&analysis, "Main.ArmStudy", Operation::InverseDynamics, &cancel, &mut progress)
//!     -> RunResult { status, steps, elapsed_ms, model_information, messages, series }
//! ```
//!
//! * [`run`] runs one operation of a study of an analysed model. `cancel` is polled before each
//!   time step (a cancelled run returns [`RunStatus::Cancelled`] with the steps done so far);
//!   `progress(done, total)` is called after each step. The caller decides whether to run at
//!   all when the analysis has errors (`lsp-check --run` runs only after a clean load).
//! * [`RunResult`] serialises to the `run` object of `DESIGN.md` (`operation`, `status`,
//!   `steps`, `elapsed_ms`, `model_information`, `messages`); `series` is kept out of it and is
//!   what `--output` writes: `"t"` and one entry per output, keyed by absolute name and member
//!   (`Main.ArmModel.Muscles.BicepsLong.Fm`, `Main.ArmModel.Segs.ForeArm.r`,
//!   `Main.ArmStudy.MaxMuscleActivity`), one JSON value per time step (a number, or nested
//!   arrays for vectors and matrices).
//! * [`split_operation`] turns `Main.ArmStudy.InverseDynamics` into the study path and an
//!   [`Operation`]; [`Operation::from_name`] accepts the v3 names too (`KinematicAnalysis`,
//!   `InverseDynamicAnalysis`, `SetInitialConditions`).
//! * [`model_information`] gives the Mechanical System Information of one study without
//!   running it, and [`load_diagnostics`] the load-time warnings of every study of a model
//!   (too few kinematic constraints, more reactions than degrees of freedom) as diagnostics
//!   at the study's name, for [`anyscript_model::check`] to add.
//!
//! * [`run_calibrated`] runs with the values of earlier calibration runs
//!   (`LigamentLengthAdjustment` of an `AnyBodyCalibrationStudy` sets each ligament's `L0`,
//!   `TendonLengthAdjustment` each two- or three-element muscle model's `Lt0`, and returns
//!   them in [`RunResult::calibration`]).
//! * [`run_diagnostics`] turns a run's messages into diagnostics at the objects they name,
//!   for an editor.
//! * The same entry points run a design study's operation (`Main.OptStudy.Optimization`,
//!   `Main.ParamStudy.ParameterStudy`): `steps` counts the designs analysed,
//!   `series` has one element per design (`t` counts them), `model_information` is absent.
//!
//! Outputs per step: every segment's `r`, `rDot`, `rDDot`, `Axes`, `omega`, `omegaDot`, `Ekin`,
//! `Epot` (and the study's `Ekin`, `Epot`, `Emech`); every
//! node's `r`; each joint's and driver's `Pos` (angles continuous in time, not wrapped) and
//! `Vel`; muscles' `Lmt` and `LmtDot`; ligaments' `Pos` and `Vel`; after inverse dynamics,
//! each applied force's `RefFrameOutput.F` and `.M` (an `AnyForce`'s `Fout`), each ligament's
//! `Fin` and `Fout`, `Fm`, `Ft`, `Activity`, `Strength`, `Pmt` and `Pmet` of
//! each muscle (and the study's `Pmet`),
//! a three-element muscle's `Fp`, `Lm`, `Lt`, `CorrectedActivity`, `Ft0`, `PennationAngle`,
//! elastic energies and powers ([`hill`]),
//! each `AnyForceMomentMeasure`'s `F` and `M`,
//! each `AnyOutputFun`'s `Val` (the series is the function's name), each of the study's own
//! variables that depend on the state or the time, the `Fout` of each
//! reaction object
//! (`<joint>.Constraints.Reaction.Fout`, `<driver>.Reaction.Fout`, inactive components 0) and
//! the study's `MaxMuscleActivity` (and `MaxRecruitedActuatorActivity` when the study has
//! recruited actuators).
//!
//! Messages carry AnyBody's texts where the reference records them (semantics §3.4), rendered
//! as `SEVERITY(CODE): <file>(<line>): <Study>.<Operation>: <text>` with the line of the
//! study's declaration.
//!
//! The mechanics does no IO and never runs anything outside the engine.
//!
//! # Layers
//!
//! Each module uses only modules above it in this list (a unit test reads the sources and
//! fails on a cycle):
//!
//! 1. leaves: `diff` (dual numbers), `interp`, `hill`, `torus`, `linalg` (the reactions' QR
//!    and least squares), `optimize`, `contact` (surface geometry and its force at given poses);
//! 2. `system`: the mechanical system's types and their collection from the model;
//! 3. `state`: the kinematic state of a system; `expr`: expressions over it;
//! 4. `kin`: constraints, measures and the kinematic solvers;
//! 5. `recruit`: muscle recruitment; `dynamics`: the equations of motion and their solution;
//! 6. `info`, `design`, `output_file` and the crate root: the public API and the time loop.

pub mod contact;
mod design;
mod diff;
mod dynamics;
mod expr;
pub mod hill;
pub mod info;
mod interp;
pub mod kin;
#[cfg(test)]
mod layers;
mod linalg;
mod optimize;
pub mod output_file;
mod recruit;
mod state;
pub mod system;
mod torus;

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use serde::Serialize;
use serde_json::{Value as Json, json};

use anyscript_model::analysis::Analysis;
use anyscript_model::catalog::{Catalog, catalog};
use anyscript_model::eval::{Evaluator, Value};
use anyscript_model::model::{Model, ObjectId};
use anyscript_syntax::diagnostics::{Diagnostic, Severity};
use anyscript_syntax::source::FileId;

pub use info::{Kinematics, ModelInformation, Statics};
use kin::{KinError, State};
use system::{MechSystem, Quantity};

/// An operation of a study.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Operation {
    /// Count the system (the Object Description's Mechanical System Information).
    ModelInformation,
    /// Assemble the model at the start time.
    InitialConditions,
    /// Positions, velocities and accelerations at every time step.
    Kinematics,
    /// Kinematics, then equilibrium with muscle recruitment at every time step.
    InverseDynamics,
    /// Calibration study: each ligament's slack length `L0` set to its length in the
    /// calibration posture (the mean over the study's steps).
    LigamentLengthAdjustment,
    /// Calibration study: each muscle's tendon length `Lt0` set so that its fibre has the
    /// optimal length `Lf0` in the calibration posture (mean origin–insertion length over the
    /// study's steps).
    TendonLengthAdjustment,
    /// Parameter study (`AnyParamStudy`): the study's analysis at every point of the grid of
    /// its design variables, and the design measures of each.
    ParameterStudy,
    /// Optimisation study (`AnyOptStudy`): the design variables that minimise the objective
    /// measure under the constraint measures.
    Optimization,
    /// Kinematic parameter identification (`AnyOptKinStudy`): the design variables (joint
    /// and marker positions) that make the soft constraints of its kinematic analysis, the
    /// markers, fit best over the whole motion.
    ParameterOptimization,
}

impl Operation {
    /// Every operation, in the order a user lists them.
    pub const ALL: [Operation; 9] = [
        Operation::ModelInformation,
        Operation::InitialConditions,
        Operation::Kinematics,
        Operation::InverseDynamics,
        Operation::TendonLengthAdjustment,
        Operation::LigamentLengthAdjustment,
        Operation::ParameterStudy,
        Operation::Optimization,
        Operation::ParameterOptimization,
    ];

    /// The current names of [`Operation::ALL`], for a message: `ModelInformation, ...`.
    pub fn names() -> String {
        Operation::ALL.map(Operation::name).join(", ")
    }

    /// The operation named `name` (current or v3 name).
    pub fn from_name(name: &str) -> Option<Operation> {
        match name {
            "ModelInformation" => Some(Operation::ModelInformation),
            "InitialConditions" | "SetInitialConditions" => Some(Operation::InitialConditions),
            "Kinematics" | "KinematicAnalysis" => Some(Operation::Kinematics),
            "InverseDynamics" | "InverseDynamicAnalysis" => Some(Operation::InverseDynamics),
            "LigamentLengthAdjustment" => Some(Operation::LigamentLengthAdjustment),
            "TendonLengthAdjustment" => Some(Operation::TendonLengthAdjustment),
            "ParameterStudy" => Some(Operation::ParameterStudy),
            "Optimization" => Some(Operation::Optimization),
            "ParameterOptimization" => Some(Operation::ParameterOptimization),
            _ => None,
        }
    }

    /// The current name.
    pub fn name(self) -> &'static str {
        match self {
            Operation::ModelInformation => "ModelInformation",
            Operation::InitialConditions => "InitialConditions",
            Operation::Kinematics => "Kinematics",
            Operation::InverseDynamics => "InverseDynamics",
            Operation::LigamentLengthAdjustment => "LigamentLengthAdjustment",
            Operation::TendonLengthAdjustment => "TendonLengthAdjustment",
            Operation::ParameterStudy => "ParameterStudy",
            Operation::Optimization => "Optimization",
            Operation::ParameterOptimization => "ParameterOptimization",
        }
    }

    /// Whether the operation only moves the model (`InitialConditions`, `Kinematics`): it runs
    /// without the loads it cannot apply, which every other operation needs.
    pub fn is_kinematic(self) -> bool {
        matches!(self, Operation::InitialConditions | Operation::Kinematics)
    }

    /// Whether this is an operation of calibration studies only.
    pub fn is_calibration(self) -> bool {
        matches!(
            self,
            Operation::LigamentLengthAdjustment | Operation::TendonLengthAdjustment
        )
    }

    /// Whether this is an operation of design studies (`AnyParamStudy`, `AnyOptStudy`,
    /// `AnyOptKinStudy`).
    pub fn is_design(self) -> bool {
        matches!(
            self,
            Operation::ParameterStudy | Operation::Optimization | Operation::ParameterOptimization
        )
    }
}

/// Splits `Main.ArmStudy.InverseDynamics` into `("Main.ArmStudy", InverseDynamics)`.
pub fn split_operation(path: &str) -> Option<(&str, Operation)> {
    let (study, operation) = path.rsplit_once('.')?;
    Some((study, Operation::from_name(operation)?))
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum RunStatus {
    /// Every step done.
    Ok,
    /// Stopped by an error.
    Failed,
    /// Stopped by the caller.
    Cancelled,
}

/// How serious a message is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum MessageSeverity {
    /// The operation failed.
    Error,
    /// Suspicious, the run goes on.
    Warning,
    /// Information.
    Notice,
}

impl MessageSeverity {
    /// The word AnyBody's message lines start with: `ERROR`, `WARNING`, `NOTICE`.
    pub fn label(self) -> &'static str {
        match self {
            MessageSeverity::Error => "ERROR",
            MessageSeverity::Warning => "WARNING",
            MessageSeverity::Notice => "NOTICE",
        }
    }
}

/// A message of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Message {
    /// Severity.
    pub severity: MessageSeverity,
    /// AnyBody's code (`OBJ.MCH.MUS1`) where the reference records one.
    pub code: Option<String>,
    /// The text.
    pub text: String,
    /// The time step (0-based) it concerns.
    pub step: Option<usize>,
    /// The time it concerns.
    pub t: Option<f64>,
    /// The object the message is about (absolute name), when it is about one rather than the
    /// study; its line is the one `rendered` names.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub object: Option<String>,
    /// The whole line as AnyBody prints it.
    pub rendered: String,
    /// Where it points in the analysed files: the declaration of its object, or of the study
    /// (the place `rendered` names).
    #[serde(skip)]
    pub place: Option<(FileId, std::ops::Range<usize>)>,
}

/// The outcome of [`run`].
#[derive(Debug, Clone, Serialize)]
pub struct RunResult {
    /// `Main.ArmStudy.InverseDynamics`.
    pub operation: String,
    /// How it ended.
    pub status: RunStatus,
    /// Time steps done.
    pub steps: usize,
    /// Wall time.
    pub elapsed_ms: f64,
    /// The study's Mechanical System Information (absent when the study was not found).
    pub model_information: Option<ModelInformation>,
    /// Warnings, notices and errors, in order.
    pub messages: Vec<Message>,
    /// Output series: `"t"` and one per output, one value per step.
    #[serde(skip)]
    pub series: BTreeMap<String, Vec<Json>>,
    /// What a calibration operation set (`Main.LigModel.LigModel.L0` → value), for the runs
    /// that follow ([`run_calibrated`]); empty for the other operations.
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub calibration: Calibration,
    /// With the over-determinate solver: per time step, the errors of the soft constraints
    /// the solver left (what `AnyOptKinStudy` minimises); empty otherwise.
    #[serde(skip)]
    pub soft_residuals: Vec<Vec<f64>>,
}

/// Calibrated values by absolute member name (`Main.Model.LigModel.L0`,
/// `Main.Model.Muscle.Model.Lt0`): they override the model's values in later runs, as
/// AnyBody keeps calibrated values in memory until the model is reloaded (semantics §2.7).
pub type Calibration = BTreeMap<String, f64>;

impl RunResult {
    /// The series `name`, as numbers (for scalar series).
    pub fn numbers(&self, name: &str) -> Option<Vec<f64>> {
        self.series
            .get(name)?
            .iter()
            .map(serde_json::Value::as_f64)
            .collect()
    }
}

/// Finds an object by its absolute name (`Main.ArmStudy`), following references.
pub fn find_object(model: &Model, catalog: &Catalog, path: &str) -> Option<ObjectId> {
    let mut names = path.split('.');
    if names.next()? != "Main" {
        return None;
    }
    let mut current = model.root();
    for name in names {
        let owner = model.follow(current, catalog)?;
        current = model.child(owner, name)?;
    }
    model.follow(current, catalog)
}

/// The Mechanical System Information of the study at `study_path`, if it is a study with a
/// mechanical system.
pub fn model_information(analysis: &Analysis, study_path: &str) -> Option<ModelInformation> {
    let study = find_object(&analysis.model, catalog(), study_path)?;
    Some(study_information(analysis, study)?.info)
}

/// The code of the diagnostics [`run_diagnostics`] makes.
pub const RUN_MESSAGE: &str = "study-run";

/// A run's messages as diagnostics at the places they name, for an editor to show where the
/// model must change: one per place and text, with the number of time steps it came at (a
/// warning such as MUS3 may come at every step).
pub fn run_diagnostics(result: &RunResult) -> Vec<Diagnostic> {
    let mut grouped: Vec<(&Message, usize)> = Vec::new();
    for message in &result.messages {
        if message.place.is_none() {
            continue;
        }
        match grouped.iter_mut().find(|(seen, _)| {
            seen.place == message.place
                && seen.severity == message.severity
                && seen.code == message.code
                && seen.text == message.text
        }) {
            Some((_, count)) => *count += 1,
            None => grouped.push((message, 1)),
        }
    }
    grouped
        .into_iter()
        .filter_map(|(message, count)| {
            let (file, range) = message.place.clone()?;
            let head = match &message.code {
                Some(code) => format!("{}({code})", result.operation),
                None => result.operation.clone(),
            };
            let when = match (count, message.t) {
                (1, Some(t)) => format!(" (t = {t})"),
                (1, None) => String::new(),
                (n, Some(t)) => format!(" ({n} time steps, the first at t = {t})"),
                (n, None) => format!(" ({n} times)"),
            };
            let severity = match message.severity {
                MessageSeverity::Error => Severity::Error,
                MessageSeverity::Warning => Severity::Warning,
                MessageSeverity::Notice => Severity::Info,
            };
            Some(Diagnostic {
                severity,
                ..Diagnostic::error(
                    file,
                    range,
                    RUN_MESSAGE,
                    format!("{head}: {}{when}", message.text),
                )
            })
        })
        .collect()
}

/// A study's Mechanical System Information, and whether the engine supports every part of
/// its system (when not, the counts are guesses, and load-time warnings from them would be
/// false alarms).
#[derive(Debug, Clone, PartialEq)]
pub struct StudyInformation {
    /// The Mechanical System Information.
    pub info: ModelInformation,
    /// Whether the whole system was collected without problems.
    pub supported: bool,
}

/// The studies the model declares, with their absolute names, in declaration order: those
/// with a mechanical system (`AnyKinStudy` and derived) and the design studies
/// (`AnyParamStudy`, `AnyOptStudy`, `AnyOptKinStudy`).
pub fn studies(analysis: &Analysis) -> Vec<(ObjectId, String)> {
    let catalog = catalog();
    let model = &analysis.model;
    model
        .objects()
        .iter()
        .enumerate()
        .filter(|(_, object)| {
            object.kind == anyscript_model::model::ObjectKind::Declared
                && (catalog.is_subclass_of(&object.class, "AnyKinStudy")
                    || catalog.is_subclass_of(&object.class, "AnyDesStudy"))
        })
        .map(|(index, _)| {
            let id = ObjectId(index as u32);
            (id, model.absolute_name(id))
        })
        .collect()
}

/// The [`StudyInformation`] of the study `study` (one of [`studies`]); `None` for a design
/// study, which has no mechanical system of its own.
pub fn study_information(analysis: &Analysis, study: ObjectId) -> Option<StudyInformation> {
    let catalog = catalog();
    if !catalog.is_subclass_of(&analysis.model.object(study).class, "AnyKinStudy") {
        return None;
    }
    let system = MechSystem::collect(&analysis.model, catalog, &analysis.data_files, study);
    Some(StudyInformation {
        info: ModelInformation::of(&system),
        supported: system.problems.is_empty(),
    })
}

/// The load-time warnings of one study, at its name: too few (or too many) kinematic
/// constraints, more reactions than degrees of freedom (semantics §3.4); none for a study
/// the engine does not fully support.
pub fn study_load_diagnostics(
    analysis: &Analysis,
    study: ObjectId,
    information: &StudyInformation,
) -> Vec<Diagnostic> {
    if !information.supported {
        return Vec::new();
    }
    let Some(range) = analysis.model.object(study).name_range.clone() else {
        return Vec::new();
    };
    let Some(location) = analysis
        .unit
        .source_location(range.start as usize..range.end as usize)
    else {
        return Vec::new();
    };
    information
        .info
        .load_warnings()
        .into_iter()
        .map(|text| {
            let code = if text.contains("reaction forces") {
                "statically-indeterminate"
            } else {
                "kinematically-indeterminate"
            };
            Diagnostic::warning(location.file, location.range.clone(), code, text)
        })
        .collect()
}

/// The load-time warnings of every study of the model ([`study_load_diagnostics`]).
pub fn load_diagnostics(analysis: &Analysis) -> Vec<Diagnostic> {
    studies(analysis)
        .into_iter()
        .filter_map(|(study, _)| Some((study, study_information(analysis, study)?)))
        .flat_map(|(study, information)| study_load_diagnostics(analysis, study, &information))
        .collect()
}

/// Runs `operation` of the study at `study_path`.
pub fn run(
    analysis: &Analysis,
    study_path: &str,
    operation: Operation,
    cancel: &AtomicBool,
    progress: &mut dyn FnMut(usize, usize),
) -> RunResult {
    run_calibrated(
        analysis,
        study_path,
        operation,
        &Calibration::new(),
        cancel,
        progress,
    )
}

/// Runs `operation` with the values of earlier calibration runs in place of the model's
/// (the `calibration` of their [`RunResult`]s, merged).
pub fn run_calibrated(
    analysis: &Analysis,
    study_path: &str,
    operation: Operation,
    calibration: &Calibration,
    cancel: &AtomicBool,
    progress: &mut dyn FnMut(usize, usize),
) -> RunResult {
    run_design_point(
        analysis,
        study_path,
        operation,
        calibration,
        &[],
        cancel,
        progress,
    )
}

/// Values that replace those of the model's objects in a run: the design variables of a
/// parameter or optimisation study at one point of its design space.
pub(crate) type DesignPoint = [(ObjectId, Value)];

/// An evaluator of `model` with the values of `design` in place of the model's.
fn evaluator_at<'a>(model: &'a Model, catalog: &'a Catalog, design: &DesignPoint) -> Evaluator<'a> {
    let mut evaluator = Evaluator::new(model, catalog);
    for (id, value) in design {
        evaluator.set_value(*id, value.clone());
    }
    evaluator
}

/// [`run_calibrated`] with the values of `design` in place of the model's.
pub(crate) fn run_design_point(
    analysis: &Analysis,
    study_path: &str,
    operation: Operation,
    calibration: &Calibration,
    design: &DesignPoint,
    cancel: &AtomicBool,
    progress: &mut dyn FnMut(usize, usize),
) -> RunResult {
    let start = Instant::now();
    let catalog = catalog();
    let mut result = RunResult {
        operation: format!("{study_path}.{}", operation.name()),
        status: RunStatus::Ok,
        steps: 0,
        elapsed_ms: 0.0,
        model_information: None,
        messages: Vec::new(),
        series: BTreeMap::new(),
        calibration: Calibration::new(),
        soft_residuals: Vec::new(),
    };
    let model = &analysis.model;
    let study = find_object(model, catalog, study_path).filter(|&id| {
        let class = &model.object(id).class;
        catalog.is_subclass_of(class, "AnyKinStudy") || catalog.is_subclass_of(class, "AnyDesStudy")
    });
    let Some(study) = study else {
        let text = format!("{study_path} : Unresolved object.");
        result.messages.push(Message {
            severity: MessageSeverity::Error,
            code: None,
            object: None,
            rendered: format!("Error : {text}"),
            text,
            step: None,
            t: None,
            place: None,
        });
        result.status = RunStatus::Failed;
        result.elapsed_ms = start.elapsed().as_secs_f64() * 1e3;
        return result;
    };
    if catalog.is_subclass_of(&model.object(study).class, "AnyDesStudy") || operation.is_design() {
        design::run(
            analysis,
            study,
            operation,
            calibration,
            cancel,
            progress,
            &mut result,
        );
        result.elapsed_ms = start.elapsed().as_secs_f64() * 1e3;
        return result;
    }
    let mut system = MechSystem::collect_with(
        model,
        catalog,
        &analysis.data_files,
        study,
        evaluator_at(model, catalog, design),
    );
    system.calibrate(calibration);
    let info = ModelInformation::of(&system);
    let fdk = if operation == Operation::InverseDynamics && system.settings.force_dependent {
        ForceDependent::prepare(&mut system)
    } else {
        None
    };
    let mut runner = Runner {
        analysis,
        catalog,
        system: &system,
        study,
        operation,
        evaluator: evaluator_at(model, catalog, design),
        result: &mut result,
        angles: vec![None; system.constraints.len()],
        measure_angles: vec![None; system.measures.len()],
        warm: None,
        recruits: true,
        subject: None,
        state_values: rustc_hash::FxHashMap::default(),
        last_max_activity: 0.0,
        penetrations: Vec::new(),
        fdk,
    };
    runner.run(&info, cancel, progress);
    if operation.is_kinematic() {
        // Loads the run could do without are still said, once each, at their objects.
        for (id, text) in &system.unsupported_loads {
            runner.subject = Some(*id);
            runner.message(
                MessageSeverity::Notice,
                None,
                true,
                format!("{text} (the kinematics does not need it; InverseDynamics stops at it)"),
                None,
            );
            runner.subject = None;
        }
    }
    if operation == Operation::InverseDynamics {
        // Say which outputs are missing, at their objects, rather than leave them out unseen.
        for (id, text) in &system.not_computed {
            runner.subject = Some(*id);
            runner.message(MessageSeverity::Notice, None, true, text.clone(), None);
            runner.subject = None;
        }
    }
    result.model_information = Some(info);
    result.elapsed_ms = start.elapsed().as_secs_f64() * 1e3;
    result
}

/// Our detail on a kinematically indeterminate system: what can still move when every
/// constraint holds (in the load-time positions). Joint coordinates that change along a free
/// motion name the joint a driver is missing on; a free segment with no joint is named
/// itself. ` (free to move: NeckJnt, Box (translation and rotation), ...)`, the freest first;
/// empty when the constraints cannot be evaluated there.
fn free_motions(system: &MechSystem, t: f64) -> String {
    let state = State::initial(system);
    let Ok(rows) = kin::rows(system, &state, t) else {
        return String::new();
    };
    let eigen = rows.jac.tr_mul(&rows.jac).symmetric_eigen();
    let largest = eigen
        .eigenvalues
        .iter()
        .fold(0.0_f64, |m, x| m.max(x.abs()));
    let threshold = 1e-10 * largest.max(1.0);
    let free: Vec<usize> = (0..eigen.eigenvalues.len())
        .filter(|&k| eigen.eigenvalues[k].abs() <= threshold)
        .collect();
    if free.is_empty() {
        return String::new();
    }
    let motion = |k: usize| eigen.eigenvectors.column(k);
    const MOVES: f64 = 1e-6;
    // (how much it moves, name)
    let mut movers: Vec<(f64, String)> = Vec::new();
    let mut jointed = vec![false; system.segments.len()];
    for constraint in &system.constraints {
        let Some(geometry) = &constraint.joint else {
            continue;
        };
        for &frame in &geometry.frames {
            if let system::Body::Segment(b) = system.frames[frame].body {
                jointed[b] = true;
            }
        }
        let Ok(coordinates) = kin::joint_coordinates(system, &state, geometry) else {
            continue;
        };
        let amount: f64 = free
            .iter()
            .map(|&k| {
                coordinates
                    .iter()
                    .map(|c| c.s.g.dot(&motion(k)).powi(2))
                    .sum::<f64>()
            })
            .sum();
        if amount > MOVES {
            movers.push((amount, constraint.short.clone()));
        }
    }
    for (b, segment) in system.segments.iter().enumerate() {
        if jointed[b] {
            continue;
        }
        let (mut translation, mut rotation) = (0.0, 0.0);
        for &k in &free {
            translation += motion(k).rows(6 * b, 3).norm_squared();
            rotation += motion(k).rows(6 * b + 3, 3).norm_squared();
        }
        let how = match (translation > MOVES, rotation > MOVES) {
            (true, true) => "translation and rotation",
            (true, false) => "translation",
            (false, true) => "rotation",
            (false, false) => continue,
        };
        movers.push((translation + rotation, format!("{} ({how})", segment.short)));
    }
    if movers.is_empty() {
        return String::new();
    }
    movers.sort_by(|a, b| b.0.total_cmp(&a.0));
    const SHOWN: usize = 8;
    let mut names: Vec<String> = movers.iter().take(SHOWN).map(|(_, n)| n.clone()).collect();
    if movers.len() > SHOWN {
        names.push(format!("and {} more", movers.len() - SHOWN));
    }
    format!(" (free to move: {})", names.join(", "))
}

/// `file(line)` of an object's declaration, as AnyBody's messages name it.
fn location_of(analysis: &Analysis, id: ObjectId) -> String {
    let Some((file, range)) = place_of(analysis, id) else {
        return String::new();
    };
    let file = analysis.file(file);
    let name = anyscript_syntax::source::file_name(&file.path);
    let line = file.lines.line_col(range.start).line;
    format!("{name}({line})")
}

/// The written place of an object's declared name, or of the name a member is assigned
/// under (`nStep = {2, 3};`).
fn place_of(analysis: &Analysis, id: ObjectId) -> Option<(FileId, std::ops::Range<usize>)> {
    let model = &analysis.model;
    let range = model
        .object(id)
        .name_range
        .clone()
        .or_else(|| Evaluator::winning_site(model, id).map(|site| site.target.clone()))?;
    let location = analysis
        .unit
        .source_location(range.start as usize..range.end as usize)?;
    Some((location.file, location.range))
}

struct Runner<'a, 'r> {
    analysis: &'a Analysis,
    catalog: &'a Catalog,
    system: &'a MechSystem,
    study: ObjectId,
    operation: Operation,
    evaluator: Evaluator<'a>,
    result: &'r mut RunResult,
    /// The joints' and drivers' positions of the previous step, per constraint.
    angles: Vec<Option<Vec<f64>>>,
    /// The measures' positions of the previous step, per measure.
    measure_angles: Vec<Option<Vec<f64>>>,
    /// The previous step's recruitment multipliers, the start of the next step's.
    warm: Option<DVector<f64>>,
    /// Whether the inverse dynamics recruit muscles (not in an `AnyMechStudy`).
    recruits: bool,
    /// The object the message being made is about, when not the study.
    subject: Option<ObjectId>,
    /// The muscles already warned of a point inside a wrapping surface.
    penetrations: Vec<usize>,
    /// `Pos` and `Vel` of the measures that loads read, at the current step.
    state_values: rustc_hash::FxHashMap<(ObjectId, String), Value>,
    /// The current step's `MaxMuscleActivity`, for the `AnyOutputFun`s that read it.
    last_max_activity: f64,
    /// Force-dependent kinematics, when the inverse dynamics does it.
    fdk: Option<ForceDependent>,
}

/// Force-dependent kinematics (semantics §6 F-1, `InverseDynamics.ForceDepKinOnOff = On`):
/// each `ForceDep` row of a constraint is held at a value chosen at every step so that the
/// reaction it would need vanishes; the loads that depend on the motion (the knee's springs)
/// then carry what the reaction would. Its reaction is an unknown of the equilibrium while the
/// values are sought, and zero at the solution.
///
/// Choices where AnyBody is silent (**I**): Newton's method on the rows' reactions with a
/// forward-difference Jacobian, halving the step until the residual falls, to
/// [`FDK_TOLERANCE`]; quasi-static within a step (the held values' rates are zero); each step
/// starts from the last one's values, the first from zero.
struct ForceDependent {
    /// Per `ForceDep` row: its equation row, its constraint and the component.
    rows: Vec<(usize, usize, usize)>,
    /// The values of the last step.
    values: Vec<f64>,
}

/// The largest reaction (N or N·m) a force-dependent row may be left with.
const FDK_TOLERANCE: f64 = 1e-3;

/// When the iteration stalls above [`FDK_TOLERANCE`], the step is kept, with a warning, if
/// the residual is below this, or below [`FDK_STALLED_FRACTION`] of the step's largest
/// reaction (**I**). Contact between meshes makes the reactions jump by small amounts as
/// the nearest points jump, which no step size resolves; the FDK lesson says AnyBody, too,
/// often cannot reach the tolerance there.
const FDK_STALLED_TOLERANCE: f64 = 0.1;

/// See [`FDK_STALLED_TOLERANCE`].
const FDK_STALLED_FRACTION: f64 = 0.01;

/// Newton iterations per step of the force-dependent kinematics.
const FDK_MAX_ITERATIONS: usize = 50;

impl ForceDependent {
    /// The `ForceDep` rows of `system`, whose reactions it turns on (as unknowns of the
    /// iteration); `None` when there are none.
    fn prepare(system: &mut MechSystem) -> Option<ForceDependent> {
        let mut rows = Vec::new();
        let mut row = 0;
        for (index, constraint) in system.constraints.iter_mut().enumerate() {
            for k in 0..constraint.count() {
                if constraint.types.get(k) == Some(&system::ConstraintType::ForceDep) {
                    rows.push((row, index, k));
                    if let Some(reaction) = constraint.reactions.get_mut(k) {
                        *reaction = true;
                    }
                }
                row += 1;
            }
        }
        (!rows.is_empty()).then(|| ForceDependent {
            values: vec![0.0; rows.len()],
            rows,
        })
    }
}

/// A segment's kinetic energy `½ m v_c² + ½ ω·J ω` and potential energy `−m g·r_c` (zero at
/// the global origin), with `c` its centre of mass.
fn energies(
    segment: &system::Segment,
    state: &State,
    b: usize,
    gravity: &Vector3<f64>,
) -> (f64, f64) {
    let arm = state.rot[b] * segment.s_com;
    let centre = state.r[b] + arm;
    let velocity = state.vel[b] + state.omega[b].cross(&arm);
    let inertia = state.rot[b] * segment.inertia * state.rot[b].transpose();
    let omega = &state.omega[b];
    let kinetic =
        0.5 * segment.mass * velocity.norm_squared() + 0.5 * omega.dot(&(inertia * omega));
    (kinetic, -segment.mass * gravity.dot(&centre))
}

/// The values of a measure's components, each angle within π of its previous value (or of
/// `first(k)` at the first step), so that angles are continuous in time.
fn continuous(
    components: &[kin::Component],
    previous: Option<&[f64]>,
    first: impl Fn(usize) -> Option<f64>,
) -> Vec<f64> {
    components
        .iter()
        .enumerate()
        .map(|(k, c)| {
            let near = match previous {
                Some(previous) => previous.get(k).copied(),
                None => first(k),
            };
            match near {
                Some(near) if c.angle => {
                    let turns = ((near - c.s.v) / std::f64::consts::TAU).round();
                    c.s.v + turns * std::f64::consts::TAU
                }
                _ => c.s.v,
            }
        })
        .collect()
}

/// The metabolic estimate of a muscle doing mechanical power `power` (positive when it
/// shortens under load): efficiencies of 25 % concentric and −120 % eccentric, isometric
/// cost ignored (semantics §4.2).
fn metabolic_rate(power: f64) -> f64 {
    if power >= 0.0 {
        power / 0.25
    } else {
        power / -1.2
    }
}

/// A value as JSON: numbers and nested arrays; what is not known is `null`.
fn value_json(value: &Value) -> Json {
    match value {
        Value::Number(x) => json!(x),
        Value::Array(items) => Json::Array(items.iter().map(value_json).collect()),
        _ => Json::Null,
    }
}

/// The value a series element holds (numbers and arrays of them).
fn json_value(json: &Json) -> Value {
    match json {
        Json::Number(number) => number.as_f64().map_or(Value::Unknown, Value::Number),
        Json::Array(items) => Value::Array(items.iter().map(json_value).collect()),
        _ => Value::Unknown,
    }
}

fn vector_json(v: &Vector3<f64>) -> Json {
    json!([v.x, v.y, v.z])
}

fn matrix_json(m: &Matrix3<f64>) -> Json {
    json!([
        [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
        [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
        [m[(2, 0)], m[(2, 1)], m[(2, 2)]]
    ])
}

impl Runner<'_, '_> {
    /// `file(line)` of the declaration of the message's subject: the study, or the object an
    /// error of ours is about.
    fn location(&self) -> String {
        self.location_of(self.subject.unwrap_or(self.study))
    }

    /// `file(line)` of an object's declaration.
    fn location_of(&self, id: ObjectId) -> String {
        location_of(self.analysis, id)
    }

    /// The written place of an object's declared name.
    fn place_of(&self, id: ObjectId) -> Option<(FileId, std::ops::Range<usize>)> {
        place_of(self.analysis, id)
    }

    fn message(
        &mut self,
        severity: MessageSeverity,
        code: Option<&str>,
        with_operation: bool,
        text: String,
        step: Option<(usize, f64)>,
    ) {
        let study = &self.analysis.model.object(self.study).name;
        let scope = if with_operation {
            format!("{study}.{}", self.operation.name())
        } else {
            study.to_string()
        };
        let label = severity.label();
        let head = match code {
            Some(code) => format!("{label}({code})"),
            None => label.to_owned(),
        };
        // AnyBody's recorded lines name no time step; a failed kinematic solve names it here
        // (it says where the model cannot be assembled).
        let at = match step {
            Some((i, t)) if severity == MessageSeverity::Error && code.is_none() => {
                format!(" (time step {i}, t = {t})")
            }
            _ => String::new(),
        };
        let rendered = format!("{head}: {}: {scope}: {text}{at}", self.location());
        self.result.messages.push(Message {
            severity,
            code: code.map(str::to_owned),
            text,
            step: step.map(|(i, _)| i),
            t: step.map(|(_, t)| t),
            object: self.subject.map(|id| self.analysis.model.absolute_name(id)),
            rendered,
            place: self.place_of(self.subject.unwrap_or(self.study)),
        });
    }

    /// AnyBody's warning for a path point inside a wrapping surface (semantics §3.4, KIN7),
    /// once per muscle, at the muscle's line; the path then runs straight there (**I**).
    fn penetration(&mut self, muscle: &system::Muscle, point: usize, surface: &str) {
        let frame = self.system.frames[point].object;
        let point = &self.analysis.model.object(frame).name;
        let short = &self.analysis.model.object(muscle.object).name;
        let text = format!(
            "Penetration of surface: {surface}: Via-point '{point}' on 'SPLine' is located below the wrapping surface'{surface}"
        );
        let rendered = format!(
            "WARNING(OBJ.MCH.KIN7): {}: {short}.SPLine: {text}",
            self.location_of(muscle.object)
        );
        self.result.messages.push(Message {
            severity: MessageSeverity::Warning,
            code: Some("OBJ.MCH.KIN7".to_owned()),
            text,
            step: None,
            t: None,
            object: Some(muscle.name.clone()),
            rendered,
            place: self.place_of(muscle.object),
        });
    }

    /// An error of ours about one object: rendered at that object's line, so that an editor
    /// shows it where the model must change.
    fn error_about(&mut self, object: ObjectId, text: String, step: Option<(usize, f64)>) {
        self.subject = Some(object);
        self.error(None, text, step);
        self.subject = None;
    }

    fn error(&mut self, code: Option<&str>, text: String, step: Option<(usize, f64)>) {
        self.message(MessageSeverity::Error, code, true, text, step);
        self.result.status = RunStatus::Failed;
    }

    fn push(&mut self, name: String, value: Json) {
        self.result.series.entry(name).or_default().push(value);
    }

    /// `Pos`, `Vel` and `Acc` of a measure: the velocity is the gradient along the motion, the
    /// acceleration the gradient times the accelerations plus the convective part.
    fn push_motion(
        &mut self,
        name: &str,
        pos: Vec<f64>,
        components: &[kin::Component],
        accelerations: &DVector<f64>,
    ) {
        let vel: Vec<f64> = components.iter().map(|c| c.s.d).collect();
        let acc: Vec<f64> = components
            .iter()
            .map(|c| c.s.g.dot(accelerations) + c.s.c)
            .collect();
        self.push(format!("{name}.Pos"), json!(pos));
        self.push(format!("{name}.Vel"), json!(vel));
        self.push(format!("{name}.Acc"), json!(acc));
    }

    fn run(
        &mut self,
        info: &ModelInformation,
        cancel: &AtomicBool,
        progress: &mut dyn FnMut(usize, usize),
    ) {
        if self.operation == Operation::ModelInformation {
            return;
        }
        if !self.system.problems.is_empty() {
            for problem in self.system.problems.clone() {
                self.error_about(problem.object, problem.message, None);
            }
            return;
        }
        // The calibrations adjust the muscles and ligaments, so they need them all too.
        if !self.operation.is_kinematic() && !self.system.unsupported_loads.is_empty() {
            for (object, text) in self.system.unsupported_loads.clone() {
                self.error_about(object, text, None);
            }
            return;
        }
        let n = self.system.segments.len();
        match info.kinematics {
            // The over-determinate solver takes more constraints than coordinates.
            Kinematics::TooMany if self.system.settings.over_determinate => {}
            Kinematics::TooMany => {
                // AnyBody finds it in the initial conditions that every kinematic operation
                // starts with: running Kinematics reports `MyStudy.InitialConditions`
                // (Motion capture lesson 2).
                let operation =
                    std::mem::replace(&mut self.operation, Operation::InitialConditions);
                self.error(
                    Some("OBJ.MCH.KIN2"),
                    "Model is kinematically over-constrained".to_owned(),
                    None,
                );
                self.operation = operation;
                return;
            }
            Kinematics::TooFew => {
                // Text of AnyBody's older versions (tutorial Motion_Capture_Movement/intro.md),
                // which count 7 coordinates and one normalisation per segment.
                let text = format!(
                    "Model is kinematically indeterminate : Position analysis failed : {} independent constraints and {} unknowns{}",
                    info.constraints.total + n,
                    7 * n,
                    free_motions(self.system, self.system.settings.t_start)
                );
                self.error(None, text, None);
                return;
            }
            Kinematics::Determinate => {}
        }
        let calibrating = self.operation.is_calibration();
        if calibrating
            && !self.catalog.is_subclass_of(
                &self.analysis.model.object(self.study).class,
                "AnyBodyCalibrationStudy",
            )
        {
            self.error(
                None,
                format!(
                    "{} is an operation of AnyBodyCalibrationStudy only",
                    self.operation.name()
                ),
                None,
            );
            return;
        }
        let times = match self.operation {
            Operation::InitialConditions => vec![self.system.settings.t_start],
            _ => self.system.settings.times(),
        };
        // Sums of the lengths in the calibration postures.
        let mut lengths = vec![0.0; self.system.ligaments.len()];
        let mut muscle_lengths = vec![0.0; self.system.muscles.len()];
        let total = times.len();
        let mut state = State::initial(self.system);
        let dynamics = self.operation == Operation::InverseDynamics;
        let class = self.analysis.model.object(self.study).class.clone();
        if dynamics
            && !self.catalog.is_subclass_of(&class, "AnyMechStudy")
            && !self.catalog.is_subclass_of(&class, "AnyBodyStudy")
            && !self
                .catalog
                .is_subclass_of(&class, "AnyBodyCalibrationStudy")
        {
            self.error(
                None,
                "InverseDynamics is not an operation of AnyKinStudy (an AnyMechStudy or AnyBodyStudy has it)"
                    .to_owned(),
                None,
            );
            return;
        }
        // Choice (I): an AnyMechStudy recruits nothing (semantics §2.1: muscles are known
        // forces there), so the recruitment messages do not apply to it.
        self.recruits = !self.catalog.is_subclass_of(&class, "AnyMechStudy");
        if dynamics && self.recruits && info.dof > 0 && info.statics != Statics::NeedsMuscles {
            // As many reactions as degrees of freedom (or more): the reactions carry every
            // load, with or without muscles (Kick1, Demo.Ligament: semantics §3.4).
            self.message(
                MessageSeverity::Warning,
                Some("OBJ.MCH.MUS1"),
                false,
                "The muscles in the model are not loaded due to kinetically over-constrained mechanical system.".to_owned(),
                None,
            );
        }
        if dynamics && self.recruits && self.system.muscles.is_empty() {
            self.message(
                MessageSeverity::Notice,
                Some("OBJ1"),
                true,
                "No muscles or other recruited actuators in the model.".to_owned(),
                None,
            );
        }
        for (i, &t) in times.iter().enumerate() {
            if cancel.load(Ordering::Relaxed) {
                self.result.status = RunStatus::Cancelled;
                return;
            }
            if dynamics && self.fdk.is_some() && !self.force_dependent_step(&mut state, i, t) {
                return;
            }
            if !self.kinematics_step(&mut state, i, t) {
                return;
            }
            if dynamics && !self.dynamics_step(&state, i, t) {
                return;
            }
            if !self.output_functions(&state, i, t) {
                return;
            }
            if calibrating {
                for (sum, muscle) in muscle_lengths.iter_mut().zip(&self.system.muscles) {
                    if let Ok(length) = dynamics::muscle_length(self.system, &state, muscle) {
                        *sum += length.v;
                    }
                }
                for (sum, ligament) in lengths.iter_mut().zip(&self.system.ligaments) {
                    match kin::path_length(self.system, &state, &ligament.points) {
                        Ok(length) => *sum += length.v,
                        Err(text) => {
                            let (object, text) =
                                (ligament.object, format!("{} : {text}", ligament.name));
                            self.error_about(object, text, Some((i, t)));
                            return;
                        }
                    }
                }
            }
            self.result.steps = i + 1;
            progress(i + 1, total);
        }
        if self.operation == Operation::LigamentLengthAdjustment {
            self.adjust_ligaments(&lengths, total);
        }
        if self.operation == Operation::TendonLengthAdjustment {
            self.adjust_tendons(&muscle_lengths, total);
        }
    }

    /// Sets each muscle model's tendon length `Lt0` so that the fibre has its optimal length
    /// `Lf0` at the mean origin–insertion length of the calibration steps, the tendon
    /// unstretched (semantics §2.7; **I** for the unstretched tendon). Simple muscle models
    /// have no tendon and are left alone (T).
    fn adjust_tendons(&mut self, sums: &[f64], steps: usize) {
        let mut calibrated = 0;
        for (muscle, sum) in self.system.muscles.iter().zip(sums) {
            // The fibre at its optimal length `Lf0` takes `Lf0·cos Gamma0` of the line of
            // action in a pennate muscle.
            let (name, lf0, lt0, along) = match &muscle.model {
                system::StrengthModel::TwoElement { name, lf0, lt0, .. } => {
                    (name, *lf0, *lt0, *lf0)
                }
                system::StrengthModel::ThreeElement { name, law, .. } => {
                    (name, law.lf0, law.lt0, law.lf0 * law.gamma0.cos())
                }
                system::StrengthModel::Constant | system::StrengthModel::Varying(_) => continue,
            };
            let length = sum / steps.max(1) as f64;
            let value = length - along;
            let key = format!("{name}.Lt0");
            self.result.calibration.insert(key.clone(), value);
            self.result.series.insert(key.clone(), vec![json!(value)]);
            let text = format!(
                "{key} : {lt0:.6} -> {value:.6} (fibre length Lf0 = {lf0} in the calibration posture of {})",
                muscle.name
            );
            self.message(MessageSeverity::Notice, None, true, text, None);
            calibrated += 1;
        }
        if calibrated > 0 {
            // AnyBody's texts on success (semantics §2.7).
            for text in [
                "The tendon/fiber length was calibrated successfully.",
                "Design variables of the calibration model have been updated.",
            ] {
                self.message(MessageSeverity::Notice, None, true, text.to_owned(), None);
            }
        } else {
            self.message(
                MessageSeverity::Notice,
                None,
                true,
                "No muscle of the study has a tendon to calibrate.".to_owned(),
                None,
            );
        }
    }

    /// Sets each ligament's `L0` to its mean length over the calibration steps. Choice (**I**):
    /// several ligaments sharing one model leave it the last one's length (AnyBody's rule is
    /// not documented); the notice is ours (the reference records the tendon's text only).
    fn adjust_ligaments(&mut self, sums: &[f64], steps: usize) {
        if self.system.ligaments.is_empty() {
            self.message(
                MessageSeverity::Notice,
                None,
                true,
                "No ligaments in the study: nothing to calibrate.".to_owned(),
                None,
            );
            return;
        }
        for (ligament, sum) in self.system.ligaments.iter().zip(sums) {
            let length = sum / steps.max(1) as f64;
            let name = format!("{}.L0", ligament.law.name);
            let before = match ligament.law.l0 {
                Some(l0) => format!("{l0:.6}"),
                None => "unset".to_owned(),
            };
            self.result.calibration.insert(name.clone(), length);
            self.result.series.insert(name.clone(), vec![json!(length)]);
            self.message(
                MessageSeverity::Notice,
                None,
                true,
                format!("{name} : {before} -> {length:.6} (the length of {} in the calibration posture)", ligament.name),
                None,
            );
        }
    }

    fn kinematics_step(&mut self, state: &mut State, i: usize, t: f64) -> bool {
        let settings = &self.system.settings;
        let solved = kin::solve_positions(
            self.system,
            state,
            t,
            settings.kinematic_tol,
            settings.max_iteration,
        )
        .and_then(|_| kin::solve_motion(self.system, state, t));
        if let Err(error) = solved {
            let n = self.system.segments.len();
            let constraints = &self.system.constraints;
            let name = |c: usize| constraints[c].name.clone();
            let (text, subject) = match error {
                KinError::Relaxation { worst } => {
                    let detail = worst
                        .map(|(c, e)| format!(" The largest error, {e:.3e}, is in {}.", name(c)))
                        .unwrap_or_default();
                    (
                        format!(
                            "Failed to resolve kinematic constraints. Newton relaxation too small.{detail}"
                        ),
                        worst.map(|w| w.0),
                    )
                }
                KinError::Iterations { error, worst } => (
                    format!(
                        "Failed to resolve kinematic constraints: the constraint error is {error:e} after {} iterations{}.",
                        settings.max_iteration,
                        worst
                            .map(|c| format!(", largest in {}", name(c)))
                            .unwrap_or_default()
                    ),
                    worst,
                ),
                KinError::Singular { rank, dependent } => {
                    let names: Vec<String> = dependent.iter().map(|&c| name(c)).collect();
                    let detail = if names.is_empty() {
                        String::new()
                    } else {
                        format!(" (dependent constraints in {})", names.join(", "))
                    };
                    (
                        format!(
                            "Model is kinematically indeterminate : Position analysis failed : {} independent constraints and {} unknowns{detail}",
                            rank + n,
                            7 * n
                        ),
                        dependent.first().copied(),
                    )
                }
                KinError::Measure { constraint, text } => (text, Some(constraint)),
            };
            match subject.map(|c| constraints[c].object) {
                Some(object) => self.error_about(object, text, Some((i, t))),
                None => self.error(None, text, Some((i, t))),
            }
            return false;
        }
        kin::update_sides(self.system, state);
        if self.system.settings.over_determinate
            && let Ok(rows) = kin::rows(self.system, state, t)
        {
            let soft = (0..rows.phi.len()).filter(|&r| !rows.hard[r]);
            self.result
                .soft_residuals
                .push(soft.map(|r| rows.phi[r]).collect());
        }
        self.push("t".to_owned(), json!(t));
        let (mut total_kinetic, mut total_potential) = (0.0, 0.0);
        for (b, segment) in self.system.segments.iter().enumerate() {
            let name = &segment.name;
            self.push(format!("{name}.r"), vector_json(&state.r[b]));
            self.push(format!("{name}.rDot"), vector_json(&state.vel[b]));
            self.push(format!("{name}.rDDot"), vector_json(&state.acc[b]));
            self.push(format!("{name}.Axes"), matrix_json(&state.rot[b]));
            self.push(format!("{name}.omega"), vector_json(&state.omega[b]));
            self.push(format!("{name}.omegaDot"), vector_json(&state.alpha[b]));
            let (kinetic, potential) = energies(segment, state, b, &self.system.settings.gravity);
            self.push(format!("{name}.Ekin"), json!(kinetic));
            self.push(format!("{name}.Epot"), json!(potential));
            total_kinetic += kinetic;
            total_potential += potential;
        }
        // The study's totals (its Output folder's Ekin, Epot, Emech).
        let study = &self.system.study_name;
        self.push(format!("{study}.Ekin"), json!(total_kinetic));
        self.push(format!("{study}.Epot"), json!(total_potential));
        self.push(
            format!("{study}.Emech"),
            json!(total_kinetic + total_potential),
        );
        for &frame in &self.system.output_frames {
            let point = kin::frame_point(self.system, state, frame);
            let name = format!("{}.r", self.system.frames[frame].name);
            self.push(name, vector_json(&point.v));
        }
        let accelerations = state.accelerations();
        for (index, constraint) in self.system.constraints.iter().enumerate() {
            let components = match (&constraint.joint, &constraint.measure) {
                (Some(joint), _) => kin::joint_coordinates(self.system, state, joint),
                (None, Some(measure)) => kin::measure(self.system, state, measure),
                (None, None) => continue,
            };
            let Ok(components) = components else {
                continue;
            };
            // Angles are continuous in time: each is taken within π of the previous step's
            // (of the prescribed value at the first step of a driver), not in (−π, π].
            let previous = self.angles.get(index).cloned().flatten();
            let first = |k: usize| {
                constraint
                    .joint
                    .is_none()
                    .then(|| constraint.motion.at(k, t).ok().map(|m| m.0))
                    .flatten()
            };
            let pos = continuous(&components, previous.as_deref(), first);
            if let Some(slot) = self.angles.get_mut(index) {
                *slot = Some(pos.clone());
            }
            self.push_motion(&constraint.name, pos, &components, &accelerations);
            // The joint's built-in `Linear` measure, where force-dependent rows let it move
            // (FDK lesson 3 charts `KneeJoint.Linear.Pos`).
            if let Some(joint) = &constraint.joint
                && self
                    .fdk
                    .as_ref()
                    .is_some_and(|fdk| fdk.rows.iter().any(|&(_, c, _)| c == index))
            {
                let [from, to] = joint.frames;
                let linear = system::Measure::Linear {
                    from: Some(from),
                    to,
                    reference: system::LinearRef::Frame(0),
                };
                if let Ok(components) = kin::measure(self.system, state, &linear) {
                    let pos = components.iter().map(|c| c.s.v).collect();
                    let name = format!("{}.Linear", constraint.name);
                    self.push_motion(&name, pos, &components, &accelerations);
                }
            }
        }
        for (index, (name, measure)) in self.system.measures.iter().enumerate() {
            let Ok(components) = kin::measure(self.system, state, measure) else {
                continue;
            };
            let previous = self.measure_angles.get(index).cloned().flatten();
            let pos = continuous(&components, previous.as_deref(), |_| None);
            if let Some(slot) = self.measure_angles.get_mut(index) {
                *slot = Some(pos.clone());
            }
            self.push_motion(name, pos, &components, &accelerations);
        }
        for ligament in &self.system.ligaments {
            match kin::path_length(self.system, state, &ligament.points) {
                Ok(length) => {
                    self.push(format!("{}.Pos", ligament.name), json!(length.v));
                    self.push(format!("{}.Vel", ligament.name), json!(length.d));
                }
                Err(text) => {
                    let (object, text) = (ligament.object, format!("{} : {text}", ligament.name));
                    self.error_about(object, text, Some((i, t)));
                    return false;
                }
            }
        }
        for (index, muscle) in self.system.muscles.iter().enumerate() {
            if let system::Path::Wrapped { points, surfaces } = &muscle.path
                && let Ok((_, Some((point, surface)))) =
                    kin::wrapped_length(self.system, state, points, surfaces)
                && !self.penetrations.contains(&index)
            {
                self.penetrations.push(index);
                self.penetration(muscle, point, &surface);
            }
            match dynamics::muscle_length(self.system, state, muscle) {
                Ok(length) => {
                    self.push(format!("{}.Lmt", muscle.name), json!(length.v));
                    self.push(format!("{}.LmtDot", muscle.name), json!(length.d));
                }
                Err(text) => {
                    self.error_about(muscle.object, text, Some((i, t)));
                    return false;
                }
            }
        }
        true
    }

    fn quantity(&mut self, quantity: &Quantity, t: f64) -> Result<Vec<f64>, String> {
        match quantity {
            Quantity::Constant(values) => Ok(values.clone()),
            Quantity::Timed { expr, frame } => {
                let mut context = expr::Context {
                    model: &self.analysis.model,
                    catalog: self.catalog,
                    evaluator: &mut self.evaluator,
                    functions: &self.system.functions,
                    outputs: &self.state_values,
                    error: None,
                };
                let value = expr::eval_at(&mut context, expr, *frame, t);
                let error = context.error;
                match value {
                    Value::Unknown => Err(error
                        .unwrap_or_else(|| "an expression of t could not be evaluated".to_owned())),
                    value => system::numbers(&value)
                        .ok_or_else(|| "an expression of t is not numeric".to_owned()),
                }
            }
        }
    }

    /// The run-time outputs the expressions read, at the current state.
    fn fill_outputs(&mut self, state: &State, i: usize, t: f64) -> bool {
        let system = self.system;
        for (owner, member) in &system.state_refs {
            let number = |x: f64| Value::Number(x);
            let vector =
                |v: &Vector3<f64>| Value::Array(v.iter().map(|&x| Value::Number(x)).collect());
            let measured = matches!(member.as_str(), "Pos" | "Vel");
            let value = if let Some(measure) = system.state_measures.get(owner).filter(|_| measured)
            {
                match kin::measure(system, state, measure) {
                    Ok(components) => Value::Array(
                        components
                            .iter()
                            .map(|c| number(if member == "Vel" { c.s.d } else { c.s.v }))
                            .collect(),
                    ),
                    Err(text) => {
                        let name = self.analysis.model.absolute_name(*owner);
                        self.error_about(*owner, format!("{name} : {text}"), Some((i, t)));
                        return false;
                    }
                }
            } else if let Some(b) = system.segments.iter().position(|s| s.object == *owner) {
                let (kinetic, potential) =
                    energies(&system.segments[b], state, b, &system.settings.gravity);
                match member.as_str() {
                    "r" => vector(&state.r[b]),
                    "rDot" => vector(&state.vel[b]),
                    "rDDot" => vector(&state.acc[b]),
                    "omega" => vector(&state.omega[b]),
                    "omegaDot" => vector(&state.alpha[b]),
                    "Axes" => Value::Array(
                        (0..3)
                            .map(|r| {
                                Value::Array((0..3).map(|c| number(state.rot[b][(r, c)])).collect())
                            })
                            .collect(),
                    ),
                    "Ekin" => number(kinetic),
                    _ => number(potential),
                }
            } else if let Some(frame) = system.frames.iter().position(|f| f.object == *owner) {
                vector(&kin::frame_point(system, state, frame).v)
            } else if member == "MaxMuscleActivity" {
                number(self.last_max_activity)
            } else {
                // A muscle's or ligament's output: its value of this step, once the step has
                // recorded it (not yet while the loads of the step are being made).
                let name = format!("{}.{member}", self.analysis.model.absolute_name(*owner));
                match self.result.series.get(&name) {
                    Some(series) if series.len() == i + 1 => {
                        series.last().map_or(Value::Unknown, json_value)
                    }
                    _ => Value::Unknown,
                }
            };
            self.state_values.insert((*owner, member.clone()), value);
        }
        true
    }

    /// Each `AnyOutputFun`'s `Val` at this step, as its series.
    fn output_functions(&mut self, state: &State, i: usize, t: f64) -> bool {
        if self.system.output_funs.is_empty() {
            return true;
        }
        if !self.fill_outputs(state, i, t) {
            return false;
        }
        for (name, expr, frame) in &self.system.output_funs {
            let mut context = expr::Context {
                model: &self.analysis.model,
                catalog: self.catalog,
                evaluator: &mut self.evaluator,
                functions: &self.system.functions,
                outputs: &self.state_values,
                error: None,
            };
            let value = expr::eval_at(&mut context, expr, *frame, t);
            let json = value_json(&value);
            self.result
                .series
                .entry(name.clone())
                .or_default()
                .push(json);
        }
        true
    }

    /// Finds the values of the force-dependent rows at this step ([`ForceDependent`]) and
    /// leaves them in `state` for the step's kinematics and dynamics.
    fn force_dependent_step(&mut self, state: &mut State, i: usize, t: f64) -> bool {
        let Some(mut fdk) = self.fdk.take() else {
            return true;
        };
        let outcome = self.solve_force_dependent(&mut fdk, state, i, t);
        self.fdk = Some(fdk);
        match outcome {
            Ok(()) => true,
            // Already reported (a load that cannot be evaluated).
            Err(text) if text.is_empty() => false,
            Err(text) => {
                self.error(None, text, Some((i, t)));
                false
            }
        }
    }

    fn solve_force_dependent(
        &mut self,
        fdk: &mut ForceDependent,
        state: &mut State,
        i: usize,
        t: f64,
    ) -> Result<(), String> {
        let n = fdk.rows.len();
        let mut values = fdk.values.clone();
        // With the residual, the largest reaction of its equilibrium: the scale a stalled
        // iteration's residual is measured against.
        let (mut residual, mut scale) = self.force_dependent_residual(fdk, &values, state, i, t)?;
        let mut converged = residual.amax() < FDK_TOLERANCE;
        for _ in 0..FDK_MAX_ITERATIONS {
            if converged {
                break;
            }
            let mut jacobian = DMatrix::zeros(n, n);
            for j in 0..n {
                let h = 1e-6 * values[j].abs().max(1.0);
                let mut probe = values.clone();
                probe[j] += h;
                let (moved, _) = self.force_dependent_residual(fdk, &probe, state, i, t)?;
                jacobian.set_column(j, &((moved - &residual) / h));
            }
            let Some(step) = jacobian.lu().solve(&(-&residual)) else {
                return Err("Force-dependent kinematics failed: the reactions of the ForceDep constraints do not change with their positions (nothing in the model acts along them)".to_owned());
            };
            let mut relaxation = 1.0;
            let mut accepted = false;
            while relaxation >= 1.0 / 64.0 {
                let trial: Vec<f64> = values
                    .iter()
                    .zip(step.iter())
                    .map(|(v, d)| v + relaxation * d)
                    .collect();
                if let Ok((trial_residual, trial_scale)) =
                    self.force_dependent_residual(fdk, &trial, state, i, t)
                    && trial_residual.amax() < residual.amax()
                {
                    values = trial;
                    residual = trial_residual;
                    scale = trial_scale;
                    accepted = true;
                    break;
                }
                relaxation /= 2.0;
            }
            if !accepted {
                break;
            }
            converged = residual.amax() < FDK_TOLERANCE;
        }
        if !converged {
            let worst = residual
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
                .map(|(k, r)| (fdk.rows[k].1, r.abs()));
            let detail = worst.map_or_else(String::new, |(c, r)| {
                format!(
                    " The largest residual, {r:.3e}, is in {}.",
                    self.system.constraints[c].name
                )
            });
            if residual.amax() >= FDK_STALLED_TOLERANCE.max(FDK_STALLED_FRACTION * scale) {
                return Err(format!(
                    "Force-dependent kinematics failed to converge: the ForceDep reactions stay above the tolerance {FDK_TOLERANCE}.{detail}"
                ));
            }
            self.message(
                MessageSeverity::Warning,
                None,
                true,
                format!(
                    "Force-dependent kinematics did not reach the tolerance {FDK_TOLERANCE} at time step {i} (t = {t}); the step is kept.{detail}"
                ),
                Some((i, t)),
            );
        }
        // The state of the solution (the last residual may have been a trial).
        self.force_dependent_residual(fdk, &values, state, i, t)?;
        fdk.values = values;
        Ok(())
    }

    /// The reactions the force-dependent rows need with their measures held at `values`
    /// (the kinematics solved there and the equilibrium with the muscles recruited), and the
    /// largest reaction of that equilibrium.
    fn force_dependent_residual(
        &mut self,
        fdk: &ForceDependent,
        values: &[f64],
        state: &mut State,
        i: usize,
        t: f64,
    ) -> Result<(DVector<f64>, f64), String> {
        let system = self.system;
        state.force_dependent = fdk
            .rows
            .iter()
            .zip(values)
            .map(|(&(row, _, _), &value)| (row, value))
            .collect();
        let settings = &system.settings;
        kin::solve_positions(system, state, t, settings.kinematic_tol, settings.max_iteration)
            .and_then(|_| kin::solve_motion(system, state, t))
            .map_err(|_| {
                "Force-dependent kinematics failed: the model cannot be assembled at the positions the iteration tried".to_owned()
            })?;
        kin::update_sides(system, state);
        if !self.fill_outputs(state, i, t) {
            return Err(String::new());
        }
        let mut equations = {
            let mut value = |q: &Quantity, t: f64| self.quantity(q, t);
            dynamics::equations(system, state, t, &mut value)?
        };
        let recruits = dynamics::recruits_anything(&equations, self.recruits);
        let reactions = if !recruits || equations.reactions.ncols() >= equations.rhs.len() {
            linalg::solve_reactions(&equations.reactions, &equations.rhs).0
        } else {
            let recruit = |criterion, bounded| {
                dynamics::recruit_equations(
                    &equations,
                    self.recruits,
                    criterion,
                    bounded,
                    self.warm.as_ref(),
                )
            };
            let solved = recruit(settings.criterion, settings.upper_bound)
                .or_else(|_| recruit(system::Criterion::MinMax, false))
                .map_err(|_| {
                    "Force-dependent kinematics failed: no muscle recruitment at the positions the iteration tried".to_owned()
                })?;
            equations.absorb_one_sided(&solved.reactions, &solved.one_sided)
        };
        let rows = DVector::from_iterator(
            fdk.rows.len(),
            fdk.rows.iter().map(|&(_, c, k)| {
                equations
                    .slots
                    .iter()
                    .position(|slot| *slot == dynamics::Slot::Constraint(c, k))
                    .map_or(0.0, |column| reactions[column])
            }),
        );
        Ok((rows, reactions.amax()))
    }

    fn dynamics_step(&mut self, state: &State, i: usize, t: f64) -> bool {
        let system = self.system;
        // What the loads read of the state (a spring's `lin.Pos`).
        if !self.fill_outputs(state, i, t) {
            return false;
        }
        let equations = {
            let mut value = |q: &Quantity, t: f64| self.quantity(q, t);
            dynamics::equations(system, state, t, &mut value)
        };
        let mut equations = match equations {
            Ok(equations) => equations,
            Err(text) => {
                self.error(None, text, Some((i, t)));
                return false;
            }
        };
        let neq = equations.rhs.len();
        let nr = equations.reactions.ncols();
        // In an AnyMechStudy the muscles are known forces (none here: their passive parts are
        // not modelled), so only the reactions are unknown (the one-sided ones recruited).
        let nm = if self.recruits {
            equations.muscles.ncols()
        } else {
            0
        } + equations.one_sided.ncols();
        let recruits = dynamics::recruits_anything(&equations, self.recruits);
        let scale = equations.rhs.amax().max(1.0);
        let (reactions, activities) = if !recruits || nr >= neq {
            if nr + nm < neq || !recruits && nr < neq {
                self.error(
                    Some("OBJ1"),
                    "No solution found: There are fewer unknown forces (muscles and reactions) than dynamic equations.".to_owned(),
                    Some((i, t)),
                );
                return false;
            }
            let (reactions, residual) =
                linalg::solve_reactions(&equations.reactions, &equations.rhs);
            if residual > 1e-8 * scale {
                self.error(
                    None,
                    format!("No solution found: the reactions cannot balance the loads (residual {residual:e})."),
                    Some((i, t)),
                );
                return false;
            }
            // The reactions carry every load: the one-sided ones at zero.
            let reactions = equations.absorb_one_sided(&reactions, &[]);
            (reactions, DVector::zeros(equations.muscles.ncols()))
        } else {
            let settings = &system.settings;
            let mut solved = dynamics::recruit_equations(
                &equations,
                self.recruits,
                settings.criterion,
                settings.upper_bound,
                self.warm.as_ref(),
            );
            if matches!(solved, Err(recruit::RecruitError::Infeasible)) && settings.upper_bound {
                // Too weak: AnyBody warns and recruits by min/max without bounds for the step
                // (semantics §5).
                let unbounded = dynamics::recruit_equations(
                    &equations,
                    self.recruits,
                    system::Criterion::MinMax,
                    false,
                    None,
                );
                if unbounded.is_ok() {
                    self.message(
                        MessageSeverity::Warning,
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
                    return false;
                }
                Err(recruit::RecruitError::Infeasible) => {
                    self.error(
                        Some("OBJ.MCH.MUS4"),
                        "Muscle recruitment solver: infeasible problem with upper bounds"
                            .to_owned(),
                        Some((i, t)),
                    );
                    return false;
                }
                Err(recruit::RecruitError::Failed(status)) => {
                    self.error(
                        None,
                        format!("Muscle recruitment solver failed ({status})."),
                        Some((i, t)),
                    );
                    return false;
                }
            }
        };
        self.record_forces(&equations, &reactions, &activities);
        self.record_force_measures(state, &equations, &reactions, &activities);
        // The applied forces (semantics §1.6: AnyForce3D's RefFrameOutput.F; I: the moment
        // as RefFrameOutput.M, and an AnyForce's Fout).
        for (force, applied) in system.forces.iter().zip(&equations.applied) {
            match applied {
                dynamics::Applied::Wrench(f, m) => {
                    self.push(format!("{}.RefFrameOutput.F", force.name), vector_json(f));
                    self.push(format!("{}.RefFrameOutput.M", force.name), vector_json(m));
                }
                dynamics::Applied::Generalized(values) => {
                    self.push(format!("{}.Fout", force.name), json!(values));
                }
                // Choice (U), the reference names no outputs: the force on the slave
                // (global), where it acts, and the penetration volume.
                dynamics::Applied::Contact(touch) => {
                    self.push(format!("{}.Fout", force.name), vector_json(&touch.force));
                    self.push(
                        format!("{}.CenterOfPressure", force.name),
                        vector_json(&touch.point),
                    );
                    self.push(
                        format!("{}.PenetrationVolume", force.name),
                        json!(touch.volume),
                    );
                }
            }
        }
        // A ligament's Fin is the force on its length measure: negative, it resists
        // stretching (semantics §4.3); Fout is the same for a passive element (**I**).
        for (ligament, &tension) in system.ligaments.iter().zip(&equations.ligaments) {
            self.push(format!("{}.Fin", ligament.name), json!(0.0 - tension));
            self.push(format!("{}.Fout", ligament.name), json!(0.0 - tension));
        }
        true
    }

    /// Each `AnyForceMomentMeasure`'s `F` and `M` at this step ([`system::ForceMeasure`]).
    fn record_force_measures(
        &mut self,
        state: &State,
        equations: &dynamics::Equations,
        reactions: &DVector<f64>,
        activities: &DVector<f64>,
    ) {
        use system::{Body, ForcePart, Load};
        let system = self.system;
        for measure in &system.force_measures {
            let mut force = Vector3::zeros();
            let mut moment = Vector3::zeros();
            // The generalized force of the parts that act through the coordinates.
            let mut q = DVector::zeros(system.dof());
            for &part in &measure.parts {
                match part {
                    ForcePart::Applied(k) => {
                        match (&system.forces[k].load, &equations.applied[k]) {
                            (
                                Load::Force { frame, .. } | Load::Moment { frame, .. },
                                dynamics::Applied::Wrench(f, m),
                            ) if measure.bodies.contains(&system.frames[*frame].body) => {
                                let point = kin::frame_point(system, state, *frame).v;
                                force += f;
                                moment += m + point.cross(f);
                            }
                            (Load::Contact(contact), dynamics::Applied::Contact(touch)) => {
                                for (frame, sign) in contact.sides() {
                                    if measure.bodies.contains(&system.frames[frame].body) {
                                        force += touch.force * sign;
                                        moment += touch.point.cross(&(touch.force * sign));
                                    }
                                }
                            }
                            (
                                Load::Generalized { measure: kinds, .. },
                                dynamics::Applied::Generalized(amounts),
                            ) => {
                                if let Ok(components) = kin::measure(system, state, kinds) {
                                    for (component, amount) in components.iter().zip(amounts) {
                                        q.axpy(*amount, &component.s.g, 1.0);
                                    }
                                }
                            }
                            _ => {}
                        }
                    }
                    ForcePart::Constraint(_) | ForcePart::ReactionForce(_) => {
                        for (j, slot) in equations.slots.iter().enumerate() {
                            let owner = match *slot {
                                dynamics::Slot::Constraint(i, _) => ForcePart::Constraint(i),
                                dynamics::Slot::ReactionForce(i, _) => ForcePart::ReactionForce(i),
                            };
                            if owner == part {
                                q.axpy(reactions[j], &equations.reactions.column(j), 1.0);
                            }
                        }
                    }
                    ForcePart::Muscle(m) => {
                        for (j, &(owner, _, _)) in equations.owners.iter().enumerate() {
                            if owner == m {
                                q.axpy(activities[j], &equations.muscles.column(j), 1.0);
                            }
                        }
                        // A three-element muscle's passive pull: −Ft0 along ∇L, as the
                        // equations apply it.
                        let passive = equations.passive[m];
                        if passive != 0.0
                            && let Ok(length) =
                                dynamics::muscle_length(system, state, &system.muscles[m])
                        {
                            q.axpy(-passive, &length.g, 1.0);
                        }
                    }
                }
            }
            // Each segment's share: the force, and the moment about its origin taken to the
            // global origin; the ground takes the opposite of what the parts apply to the
            // segments.
            let share = |b: usize| {
                let f: Vector3<f64> = q.fixed_rows::<3>(6 * b).into();
                let m: Vector3<f64> = q.fixed_rows::<3>(6 * b + 3).into();
                (f, m + state.r[b].cross(&f))
            };
            for body in &measure.bodies {
                match *body {
                    Body::Segment(b) => {
                        let (f, m) = share(b);
                        force += f;
                        moment += m;
                    }
                    Body::Ground => {
                        for b in 0..system.segments.len() {
                            let (f, m) = share(b);
                            force -= f;
                            moment -= m;
                        }
                    }
                }
            }
            // The included segments' own weight and inertia forces, at their centres of mass.
            for body in &measure.bodies {
                let Body::Segment(b) = *body else {
                    continue;
                };
                let loads = dynamics::body_loads(system, state, b);
                let centre = state.r[b] + loads.arm;
                if measure.gravity {
                    force += loads.weight;
                    moment += centre.cross(&loads.weight);
                }
                if measure.inertia {
                    force += loads.inertia_force;
                    moment += centre.cross(&loads.inertia_force) + loads.inertia_moment;
                }
            }
            if let Some(frame) = measure.about {
                let point = kin::frame_point(system, state, frame).v;
                moment -= point.cross(&force);
            }
            self.push(format!("{}.F", measure.name), vector_json(&force));
            self.push(format!("{}.M", measure.name), vector_json(&moment));
        }
    }

    fn record_forces(
        &mut self,
        equations: &dynamics::Equations,
        reactions: &DVector<f64>,
        activities: &DVector<f64>,
    ) {
        let slots = &equations.slots;
        let system = self.system;
        let mut constraint_forces: Vec<Vec<f64>> = system
            .constraints
            .iter()
            .map(|c| vec![0.0; c.count()])
            .collect();
        let mut reaction_forces: Vec<Vec<f64>> = system
            .reaction_forces
            .iter()
            .map(|r| vec![0.0; r.active.len()])
            .collect();
        for (slot, &value) in slots.iter().zip(reactions.iter()) {
            match *slot {
                dynamics::Slot::Constraint(c, k) => constraint_forces[c][k] = value,
                dynamics::Slot::ReactionForce(r, k) => reaction_forces[r][k] = value,
            }
        }
        for (constraint, forces) in system.constraints.iter().zip(constraint_forces) {
            self.push(format!("{}.Fout", constraint.reaction_name), json!(forces));
        }
        for (force, values) in system.reaction_forces.iter().zip(reaction_forces) {
            self.push(format!("{}.Fout", force.name), json!(values));
        }
        let mut max_muscle: f64 = 0.0;
        let mut max_actuator: f64 = 0.0;
        let mut total_metabolic = 0.0;
        // Each muscle's activity per component: its columns' activities, a bilateral
        // actuator's second column counted negative.
        let mut per_muscle: Vec<Vec<f64>> = system
            .muscles
            .iter()
            .map(|m| match &m.path {
                system::Path::Measure { measure, .. } => vec![0.0; measure.dimension()],
                _ => vec![0.0],
            })
            .collect();
        for (&(m, component, direction), &a) in equations.owners.iter().zip(activities.iter()) {
            per_muscle[m][component] += direction * a;
        }
        for (k, muscle) in system.muscles.iter().enumerate() {
            let strength = equations.strengths[k];
            let values = &per_muscle[k];
            let name = &muscle.name;
            let largest = values.iter().fold(0.0_f64, |m, a| m.max(a.abs()));
            if muscle.is_muscle {
                max_muscle = max_muscle.max(largest);
            } else {
                max_actuator = max_actuator.max(largest);
            }
            if values.len() != 1 {
                // A force per component: vectors.
                let forces: Vec<f64> = values.iter().map(|a| a * strength).collect();
                self.push(format!("{name}.Fm"), json!(forces));
                self.push(format!("{name}.Ft"), json!(forces));
                self.push(format!("{name}.Activity"), json!(values));
                self.push(format!("{name}.Strength"), json!(strength));
                continue;
            }
            let activity = values[0];
            if let system::StrengthModel::ThreeElement { law, .. } = &muscle.model {
                let metabolic = self.three_element_outputs(
                    name,
                    law,
                    equations.lengths[k],
                    activity,
                    strength,
                    equations.passive[k],
                );
                total_metabolic += metabolic;
                continue;
            }
            let force = activity * strength;
            self.push(format!("{name}.Fm"), json!(force));
            self.push(format!("{name}.Ft"), json!(force));
            self.push(format!("{name}.Activity"), json!(activity));
            self.push(format!("{name}.Strength"), json!(strength));
            // Mechanical power of the muscle (positive when it shortens under load) and the
            // metabolic estimate with efficiencies 25 % concentric and −120 % eccentric
            // (semantics §4.2; **I** that the whole origin–insertion rate is the fibre's
            // for the simple model).
            let lengthening = equations.lengths[k].1;
            let power = -force * lengthening;
            let metabolic = metabolic_rate(power);
            if muscle.is_muscle {
                self.push(format!("{name}.Pmt"), json!(power));
                self.push(format!("{name}.Pmet"), json!(metabolic));
                total_metabolic += metabolic;
            }
            if matches!(muscle.model, system::StrengthModel::TwoElement { .. }) {
                let (lmt, lmt_dot) = equations.lengths[k];
                let state = muscle.state(lmt, lmt_dot, force);
                self.push(format!("{name}.Lm"), json!(state.lm));
                self.push(format!("{name}.Lt"), json!(state.lt));
                self.push(format!("{name}.LmDot"), json!(state.lm_dot));
                self.push(format!("{name}.Fp"), json!(0.0));
            }
        }
        self.last_max_activity = max_muscle;
        let study = &system.study_name;
        self.push(format!("{study}.MaxMuscleActivity"), json!(max_muscle));
        if system.muscles.iter().any(|m| m.is_muscle) {
            self.push(format!("{study}.Pmet"), json!(total_metabolic));
        }
        if system.muscles.iter().any(|m| !m.is_muscle) {
            self.push(
                format!("{study}.MaxRecruitedActuatorActivity"),
                json!(max_actuator),
            );
        }
    }

    /// The outputs of a three-element muscle recruited at `activity` (semantics §4.2 and
    /// [`hill`]): the tendon force is the passive pull plus activity × strength, and the
    /// elements are evaluated where the tendon carrying it has stretched to. Returns the
    /// metabolic estimate.
    fn three_element_outputs(
        &mut self,
        name: &str,
        law: &hill::ThreeElementLaw,
        (lmt, lmt_dot): (f64, f64),
        activity: f64,
        strength: f64,
        passive: f64,
    ) -> f64 {
        let ft = passive + activity * strength;
        let state = law.corrected(lmt, lmt_dot, ft);
        // The CE works at the unit's speed (the tendon's rate of stretch is not computed,
        // **I**); efficiencies as for the other muscles.
        let fibre_power = -state.fm * lmt_dot;
        let metabolic = metabolic_rate(fibre_power);
        for (member, value) in [
            ("Fm", state.fm),
            ("Ft", ft),
            ("Fp", state.fp),
            ("Activity", activity),
            ("CorrectedActivity", state.activity),
            ("Strength", strength),
            ("Ft0", passive),
            ("Ft0Grad", strength),
            ("Lm", state.lm),
            ("Lt", state.lt),
            ("LmDot", lmt_dot),
            ("PennationAngle", state.pennation),
            ("EPOTt", state.tendon_energy),
            ("EPOTp", state.parallel_energy),
            ("EPOTmt", state.tendon_energy + state.parallel_energy),
            ("Pm", fibre_power),
            ("Pmt", -ft * lmt_dot),
            ("Pmet", metabolic),
        ] {
            self.push(format!("{name}.{member}"), json!(value));
        }
        metabolic
    }
}
