//! Collection of a study's mechanical system from the model: the [`Collector`] walks the
//! study's members and reads each mechanical object into the [`MechSystem`]'s types. This
//! file holds the walk's state and the readers every concern shares (members, values,
//! references, timed quantities); each concern has its own file with its own
//! `impl Collector` block.

mod drivers;
mod forces;
mod frames;
mod joints;
mod measures;
mod muscles;
mod study;
mod surfaces;

use anyscript_model::catalog::Catalog;
use anyscript_model::datafile::DataFiles;
use anyscript_model::eval::{Evaluator, Value};
use anyscript_model::model::{Expr, ExprKind, FrameId, Model, ObjectId, ObjectKind};
use nalgebra::{Matrix3, Vector3};
use rustc_hash::{FxHashMap, FxHashSet};

use crate::outputs::Output;
use crate::system::{Axis, Criterion, MechSystem, Problem, Quantity, Settings};

fn default_settings() -> Settings {
    Settings {
        t_start: 0.0,
        t_end: 1.0,
        n_step: 100,
        t_array: None,
        gravity: Vector3::zeros(),
        criterion: Criterion::Polynomial { power: 3.0 },
        upper_bound: true,
        kinematic_tol: 1e-6,
        max_iteration: 100,
        over_determinate: false,
        force_dependent: false,
        force_dependent_kin: crate::system::ForceDependentSettings::default(),
    }
}

struct Collector<'a> {
    /// The model's data files (interpolation tables).
    data_files: &'a DataFiles,
    model: &'a Model,
    catalog: &'a Catalog,
    eval: Evaluator<'a>,
    visited: FxHashSet<ObjectId>,
    frame_index: FxHashMap<ObjectId, usize>,
    segment_index: FxHashMap<ObjectId, usize>,
    /// The `AnyForceMomentMeasure`s met, resolved once every force is collected.
    pending_measures: Vec<ObjectId>,
    /// The measures met as members of the study, reported once every segment is collected.
    reported_measures: Vec<ObjectId>,
    /// Whether the frames asked for now are points of a muscle's or ligament's path, which
    /// make no segment a member of the study (docs/mechanics.md §2.2).
    in_path: bool,
    /// The segments reached other than through a path: the study's members.
    members: FxHashSet<ObjectId>,
    /// The segments that only paths reach (found by a first walk), kept out of the system.
    frozen: FxHashSet<ObjectId>,
    /// The fixed frames of the path points on `frozen` segments, by object.
    frozen_frame_index: FxHashMap<ObjectId, usize>,
    system: MechSystem,
    /// The measures being built, outermost first: what [`Collector::measure_of`] checks for
    /// a measure built from itself.
    measures_open: Vec<ObjectId>,
}

/// The value of an `Axis`-like enumeration: `x`, `y`, `z` or 0, 1, 2.
fn axis_of(value: &Value) -> Option<Axis> {
    match value {
        Value::Number(x) if (0.0..=2.0).contains(x) && x.fract() == 0.0 => Some(*x as usize),
        _ => None,
    }
}

/// The numbers of a value (a number or an array of any shape), row by row.
pub(crate) fn numbers(value: &Value) -> Option<Vec<f64>> {
    let mut out = Vec::new();
    anyscript_model::eval::flatten(value, &mut out).then_some(out)
}

fn vec3(value: &Value) -> Option<Vector3<f64>> {
    match value.shape()?.as_slice() {
        [3] => numbers(value).map(|n| Vector3::new(n[0], n[1], n[2])),
        _ => None,
    }
}

/// A matrix written row by row (`{{1,0,0},{0,1,0},{0,0,1}}`), as AnyScript writes them.
fn mat3(value: &Value) -> Option<Matrix3<f64>> {
    match value.shape()?.as_slice() {
        [3, 3] => numbers(value).map(|n| Matrix3::from_row_slice(&n)),
        _ => None,
    }
}

/// The rotation nearest to `m` (polar decomposition). AnyBody uses only the directions of a
/// frame's axes (docs/mechanics.md §1.2: a scaled rotation in `Demo.SliderCrank3D.any`); **U** whether
/// it warns.
fn orthonormal(m: &Matrix3<f64>) -> Matrix3<f64> {
    let svd = m.svd(true, true);
    match (svd.u, svd.v_t) {
        (Some(u), Some(v_t)) => {
            let r = u * v_t;
            if r.determinant() < 0.0 {
                let mut u = u;
                u.column_mut(2).neg_mut();
                u * v_t
            } else {
                r
            }
        }
        _ => Matrix3::identity(),
    }
}

