//! Kinematic measures (linear, rotational, combined, markers) as [`Measure`]s.

use anyscript_model::eval::Value;
use anyscript_model::model::{ObjectId, ObjectKind};

use super::{Collector, joint_linear_reference};
use crate::system::{LinearRef, Measure, Path, RotationKind, RowWeights};
use crate::wave::{SquareWave, ThresholdWave, Transition};

/// The most measures one measure may be built from, one inside the other (organizers of
/// organizers, combinations of combinations). Models nest a few; the bound keeps a chain
/// written by mistake (or a generated one) from exhausting the stack.
const MAX_MEASURE_NESTING: usize = 64;

impl Collector<'_> {
    /// The measure an object stands for. A measure built from itself, directly or through
    /// others (`AnyKinMeasureOrg Loop = { AnyKinMeasure &m = .Loop; };`), is a problem of the
    /// model, and so is a nesting past [`MAX_MEASURE_NESTING`].
    pub(super) fn measure_of(&mut self, id: ObjectId) -> Option<Measure> {
        if self.measures_open.contains(&id) {
            let name = self.model.absolute_name(id);
            self.problem(
                id,
                format!("{name} : the measure is built from itself (through its own measures)"),
            );
            return None;
        }
        if self.measures_open.len() >= MAX_MEASURE_NESTING {
            let name = self.model.absolute_name(id);
            self.problem(
                id,
                format!("{name} : measures are nested more than {MAX_MEASURE_NESTING} deep here"),
            );
            return None;
        }
        self.measures_open.push(id);
        let measure = self.measure_built(id);
        self.measures_open.pop();
        measure
    }

    /// [`Self::measure_of`] once `id` is known not to be open already.
    fn measure_built(&mut self, id: ObjectId) -> Option<Measure> {
        if let Some(joint) = joint_linear_reference(self.model, self.catalog, id) {
            return self.joint_linear(joint);
        }
        let name = self.model.absolute_name(id);
        if self.is(id, "AnyJoint") {
            return self.joint_geometry(id).map(Measure::Joint);
        }
        if self.is(id, "AnyKinLinear") {
            return self.linear_measure(id, &name);
        }
        if self.is(id, "AnyKinRotational") {
            return self.rotational(id);
        }
        if self.class(id) == "AnyKinCoM" {
            return self.centre_of_mass(id, &name);
        }
        if self.class(id) == "AnyKinMeasureLinComb" {
            return self.linear_combination(id, &name);
        }
        if self.class(id) == "AnyKinPLine"
            || self.class(id) == "AnyMuscleViaPoint"
            || self.class(id) == "AnyLigamentViaPoint"
        {
            return self.points(id).map(Measure::PolyLine);
        }
        let settings = match self.class(id).as_str() {
            "AnyKinSPLine" => Some(""),
            "AnyMuscleShortestPath" => Some("SPLine."),
            _ => None,
        };
        if let Some(settings) = settings {
            return match self.wrapped_path_with(id, settings)? {
                Path::Wrapped { points, surfaces } => Some(Measure::Wrapped { points, surfaces }),
                _ => None,
            };
        }
        if self.class(id) == "AnyKinMeasureFunComb1" {
            return self.function_combination(id, &name);
        }
        if self.class(id) == "AnyKinPointSurface" {
            return self.point_surface(id, &name);
        }
        if self.class(id) == "AnyKinMeasureExpComb" {
            return self.exponential_combination(id, &name);
        }
        if self.is(id, "AnyKinMeasureOrg") && !self.is(id, "AnyKinEq") {
            let measures = self.inputs(id, "AnyKinMeasure");
            let mut parts = Vec::new();
            for measure in measures {
                parts.push(self.measure_of(measure)?);
            }
            let select = self.organizer(id);
            return Some(Measure::Org { parts, select });
        }
        if self.is(id, "AnyKinEq") {
            // A driver's (and any kinematic equation's) `Pos`, `Vel` and `Acc` are the values
            // of its measures with its `MeasureOrganizer` applied, the rows it drives.
            return if self.is(id, "AnyKinDriverMarker") {
                self.marker_measure(id)
            } else {
                self.measures(id)
            };
        }
        let class = self.class(id);
        self.problem(
            id,
            format!("{name} : {class} is not supported as a kinematic measure yet"),
        );
        None
    }

    /// An `AnyKinLinear`: one frame's origin seen from another's (or from the global frame).
    fn linear_measure(&mut self, id: ObjectId, name: &str) -> Option<Measure> {
        let frames = self.inputs(id, "AnyRefFrame");
        let mut indices = Vec::new();
        for frame in frames {
            indices.push(self.frame_of(frame)?);
        }
        // Ref = -1, the global axes, by default (docs/mechanics.md §1.4): read as the first
        // frame's, Wilke's arm rests held the forearm 0.3 m long along the rest.
        let reference = self.number_or(id, "Ref", -1.0);
        let (from, to) = match indices.as_slice() {
            [to] => (None, *to),
            [from, to] => (Some(*from), *to),
            _ => {
                self.problem(id, format!("{name} : expected one or two reference frames"));
                return None;
            }
        };
        let reference = if reference < 0.0 || from.is_none() {
            LinearRef::Global
        } else {
            LinearRef::Frame(reference as usize)
        };
        Some(Measure::Linear {
            from,
            to,
            reference,
        })
    }

    /// An `AnyKinCoM`: the centre of mass of the segments it refers to.
    fn centre_of_mass(&mut self, id: ObjectId, name: &str) -> Option<Measure> {
        let mut segments = Vec::new();
        self.segments_in(id, &mut segments, 0);
        // `RefFrames = ObjSearchRecursive(&...BodyModel, "*", "AnySeg");` (AMMR's body
        // centre of mass): the segments the list points to, and those in its folders.
        if let Some(pointed) = self.pointed_values(id, "RefFrames") {
            for target in pointed {
                let Some(target) = target else {
                    self.problem(
                        id,
                        format!("{name}.RefFrames : expected pointers to segments or folders known at load time"),
                    );
                    return None;
                };
                if self.is(target, "AnySeg") {
                    segments.push(self.segment_of(target));
                } else if self.is(target, "AnyFolder") {
                    self.segments_in(target, &mut segments, 1);
                }
            }
        }
        segments.sort_unstable();
        segments.dedup();
        let mass: f64 = segments.iter().map(|&b| self.system.segments[b].mass).sum();
        if mass <= 0.0 {
            self.problem(
                id,
                format!("{name} : the segments it refers to have no mass"),
            );
            return None;
        }
        Some(Measure::CoM(segments))
    }

    /// An `AnyKinMeasureLinComb`: `Coef` times its measures' components, plus `Const`.
    fn linear_combination(&mut self, id: ObjectId, name: &str) -> Option<Measure> {
        let mut parts = Vec::new();
        for measure in self.inputs(id, "AnyKinMeasure") {
            parts.push(self.measure_of(measure)?);
        }
        let total: usize = parts.iter().map(Measure::dimension).sum();
        let Some(coef) = self.rows(id, "Coef") else {
            self.problem(
                id,
                format!("{name}.Coef : missing or not known at load time"),
            );
            return None;
        };
        if coef.iter().any(|row| row.len() != total) {
            self.problem(
                id,
                format!("{name}.Coef : each row needs {total} coefficients, one per component"),
            );
            return None;
        }
        let constant = self
            .vector(id, "Const")
            .unwrap_or_else(|| vec![0.0; coef.len()]);
        if constant.len() != coef.len() {
            self.problem(id, format!("{name}.Const : needs {} values", coef.len()));
            return None;
        }
        Some(Measure::LinComb {
            parts,
            coef,
            constant,
        })
    }

    /// An `AnyKinMeasureExpComb`: the smooth minimum or maximum of its measures' components.
    fn exponential_combination(&mut self, id: ObjectId, name: &str) -> Option<Measure> {
        let mut parts = Vec::new();
        for measure in self.inputs(id, "AnyKinMeasure") {
            parts.push(self.measure_of(measure)?);
        }
        if parts.iter().map(Measure::dimension).sum::<usize>() == 0 {
            self.problem(id, format!("{name} : it combines no measure"));
            return None;
        }
        match self.value(id, "a") {
            Some(Value::Number(a)) if a != 0.0 && a.is_finite() => {
                Some(Measure::ExpComb { parts, a })
            }
            Some(_) => {
                self.problem(
                    id,
                    format!("{name}.a : must be a number other than zero, known at load time"),
                );
                None
            }
            None => {
                self.problem(id, format!("{name}.a : missing"));
                None
            }
        }
    }

    /// An `AnyKinMeasureFunComb1`: one interpolation function of each component of its measures.
    fn function_combination(&mut self, id: ObjectId, name: &str) -> Option<Measure> {
        let measures = self.inputs(id, "AnyKinMeasure");
        let mut parts = Vec::new();
        for measure in measures {
            parts.push(self.measure_of(measure)?);
        }
        let count: usize = parts.iter().map(Measure::dimension).sum();
        let pointers = match self.value(id, "Functions") {
            Some(Value::Array(items)) => items,
            Some(single @ Value::Pointer(_)) => vec![single],
            _ => {
                self.problem(
                    id,
                    format!("{name}.Functions : expected a list of functions known at load time"),
                );
                return None;
            }
        };
        let mut functions = Vec::new();
        for pointer in pointers {
            let Value::Pointer(target) = pointer else {
                self.problem(
                    id,
                    format!("{name}.Functions : expected pointers to functions"),
                );
                return None;
            };
            let target = self.model.follow(target, self.catalog)?;
            if self.class(target) != "AnyFunInterpol" {
                let class = self.class(target);
                self.problem(
                    id,
                    format!("{name}.Functions : a {class} is not supported yet as a measure's function (AnyFunInterpol is)"),
                );
                return None;
            }
            match self.interpolation_of(target) {
                Ok(function) if function.dimension() == 1 => functions.push(function),
                Ok(_) => {
                    self.problem(
                        id,
                        format!("{name}.Functions : each function must have one component"),
                    );
                    return None;
                }
                Err(text) => {
                    self.problem(target, text);
                    return None;
                }
            }
        }
        if functions.len() != count {
            self.problem(
                id,
                format!(
                    "{name}.Functions : {} functions for the {count} components of its measures (one each)",
                    functions.len()
                ),
            );
            return None;
        }
        Some(Measure::FunComb { parts, functions })
    }

    /// An `AnyKinPointSurface`: the distances of frames' origins to a surface.
    fn point_surface(&mut self, id: ObjectId, name: &str) -> Option<Measure> {
        let frames = self.inputs(id, "AnyRefFrame");
        let surfaces = self.inputs(id, "AnySurface");
        let &[surface] = surfaces.as_slice() else {
            self.problem(
                id,
                format!(
                    "{name} : expected reference frames and one surface ({} and {} given)",
                    frames.len(),
                    surfaces.len()
                ),
            );
            return None;
        };
        if frames.is_empty() {
            self.problem(
                id,
                format!("{name} : expected at least one reference frame to measure"),
            );
            return None;
        }
        let mut points = Vec::with_capacity(frames.len());
        for frame in frames {
            points.push(self.frame_of(frame)?);
        }
        let surface = self.wrap_surface(id, surface, 0)?;
        Some(Measure::PointSurface { points, surface })
    }

    /// The segments an `AnyKinCoM` refers to: segments, and every segment inside the folders
    /// it refers to.
    pub(super) fn segments_in(&mut self, id: ObjectId, out: &mut Vec<usize>, depth: usize) {
        if depth > 16 {
            return;
        }
        for child in self.model.object(id).children.clone() {
            let object = self.model.object(child);
            let target = match object.kind {
                ObjectKind::Reference => match self.model.follow(child, self.catalog) {
                    Some(target) => target,
                    None => continue,
                },
                ObjectKind::Declared => child,
                _ => continue,
            };
            if self.is(target, "AnySeg") {
                out.push(self.segment_of(target));
            } else if self.is(target, "AnyFolder") && !self.is(target, "AnyStudy") {
                self.segments_in(target, out, depth + 1);
            }
        }
    }

    pub(super) fn rotational(&mut self, id: ObjectId) -> Option<Measure> {
        let name = self.model.absolute_name(id);
        let mut indices = Vec::new();
        for frame in self.inputs(id, "AnyRefFrame") {
            indices.push(self.frame_of(frame)?);
        }
        let (from, to) = match indices.as_slice() {
            [to] => (None, *to),
            [from, to] => (Some(*from), *to),
            _ => {
                self.problem(id, format!("{name} : expected one or two reference frames"));
                return None;
            }
        };
        let kind = match self
            .identifiers(id, "Type")
            .and_then(|names| names.first().cloned())
            .as_deref()
        {
            // Choice (U): the default type; RotAxesAngles is the one every tutorial names.
            None | Some("RotAxesAngles") => RotationKind::AxesAngles,
            Some("RotVector") => RotationKind::Vector,
            Some("EulerParam") => RotationKind::EulerParam,
            Some("PlanarAngles") => RotationKind::Planar,
            Some(other) => {
                self.problem(id, format!("{name}.Type : {other} is not a rotation type"));
                return None;
            }
        };
        let axes = self.rotation_axes(id, "")?;
        if kind == RotationKind::AxesAngles && (axes[0] == axes[1] || axes[1] == axes[2]) {
            self.problem(
                id,
                format!("{name} : two successive rotation axes are the same (Axis1, Axis2, Axis3)"),
            );
            return None;
        }
        if kind == RotationKind::Planar
            && (axes[0] == axes[1] || axes[1] == axes[2] || axes[0] == axes[2])
        {
            self.problem(
                id,
                format!("{name} : PlanarAngles needs three different axes"),
            );
            return None;
        }
        // AMMR's joint muscles rely on it ("AngVelOnOff = On use the normal xyz sequence"):
        // their `dof = 2` is the turn about z, the one its revolute joints leave free.
        let angular_velocity = self.number_or(id, "AngVelOnOff", 0.0) != 0.0;
        Some(Measure::Rotational {
            from,
            to,
            kind,
            axes,
            angular_velocity,
        })
    }

    pub(super) fn organizer(&mut self, id: ObjectId) -> Option<Vec<usize>> {
        let values = self.vector(id, "MeasureOrganizer")?;
        Some(values.iter().map(|&x| x.max(0.0) as usize).collect())
    }

    /// The measures of a driver, `AnyKinEq`, `AnyReacForce` or `AnyForce`, concatenated and
    /// organised.
    pub(super) fn measures(&mut self, id: ObjectId) -> Option<Measure> {
        let mut parts = Vec::new();
        for &child in &self.model.object(id).children.clone() {
            let object = self.model.object(child);
            let target = match object.kind {
                ObjectKind::Reference => self.model.follow(child, self.catalog),
                ObjectKind::Declared => Some(child),
                _ => None,
            };
            match target {
                Some(target) if self.is(target, "AnyKinMeasure") => {
                    parts.push(self.measure_of(target)?);
                }
                Some(_) => {}
                None if object.kind == ObjectKind::Reference => {
                    if let Some(joint) = joint_linear_reference(self.model, self.catalog, child) {
                        parts.push(self.joint_linear(joint)?);
                    }
                }
                None => {}
            }
        }
        if parts.is_empty() {
            let name = self.model.absolute_name(id);
            self.problem(id, format!("{name} : no kinematic measure given"));
            return None;
        }
        let select = self.organizer(id);
        let total: usize = parts.iter().map(Measure::dimension).sum();
        if let Some(select) = &select
            && select.iter().any(|&i| i >= total)
        {
            let name = self.model.absolute_name(id);
            self.problem(
                id,
                format!("{name}.MeasureOrganizer : an index exceeds the {total} components"),
            );
            return None;
        }
        if select.is_none() && parts.len() == 1 {
            return parts.pop();
        }
        Some(Measure::Org { parts, select })
    }

    /// The measure of an `AnyKinDriverMarker`: the global position of its frame (Motion
    /// capture lesson 2: "Driving from GlobalRef is default"), in global axes unless
    /// `Linear.Ref` names the frame's own.
    pub(super) fn marker_measure(&mut self, id: ObjectId) -> Option<Measure> {
        let name = self.model.absolute_name(id);
        let frames = self.inputs(id, "AnyRefFrame");
        let [frame] = frames.as_slice() else {
            self.problem(
                id,
                format!(
                    "{name} : expected one reference frame, the point that follows the marker ({} given)",
                    frames.len()
                ),
            );
            return None;
        };
        let to = self.frame_of(*frame)?;
        // With one frame the measure's first frame is the global one, so `Linear.Ref = 0`
        // (as AMMR writes it) is the global axes as well.
        Some(Measure::Linear {
            from: None,
            to,
            reference: LinearRef::Global,
        })
    }

    /// The weights of a driver's components from its `WeightFun = {&.WeightFun};`: an
    /// `AnyFunConst` with one `Value` per component (AMMR's marker classes), or a function of
    /// time (`AnyFunInterpol`, `AnyFunSquareWave`, `AnyFunSquareWaveThreshold`, AnyMoCap's
    /// weights from the C3D residuals); unit when not set. `None` after reporting what cannot
    /// be used.
    pub(super) fn marker_weights(&mut self, id: ObjectId, count: usize) -> Option<RowWeights> {
        let name = self.model.absolute_name(id);
        let Some(pointed) = self.pointed_values(id, "WeightFun") else {
            return Some(RowWeights::Unit);
        };
        let functions: Vec<ObjectId> = pointed.into_iter().flatten().collect();
        let [function] = functions.as_slice() else {
            self.problem(
                id,
                format!(
                    "{name}.WeightFun : expected one pointer to a weight function ({{&.WeightFun}})"
                ),
            );
            return None;
        };
        let function = *function;
        let own = self.model.absolute_name(function);
        let class = self.class(function).to_owned();
        let weights = match class.as_str() {
            "AnyFunConst" => match self.vector(function, "Value") {
                Some(weights) if weights.len() == count && weights.iter().all(|w| *w >= 0.0) => {
                    Ok(RowWeights::Constant(weights))
                }
                _ => Err(format!(
                    "{own}.Value : expected {count} weights of at least 0 known at load time"
                )),
            },
            "AnyFunInterpol" => self
                .interpolation_of(function)
                .map(RowWeights::Interpolated),
            "AnyFunSquareWave" => self.square_wave(function).map(RowWeights::SquareWave),
            "AnyFunSquareWaveThreshold" => self.threshold_wave(function).map(RowWeights::Threshold),
            other => Err(format!(
                "{name}.WeightFun : weight functions of class {other} are not supported yet (AnyFunConst, AnyFunInterpol, AnyFunSquareWave, AnyFunSquareWaveThreshold)"
            )),
        };
        let weights = weights.and_then(|weights| {
            let components = weights.components().unwrap_or(count);
            if components == count {
                Ok(weights)
            } else {
                Err(format!(
                    "{own} : {components} weights for a driver of {count} components"
                ))
            }
        });
        match weights {
            Ok(weights) => Some(weights),
            Err(text) => {
                self.problem(id, text);
                None
            }
        }
    }

    /// An `AnyFunSquareWave`: `InitialValues`, switch times `Ts`, `Values` (a row per
    /// component, a column per switch), transition time `dT`.
    fn square_wave(&mut self, id: ObjectId) -> Result<SquareWave, String> {
        let name = self.model.absolute_name(id);
        let missing = |member: &str| format!("{name}.{member} : missing or not known at load time");
        let initial = self
            .vector(id, "InitialValues")
            .ok_or_else(|| missing("InitialValues"))?;
        let times = self.vector(id, "Ts").ok_or_else(|| missing("Ts"))?;
        let values = self.rows(id, "Values").ok_or_else(|| missing("Values"))?;
        let duration = self
            .vector(id, "dT")
            .and_then(|d| d.first().copied())
            .ok_or_else(|| missing("dT"))?;
        SquareWave::new(initial, &times, &values, duration).map_err(|e| format!("{name} : {e}"))
    }

    /// An `AnyFunSquareWaveThreshold`: samples `Data` at times `T` against `Threshold`,
    /// `OutputValues` (per component: the value below, the value at or above), transition
    /// time `dT` and placement `TType` (one for both kinds of change, or `{rise, fall}`).
    fn threshold_wave(&mut self, id: ObjectId) -> Result<ThresholdWave, String> {
        let name = self.model.absolute_name(id);
        let missing = |member: &str| format!("{name}.{member} : missing or not known at load time");
        let times = self.vector(id, "T").ok_or_else(|| missing("T"))?;
        let data = match self.rows(id, "Data") {
            Some(rows) => rows,
            None => vec![self.vector(id, "Data").ok_or_else(|| missing("Data"))?],
        };
        let threshold = self
            .vector(id, "Threshold")
            .and_then(|t| t.first().copied())
            .ok_or_else(|| missing("Threshold"))?;
        let levels = match self.rows(id, "OutputValues") {
            Some(rows) if rows.iter().all(|row| row.len() == 2) => {
                rows.into_iter().map(|row| (row[0], row[1])).collect()
            }
            Some(_) => {
                return Err(format!(
                    "{name}.OutputValues : expected two values per component (below, at or above the threshold)"
                ));
            }
            // Choice (U): without OutputValues, 0 below the threshold and 1 above.
            None => vec![(0.0, 1.0)],
        };
        // Choice (U): no transition time when not given.
        let durations = self.vector(id, "dT").unwrap_or_else(|| vec![0.0]);
        let placements: Vec<Transition> = match self.identifiers(id, "TType") {
            None => vec![Transition::Start],
            Some(names) => names
                .iter()
                .map(|n| {
                    Transition::named(n).ok_or_else(|| {
                        format!("{name}.TType : {n} is not TransitionStart or TransitionEnd")
                    })
                })
                .collect::<Result<_, _>>()?,
        };
        let pick = |values: &[f64], k: usize| values.get(k).or(values.first()).copied();
        let (Some(rise), Some(fall)) = (pick(&durations, 0), pick(&durations, 1)) else {
            return Err(missing("dT"));
        };
        let (Some(&rise_at), Some(&fall_at)) =
            (placements.first(), placements.get(1).or(placements.first()))
        else {
            return Err(missing("TType"));
        };
        ThresholdWave::new(
            &times,
            &data,
            threshold,
            levels,
            (rise, rise_at),
            (fall, fall_at),
        )
        .map_err(|e| format!("{name} : {e}"))
    }
}