/// The joint whose built-in `Linear` measure the reference `id` names
/// (`AnyKinLinear &lin = Main.Model.KneeJoint.Linear;`): a measure every joint has, which the
/// model never writes out, so the reference has no object to lead to.
pub(crate) fn joint_linear_reference(
    model: &Model,
    catalog: &Catalog,
    id: ObjectId,
) -> Option<ObjectId> {
    let object = model.object(id);
    if object.kind != ObjectKind::Reference {
        return None;
    }
    let site = object.values.first()?;
    let ExprKind::Path { dots, segments } = &site.expr_unplaced().kind else {
        return None;
    };
    let (last, owner) = segments.split_last()?;
    if last.name != "Linear" || owner.is_empty() {
        return None;
    }
    match model.resolve(site.frame, *dots, owner, catalog) {
        anyscript_model::model::Resolution::Object(joint)
            if catalog.is_subclass_of(&model.object(joint).class, "AnyJoint") =>
        {
            Some(joint)
        }
        _ => None,
    }
}

/// Resolves a path as the run-time expressions read it: as [`Model::resolve`], except that
/// `lin.Pos`, where `lin` refers to a joint's built-in `Linear` measure, is that measure's
/// member (with the reference standing for the measure).
pub(crate) fn resolve_state(
    model: &Model,
    catalog: &Catalog,
    frame: FrameId,
    dots: u32,
    segments: &[anyscript_model::model::Segment],
) -> anyscript_model::model::Resolution {
    let resolution = model.resolve(frame, dots, segments, catalog);
    if let Some(tree) = output_tree_path(model, catalog, frame, dots, segments, &resolution) {
        return resolve_state(model, catalog, frame, dots, &tree);
    }
    if let anyscript_model::model::Resolution::Unverified { owner, .. } = resolution
        && let [.., last] = segments
        && matches!(last.name.as_str(), "Pos" | "Vel" | "Acc")
        && joint_linear_reference(model, catalog, owner).is_some()
        && model.resolve_path_inner(frame, dots, &segments[..segments.len() - 1], catalog, false)
            == anyscript_model::model::Resolution::Object(owner)
    {
        return anyscript_model::model::Resolution::Member {
            owner,
            name: last.name.clone(),
            ty: "AnyVector".to_owned(),
        };
    }
    // The time of a built-in sub-object (`Joint.Linear.t`: AMMR's posture prediction reads
    // the hand joint's), which has the time member as every object has: the catalog lists no
    // members of members, so the model leaves the path unverified.
    if let anyscript_model::model::Resolution::Unverified {
        owner,
        segment: None,
    } = resolution
        && let [prefix @ .., last] = segments
        && last.name == "t"
        && let anyscript_model::model::Resolution::Member { ty, .. } =
            model.resolve(frame, dots, prefix, catalog)
        && catalog.canonical_class(&ty).is_some()
    {
        return anyscript_model::model::Resolution::Member {
            owner,
            name: last.name.clone(),
            ty: "AnyVar".to_owned(),
        };
    }
    // A joint's or driver's reactions, `Joint.Constraints.Reaction.Fout` and
    // `Driver.Reaction.Fout`: the reaction object is built in, and an object of the model only
    // where the model sets one of its members, so the path is read as that output of the
    // joint or driver.
    if !matches!(resolution, anyscript_model::model::Resolution::Object(_)) {
        for (class, path) in REACTIONS {
            let written = path.split('.').count();
            if segments.len() <= written {
                continue;
            }
            let (prefix, tail) = segments.split_at(segments.len() - written);
            if tail.iter().map(|s| s.name.as_str()).ne(path.split('.')) {
                continue;
            }
            if let anyscript_model::model::Resolution::Object(owner) =
                model.resolve(frame, dots, prefix, catalog)
                && let Some(owner) = model.follow(owner, catalog)
                && catalog.is_subclass_of(&model.object(owner).class, class)
            {
                return anyscript_model::model::Resolution::Member {
                    owner,
                    name: path.to_owned(),
                    ty: "AnyVector".to_owned(),
                };
            }
        }
    }
    resolution
}

/// A path into a study's `Output` tree, as AnyBody names the series of a run
/// (`Study.Output.Model.Drivers.ElbowMotion.Pos`, `Study.Output.MaxMuscleActivity`), written
/// as the path of the object it mirrors: the tree holds, under `Output`, the study's own
/// outputs and its members (the `AnyFolder &Model = .ArmModel;` reference) with the objects
/// under them, so dropping `Output` from the path names the same value.
fn output_tree_path(
    model: &Model,
    catalog: &Catalog,
    frame: FrameId,
    dots: u32,
    segments: &[anyscript_model::model::Segment],
    resolution: &anyscript_model::model::Resolution,
) -> Option<Vec<anyscript_model::model::Segment>> {
    if matches!(resolution, anyscript_model::model::Resolution::Object(_)) {
        return None;
    }
    let at = segments.iter().position(|s| s.name == "Output")?;
    if at + 1 >= segments.len() {
        return None;
    }
    if at == 0 {
        // `Output.Model...` alone names no study to read it in.
        return None;
    }
    let study = match model.resolve(frame, dots, &segments[..at], catalog) {
        anyscript_model::model::Resolution::Object(id) => model.follow(id, catalog)?,
        _ => return None,
    };
    if !catalog.is_subclass_of(&model.object(study).class, "AnyKinStudy") {
        return None;
    }
    let mut tree = segments[..at].to_vec();
    let rest = &segments[at + 1..];
    // The time is the tree's abscissa: `Output.Abscissa.t` is the study's `t`.
    let rest = match rest {
        [abscissa, t] if abscissa.name == "Abscissa" && t.name == "t" => &rest[1..],
        _ => rest,
    };
    tree.extend(rest.iter().cloned());
    Some(tree)
}

/// The built-in paths of the reaction forces of a joint and of a driver (or any kinematic
/// equation), whose `Fout` the run records.
const REACTIONS: [(&str, &str); 2] = [
    ("AnyJoint", "Constraints.Reaction.Fout"),
    ("AnyKinEq", "Reaction.Fout"),
];

/// What a run-time output member names: a kinematic measure's `Pos` or `Vel` (`lin.Pos` in a
/// spring's force), a segment's `r`, `rDot`, `rDDot`, `omega`, `omegaDot`, `Axes`, `Ekin` or
/// `Epot`, a node's `r`, `rDot` or `rDDot`, or a study's `MaxMuscleActivity` (in an `AnyOutputFun`).
pub(crate) fn state_output(
    model: &Model,
    catalog: &Catalog,
    resolution: &anyscript_model::model::Resolution,
) -> Option<(ObjectId, String)> {
    let anyscript_model::model::Resolution::Member { owner, name, .. } = resolution else {
        return None;
    };
    if joint_linear_reference(model, catalog, *owner).is_some() {
        // The reference stands for the joint's `Linear` measure ([`resolve_state`]).
        return matches!(name.as_str(), "Pos" | "Vel" | "Acc").then(|| (*owner, name.clone()));
    }
    let owner = model.follow(*owner, catalog)?;
    let class = &model.object(owner).class;
    let is = |ancestor: &str| catalog.is_subclass_of(class, ancestor);
    let among = |outputs: &[Output]| outputs.iter().any(|output| output.name() == name);
    let known = if REACTIONS
        .iter()
        .any(|(class, path)| is(class) && name == path)
    {
        true
    } else if is("AnySeg") {
        among(&Output::SEGMENT)
    } else if is("AnyRefNode") {
        [Output::R, Output::RDot, Output::RDDot]
            .iter()
            .any(|output| output.name() == name)
    } else if is("AnyRecruitedForce") {
        // What inverse dynamics gives of a muscle or actuator at each step (a study's
        // `Pmet_total = r.Ham.Pmet + ...;` for an output function); the class's other
        // outputs (`FatigueCapacity`, `Pt`) are run outputs too, which the run says it does
        // not compute rather than leave their readers unknown in silence.
        among(&Output::MUSCLE)
            || catalog.member(class, name).is_some_and(|found| {
                found.member.kind == anyscript_model::catalog::MemberKind::Output
            })
    } else if is("AnyLigament") {
        // A ligament is a length measure with a force on it.
        among(&[Output::Pos, Output::Vel, Output::Fin, Output::Fout])
    } else if is("AnyKinMeasure") {
        // Joints and drivers are measures too.
        among(&Output::MOTION)
    } else if is("AnyForceBase") {
        // A reaction's (`Driver.Reaction.Fout`, `Joint.Constraints.Reaction.Fout`) and an
        // applied generalized force's output.
        name == Output::Fout.name()
    } else if is("AnyKinStudy") {
        among(&Output::STUDY)
    } else {
        false
    };
    known.then(|| (owner, name.clone()))
}

/// Whether an expression varies during a run: it names the time `t` or a kinematic measure's
/// `Pos` or `Vel` (directly or through the objects it refers to).
pub(crate) fn varies(model: &Model, catalog: &Catalog, expr: &Expr, frame: FrameId) -> bool {
    fn walk(model: &Model, catalog: &Catalog, expr: &Expr, frame: FrameId, depth: usize) -> bool {
        if depth > 32 {
            return false;
        }
        let recurse = |e: &Expr| walk(model, catalog, e, frame, depth + 1);
        match &expr.kind {
            ExprKind::Path { dots, segments } => {
                if *dots == 0 && segments.len() == 1 && segments[0].name == "t" {
                    return true;
                }
                match resolve_state(model, catalog, frame, *dots, segments) {
                    anyscript_model::model::Resolution::Object(id) => {
                        match Evaluator::winning_site(model, id) {
                            Some(site) => {
                                walk(model, catalog, site.expr_unplaced(), site.frame, depth + 1)
                            }
                            None => false,
                        }
                    }
                    ref resolution @ anyscript_model::model::Resolution::Member {
                        ref name, ..
                    } => name == "t" || state_output(model, catalog, resolution).is_some(),
                    anyscript_model::model::Resolution::Global(name) => name == "t",
                    _ => false,
                }
            }
            ExprKind::Array(items) => items.iter().any(recurse),
            ExprKind::Unary(_, inner) | ExprKind::Transpose(inner) => recurse(inner),
            ExprKind::Binary(_, a, b) | ExprKind::Index(a, b) => recurse(a) || recurse(b),
            ExprKind::Call(_, args) => args.iter().any(recurse),
            _ => false,
        }
    }
    walk(model, catalog, expr, frame, 0)
}

impl MechSystem {
    /// Collects the system of `study` (an `AnyKinStudy` or derived).
    pub fn collect(
        model: &Model,
        catalog: &Catalog,
        data_files: &DataFiles,
        study: ObjectId,
    ) -> MechSystem {
        Self::collect_with(
            model,
            catalog,
            data_files,
            study,
            Evaluator::new(model, catalog).with_data_files(data_files),
        )
    }

    /// [`Self::collect`] with the values `eval` gives (a design study's variables set).
    ///
    /// A segment that only muscle and ligament paths reach is no member of the study
    /// (docs/mechanics.md §2.2): the walk cannot tell until it has met every joint and driver,
    /// so when the first walk finds such segments, a second one keeps them out and fixes the
    /// paths' points on them where they were loaded. A study without them is walked once.
    pub fn collect_with<'a>(
        model: &'a Model,
        catalog: &'a Catalog,
        data_files: &'a DataFiles,
        study: ObjectId,
        eval: Evaluator<'a>,
    ) -> MechSystem {
        let first = Collector::walk(
            model,
            catalog,
            data_files,
            study,
            eval,
            FxHashSet::default(),
        );
        let outside = first.segments_only_paths_reach();
        if outside.is_empty() {
            return first.finish();
        }
        let names: Vec<(ObjectId, String)> = outside
            .iter()
            .map(|&id| (id, model.absolute_name(id)))
            .collect();
        let frozen = outside.into_iter().collect();
        let mut second = Collector::walk(model, catalog, data_files, study, first.eval, frozen);
        second.system.outside_segments = names;
        second.finish()
    }
}

impl<'a> Collector<'a> {
    /// Walks the study's members into a new collector; the segments in `frozen` are kept out
    /// of the system, the path points on them fixed where they were loaded.
    fn walk(
        model: &'a Model,
        catalog: &'a Catalog,
        data_files: &'a DataFiles,
        study: ObjectId,
        eval: Evaluator<'a>,
        frozen: FxHashSet<ObjectId>,
    ) -> Self {
        let mut collector = Collector {
            model,
            catalog,
            data_files,
            eval,
            visited: FxHashSet::default(),
            frame_index: FxHashMap::default(),
            segment_index: FxHashMap::default(),
            pending_measures: Vec::new(),
            reported_measures: Vec::new(),
            in_path: false,
            members: FxHashSet::default(),
            frozen,
            frozen_frame_index: FxHashMap::default(),
            measures_open: Vec::new(),
            system: MechSystem {
                study,
                study_name: model.absolute_name(study),
                segments: Vec::new(),
                frames: Vec::new(),
                output_frames: Vec::new(),
                constraints: Vec::new(),
                reaction_forces: Vec::new(),
                forces: Vec::new(),
                muscles: Vec::new(),
                measures: Vec::new(),
                ligaments: Vec::new(),
                functions: FxHashMap::default(),
                state_measures: FxHashMap::default(),
                state_refs: Vec::new(),
                output_funs: Vec::new(),
                force_measures: Vec::new(),
                not_computed: Vec::new(),
                unsupported_loads: Vec::new(),
                outside_segments: Vec::new(),
                wrap_slots: 0,
                wrapped_strings: Vec::new(),
                settings: default_settings(),
                problems: Vec::new(),
            },
        };
        collector.system.settings = collector.settings(study);
        collector.visited.insert(study);
        collector.exclude(study);
        for &child in &model.object(study).children {
            collector.visit(child);
        }
        collector.study_variables(study);
        collector
    }

    /// The segments of the walk that nothing but muscle and ligament paths reached, in the
    /// order they were met.
    fn segments_only_paths_reach(&self) -> Vec<ObjectId> {
        self.system
            .segments
            .iter()
            .map(|segment| segment.object)
            .filter(|id| !self.members.contains(id))
            .collect()
    }

    /// What the walk leaves to the end: the nodes the expressions read, the measures reported
    /// and the force measures, once every segment and force is known.
    fn finish(mut self) -> MechSystem {
        self.nodes_read();
        self.report_measures();
        self.force_measures();
        self.system
    }
}

impl Collector<'_> {
    /// The objects (or, for members without one, the absolute names) that a member holding
    /// pointers points at: `IncludeForces = {&.Constraints.Reaction, &.Muscle};`, or one
    /// pointer (`RefPoint = &.Node;`), also through `arrcat` and the searches (AMMR's leg
    /// moments: `arrcat(ObjSearch("..Mus.*", "AnyMuscle"), pArrJntReactions)`). Empty when the
    /// member is not set; `None` when it is set to something else.
    fn pointers(&mut self, id: ObjectId, member: &str) -> Option<Vec<(Option<ObjectId>, String)>> {
        let Some(site) = self
            .member(id, member)
            .and_then(|member| Evaluator::winning_site(self.model, member))
            .cloned()
        else {
            return Some(Vec::new());
        };
        let mut out = Vec::new();
        self.pointed(site.expr_unplaced(), site.frame, 0, &mut out)?;
        Some(out)
    }

    /// What `expr` points at, into `out`: pointers (`&.Muscle`), arrays of them, the pointer
    /// variables that hold them (`AnyObjectPtr List = {&.A, &.B};`), `arrcat` of any of these,
    /// and the objects a search (`ObjSearch`, `ObjSearchRecursive`) finds; `None` for anything
    /// else. The pointers are walked as written, not evaluated, since a pointer to a member
    /// with no object of its own (`&.Jnt.Constraints.Reaction`) has no value.
    fn pointed(
        &mut self,
        expr: &Expr,
        frame: FrameId,
        depth: usize,
        out: &mut Vec<(Option<ObjectId>, String)>,
    ) -> Option<()> {
        if depth > 16 {
            return None;
        }
        match &expr.kind {
            ExprKind::Array(items) => {
                for item in items {
                    self.pointed(item, frame, depth + 1, out)?;
                }
                Some(())
            }
            ExprKind::Pointer(inner) => {
                let name = self.path_name(inner, frame)?;
                let object = match &inner.kind {
                    ExprKind::Path { dots, segments } => {
                        match self.model.resolve(frame, *dots, segments, self.catalog) {
                            anyscript_model::model::Resolution::Object(object) => {
                                self.model.follow(object, self.catalog)
                            }
                            _ => None,
                        }
                    }
                    _ => None,
                };
                out.push((object, name));
                Some(())
            }
            ExprKind::Path { dots, segments } => {
                let anyscript_model::model::Resolution::Object(object) =
                    self.model.resolve(frame, *dots, segments, self.catalog)
                else {
                    return None;
                };
                let object = self.model.follow(object, self.catalog)?;
                let site = Evaluator::winning_site(self.model, object)?.clone();
                self.pointed(site.expr_unplaced(), site.frame, depth + 1, out)
            }
            ExprKind::Call(callee, args) => {
                let ExprKind::Path { dots: 0, segments } = &callee.kind else {
                    return None;
                };
                let [function] = segments.as_slice() else {
                    return None;
                };
                match function.name.as_str() {
                    "arrcat" => {
                        for arg in args {
                            self.pointed(arg, frame, depth + 1, out)?;
                        }
                        Some(())
                    }
                    "ObjSearch" | "ObjSearchRecursive" => {
                        let found = match self.eval.eval(expr, frame) {
                            Value::Array(items) => items,
                            single @ Value::Pointer(_) => vec![single],
                            _ => return None,
                        };
                        for item in found {
                            let Value::Pointer(target) = item else {
                                return None;
                            };
                            out.push((
                                self.model.follow(target, self.catalog),
                                self.model.absolute_name(target),
                            ));
                        }
                        Some(())
                    }
                    _ => None,
                }
            }
            _ => None,
        }
    }

    /// The absolute name a reference points at, also when that is a member of a built-in
    /// class with no object of its own.
    fn reference_name(&self, reference: ObjectId) -> Option<String> {
        let site = Evaluator::winning_site(self.model, reference)?;
        self.path_name(site.expr_unplaced(), site.frame)
    }

    /// The absolute name a path (or a pointer to one) read in `frame` names, also when it
    /// ends in members with no objects.
    fn path_name(&self, expr: &Expr, frame: FrameId) -> Option<String> {
        let inner = match &expr.kind {
            ExprKind::Pointer(inner) => inner.as_ref(),
            _ => expr,
        };
        let ExprKind::Path { dots, segments } = &inner.kind else {
            return None;
        };
        // The longest part of the path that names an object, and the member names after it
        // (`Constraints.Reaction` of a joint are members with no objects).
        (1..=segments.len()).rev().find_map(|known| {
            let anyscript_model::model::Resolution::Object(id) =
                self.model
                    .resolve(frame, *dots, &segments[..known], self.catalog)
            else {
                return None;
            };
            let mut name = self.model.absolute_name(id);
            for segment in &segments[known..] {
                name.push('.');
                name.push_str(&segment.name);
            }
            Some(name)
        })
    }

    fn problem(&mut self, object: ObjectId, message: String) {
        let problem = Problem { object, message };
        if !self.system.problems.contains(&problem) {
            self.system.problems.push(problem);
        }
    }

    fn class(&self, id: ObjectId) -> String {
        let class = &self.model.object(id).class;
        match self.catalog.canonical_class(class) {
            Some((info, _)) => info.name.clone(),
            None => class.to_string(),
        }
    }

    fn is(&self, id: ObjectId, ancestor: &str) -> bool {
        self.catalog
            .is_subclass_of(&self.model.object(id).class, ancestor)
    }

    /// The child `name` of `id`, following a dotted path (`Constraints.Reaction.Type`).
    /// Whether the member at `path` of `id` is assigned in the model.
    fn assigned(&self, id: ObjectId, path: &str) -> bool {
        self.member(id, path)
            .is_some_and(|m| !self.model.object(m).values.is_empty())
    }

    /// The first of `names` (a member and its old spellings) that `id` assigns.
    fn first_assigned<'n>(&self, id: ObjectId, names: &[&'n str]) -> Option<&'n str> {
        names.iter().copied().find(|name| self.assigned(id, name))
    }

    fn member(&self, id: ObjectId, path: &str) -> Option<ObjectId> {
        let mut current = id;
        for name in path.split('.') {
            let target = self.model.follow(current, self.catalog)?;
            current = self.model.child(target, name)?;
        }
        Some(current)
    }

    /// The value of member `path` of `id`; `None` when the model does not set it, `Some(Unknown)`
    /// when it does but the value is not known at load time.
    fn value(&mut self, id: ObjectId, path: &str) -> Option<Value> {
        let member = self.member(id, path)?;
        if self.model.object(member).values.is_empty() {
            return None;
        }
        Some(self.eval.object_value(member))
    }

    /// What the value of member `path` of `id` points to, item by item (one pointer or a list
    /// of them, written out or made by a search such as `ObjSearchRecursive`), references
    /// followed; `None` for an item that is no pointer to an object. `None` when the model
    /// does not set the member.
    fn pointed_values(&mut self, id: ObjectId, path: &str) -> Option<Vec<Option<ObjectId>>> {
        let items = match self.value(id, path)? {
            Value::Array(items) => items,
            single => vec![single],
        };
        Some(
            items
                .into_iter()
                .map(|item| match item {
                    Value::Pointer(target) => self.model.follow(target, self.catalog),
                    _ => None,
                })
                .collect(),
        )
    }

    /// The identifier a member is set to (`Type = MR_Quadratic;`), or each identifier of a
    /// list (`{Hard, Soft}`).
    fn identifiers(&mut self, id: ObjectId, path: &str) -> Option<Vec<String>> {
        let member = self.member(id, path)?;
        self.identifiers_of(member, 0)
    }

    /// The identifiers an object is set to, following a value that names another member
    /// (`Type = MasterCriterion.Type;`) and choosing by the load-time condition of an
    /// `iffun` (`Type = iffun(eqfun(.DirectionOfForce, 1), NonNegative, NonPositive);`, as
    /// AMMR's support actuators); `None` when that member is left at its default.
    fn identifiers_of(&mut self, member: ObjectId, depth: usize) -> Option<Vec<String>> {
        if depth > 16 {
            return None;
        }
        let site = Evaluator::winning_site(self.model, member)?.clone();
        let mut out = Vec::new();
        self.names(site.expr_unplaced(), site.frame, depth, &mut out)
            .then_some(out)
    }

    /// The identifiers `expr` (read in `frame`) names, into `out`; false when it is no
    /// identifier, list of them, reference to them or `iffun` choosing between them.
    fn names(&mut self, expr: &Expr, frame: FrameId, depth: usize, out: &mut Vec<String>) -> bool {
        if depth > 16 {
            return false;
        }
        match &expr.kind {
            ExprKind::Path { dots: 0, segments } if segments.len() == 1 => {
                out.push(segments[0].name.clone());
                true
            }
            ExprKind::Path { dots, segments } => {
                match self.model.resolve(frame, *dots, segments, self.catalog) {
                    anyscript_model::model::Resolution::Object(target) => {
                        match self.identifiers_of(target, depth + 1) {
                            Some(names) => {
                                out.extend(names);
                                true
                            }
                            None => false,
                        }
                    }
                    _ => false,
                }
            }
            ExprKind::Array(items) => items
                .iter()
                .all(|item| self.names(item, frame, depth + 1, out)),
            ExprKind::Call(callee, args) if args.len() == 3 => {
                let is_iffun = matches!(&callee.kind, ExprKind::Path { dots: 0, segments }
                    if segments.len() == 1 && segments[0].name == "iffun");
                if !is_iffun {
                    return false;
                }
                match self.eval.eval(&args[0], frame) {
                    Value::Number(condition) => {
                        let chosen = if condition != 0.0 { &args[1] } else { &args[2] };
                        self.names(chosen, frame, depth + 1, out)
                    }
                    _ => false,
                }
            }
            _ => false,
        }
    }

    /// Whether the member at `path` is set to another object's member that the model leaves at
    /// its built-in default (`Power = MasterCriterion.Power;` with the master's unset): then
    /// the default applies.
    fn names_a_default(&self, id: ObjectId, path: &str) -> bool {
        let Some(member) = self.member(id, path) else {
            return false;
        };
        let mut current = member;
        for _ in 0..16 {
            let Some(site) = Evaluator::winning_site(self.model, current) else {
                return false;
            };
            let ExprKind::Path { dots, segments } = &site.expr_unplaced().kind else {
                return false;
            };
            match self
                .model
                .resolve(site.frame, *dots, segments, self.catalog)
            {
                anyscript_model::model::Resolution::Member { .. } => return true,
                anyscript_model::model::Resolution::Object(target)
                    if self.model.object(target).values.is_empty() =>
                {
                    return true;
                }
                anyscript_model::model::Resolution::Object(target) => current = target,
                _ => return false,
            }
        }
        false
    }

    fn number_or(&mut self, id: ObjectId, path: &str, default: f64) -> f64 {
        match self.value(id, path) {
            None => default,
            Some(Value::Number(x)) => x,
            Some(_) if self.names_a_default(id, path) => default,
            Some(_) => {
                let name = self.model.absolute_name(id);
                self.problem(
                    id,
                    format!("{name}.{path} : the value must be a number known at load time"),
                );
                default
            }
        }
    }

    fn vec3_or(&mut self, id: ObjectId, path: &str, default: Vector3<f64>) -> Vector3<f64> {
        match self.value(id, path) {
            None => default,
            Some(value) => match vec3(&value) {
                Some(v) => v,
                None => {
                    let name = self.model.absolute_name(id);
                    self.problem(
                        id,
                        format!("{name}.{path} : expected a 3-vector known at load time"),
                    );
                    default
                }
            },
        }
    }

    fn mat3_or(&mut self, id: ObjectId, path: &str) -> Matrix3<f64> {
        match self.value(id, path) {
            None => Matrix3::identity(),
            Some(value) => match mat3(&value) {
                Some(m) => orthonormal(&m),
                None => {
                    let name = self.model.absolute_name(id);
                    self.problem(
                        id,
                        format!("{name}.{path} : expected a 3x3 matrix known at load time"),
                    );
                    Matrix3::identity()
                }
            },
        }
    }

    /// A vector member (`DriverPos = {0.1, 0.2};`), `None` when not set.
    fn vector(&mut self, id: ObjectId, path: &str) -> Option<Vec<f64>> {
        let value = self.value(id, path)?;
        match numbers(&value) {
            Some(v) => Some(v),
            None => {
                let name = self.model.absolute_name(id);
                self.problem(
                    id,
                    format!("{name}.{path} : the value must be known at load time"),
                );
                None
            }
        }
    }

    /// Member `path` of `id` as an expression of time or the state (its interpolation
    /// functions prepared); `None` when it is unset or does not vary.
    fn timed(&mut self, id: ObjectId, path: &str) -> Option<Quantity> {
        let member = self.member(id, path)?;
        let site = Evaluator::winning_site(self.model, member)?.clone();
        if !varies(self.model, self.catalog, site.expr_unplaced(), site.frame) {
            return None;
        }
        self.collect_functions(site.expr_unplaced(), site.frame, 0);
        Some(Quantity::Timed {
            expr: site.expr_unplaced().clone(),
            frame: site.frame,
        })
    }

    /// A value that may depend on time.
    fn quantity(&mut self, id: ObjectId, path: &str, size: usize) -> Quantity {
        if let Some(timed) = self.timed(id, path) {
            return timed;
        }
        let Some(member) = self.member(id, path) else {
            return Quantity::Constant(vec![0.0; size]);
        };
        if Evaluator::winning_site(self.model, member).is_none() {
            return Quantity::Constant(vec![0.0; size]);
        }
        let value = self.eval.object_value(member);
        match numbers(&value) {
            Some(v) if v.len() == size => Quantity::Constant(v),
            _ => {
                let name = self.model.absolute_name(id);
                self.problem(
                    id,
                    format!(
                        "{name}.{path} : expected {size} numbers known at load time, got {}",
                        value.describe()
                    ),
                );
                Quantity::Constant(vec![0.0; size])
            }
        }
    }

    /// Prepares the interpolation functions an expression calls, directly or through the
    /// objects it names.
    fn collect_functions(&mut self, expr: &Expr, frame: FrameId, depth: usize) {
        if depth > 32 {
            return;
        }
        match &expr.kind {
            ExprKind::Path { dots, segments } => {
                let resolution = resolve_state(self.model, self.catalog, frame, *dots, segments);
                if let Some((owner, member)) = state_output(self.model, self.catalog, &resolution) {
                    if Output::MOTION.iter().any(|output| output.name() == member)
                        && !self.system.state_measures.contains_key(&owner)
                    {
                        // Computed from the state where the engine can (a spring's load
                        // reads it before the step records it); otherwise the step's recorded
                        // series is read, and a measure it cannot evaluate is no failure of
                        // the run.
                        let problems = self.system.problems.len();
                        match self.measure_of(owner) {
                            Some(measure) => {
                                self.system.state_measures.insert(owner, measure);
                            }
                            None => self.system.problems.truncate(problems),
                        }
                    }
                    if !self.system.state_refs.contains(&(owner, member.clone())) {
                        self.system.state_refs.push((owner, member));
                    }
                } else if let anyscript_model::model::Resolution::Object(id) = resolution
                    && let Some(site) = Evaluator::winning_site(self.model, id).cloned()
                {
                    self.collect_functions(site.expr_unplaced(), site.frame, depth + 1);
                }
            }
            ExprKind::Array(items) => {
                for item in items {
                    self.collect_functions(item, frame, depth + 1);
                }
            }
            ExprKind::Unary(_, inner) | ExprKind::Transpose(inner) => {
                self.collect_functions(inner, frame, depth + 1);
            }
            ExprKind::Binary(_, a, b) | ExprKind::Index(a, b) => {
                self.collect_functions(a, frame, depth + 1);
                self.collect_functions(b, frame, depth + 1);
            }
            ExprKind::Call(callee, args) => {
                if let ExprKind::Path { dots, segments } = &callee.kind
                    && let anyscript_model::model::Resolution::Object(id) =
                        self.model.resolve(frame, *dots, segments, self.catalog)
                    && let Some(id) = self.model.follow(id, self.catalog)
                    && self.class(id) == "AnyFunInterpol"
                    && !self.system.functions.contains_key(&id)
                {
                    match self.interpolation_of(id) {
                        Ok(data) => {
                            self.system.functions.insert(id, data);
                        }
                        Err(text) => self.problem(id, text),
                    }
                }
                for arg in args {
                    self.collect_functions(arg, frame, depth + 1);
                }
            }
            _ => {}
        }
    }

    fn short_name(&self, id: ObjectId) -> String {
        self.model.object(id).name.to_string()
    }

    /// The reference and declared children of `id` whose (followed) class derives from
    /// `ancestor`, in declaration order, as their targets.
    fn inputs(&self, id: ObjectId, ancestor: &str) -> Vec<ObjectId> {
        let mut out = Vec::new();
        for &child in &self.model.object(id).children {
            let object = self.model.object(child);
            let target = match object.kind {
                ObjectKind::Reference => match self.model.follow(child, self.catalog) {
                    Some(target) => target,
                    None => continue,
                },
                ObjectKind::Declared => child,
                _ => continue,
            };
            if self.is(target, ancestor) {
                out.push(target);
            }
        }
        out
    }

    /// A matrix member written row by row (`A = {{0, 1}, {0, 2}};`), each row of numbers.
    fn rows(&mut self, id: ObjectId, path: &str) -> Option<Vec<Vec<f64>>> {
        match self.value(id, path)? {
            Value::Array(rows) if rows.iter().all(|r| matches!(r, Value::Array(_))) => {
                rows.iter().map(numbers).collect()
            }
            value => numbers(&value).map(|row| vec![row]),
        }
    }
}

/// A path expression as written (`..Leg.R1`), for messages.
fn describe_path(expr: &Expr) -> String {
    match &expr.kind {
        ExprKind::Path { dots, segments } => super::path_text(*dots, segments),
        _ => "(not a name)".to_owned(),
    }
}
