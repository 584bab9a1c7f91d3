//! What an `AnyInputC3D` makes of its C3D file: the objects AnyBody shows under it in the
//! model tree, made when the model loads so that the rest of the model can use them like any
//! other object (Motion capture lesson 2):
//!
//! - `Header`: `FirstFrameNo`, `LastFrameNo`, `VideoFrameRate` (which the study's `tStart` and
//!   `tEnd` are computed from) and `NoAnalogSamplesPer3DFrame`;
//! - `Points.Markers.<label>.PosInterpol`: each marker's trajectory as an `AnyFunInterpol`
//!   of time, filtered by the object's `Filter`, which `AnyKinDriverMarker` and
//!   `AnyKinMotion` drive points with, its `TPtr` pointing to its times, and `Pos`, its
//!   samples before the filter (one row per frame);
//! - `Points.Markers.<label>.Residual`: per frame, −1 where the file marks the sample invalid
//!   and 0 elsewhere (the residual's value itself is not kept), and `Points.Abscissa.t`, the
//!   frames' times, which AnyMoCap's residual weights read, with `WeightTransitionTime`
//!   (default 0.1 s, **U**) when the model does not set it;
//! - `PointLabels`: the points' labels, as the marker objects are named;
//! - `AnalogLabels`, `Analog.Data.<label>` and `Analog.DataFiltered.<label>`: the analog
//!   channels (force plates), each channel's samples as a vector, raw and filtered by the
//!   filter `AnalogFilter` points to (AMMR's force plates read them by name);
//! - `Groups.<group>.<parameter>.Data`: the file's parameters (force-plate corners, events).
//!
//! Choices where the tutorials are silent (**I**):
//! - frame `k` is at time `k / VideoFrameRate`: the lessons end the study at
//!   `LastFrameNo / VideoFrameRate − 2·ApproxVelAccPerturb`, inside the data only so;
//! - positions are the stored values times `PointsScaleFactor` (default 1, the file's units);
//! - invalid samples (a negative residual) are filled by linear interpolation between the
//!   valid samples around them, held at the ends, before the filter;
//! - the trajectory is a B-spline of order `MarkerBsplineOrder` (default 4, as the current
//!   class template shows) through the filtered samples, or piecewise linear when
//!   `MarkerInterPolType = PiecewiseLinear`;
//! - a label that is no AnyScript name has its other characters replaced by `_` (and a `_` put
//!   before a leading digit); a label met twice gets `MakeNameUniqueStr` (default `_`) and a
//!   number appended.
//!
//! `ConstructModelOnOff` would also build a small body per marker, driven along its
//! trajectory; those bodies move on their own and change the motion of nothing else, so they
//! are not built (**U**: the Mechanical System Information of AnyBody counts them).

use std::collections::HashSet;
use std::ops::Range;
use std::sync::Arc;

use crate::catalog::Catalog;
use crate::datafile::DATA_FILE_NOT_FOUND;
use crate::eval::{Evaluator, Value};
use crate::model::{Expr, ExprKind, Model, ObjectId, Segment};
use crate::preprocess::{SourceLocation, Unit};
use anyscript_formats::c3d::{C3d, ParameterValue};
use anyscript_formats::filter::{Butterworth, Pass};
use anyscript_syntax::diagnostics::Diagnostic;
use anyscript_syntax::source::{FileProvider, SourceDb};

/// The code of the error for a C3D file that cannot be read or used.
pub const C3D_UNREADABLE: &str = "c3d-unreadable";

/// The class whose objects read C3D files.
const C3D_CLASS: &str = "AnyInputC3D";

/// One object to add: its place under the object that reads the file, its class and its value.
pub(crate) struct Planned {
    path: Vec<String>,
    class: &'static str,
    value: Option<Expr>,
    /// Whether its value reads names as a statement in its parent's body would.
    reads_parent: bool,
}

impl Planned {
    /// The object `class` at `path`, with `value` if it has one.
    pub(crate) fn new(path: &[&str], class: &'static str, value: Option<Expr>) -> Planned {
        Planned {
            path: path.iter().map(|s| (*s).to_owned()).collect(),
            class,
            value,
            reads_parent: false,
        }
    }
}

/// The settings of an `AnyInputC3D` that shape its trajectories.
struct Settings {
    scale: f64,
    filter: Option<(Butterworth, bool, bool)>,
    spline_order: Option<usize>,
    unique: String,
    /// Whether the model sets `WeightTransitionTime` itself.
    has_weight_transition_time: bool,
}

/// `WeightTransitionTime` when the model does not set it, in seconds: how long a marker's
/// residual weight takes to fall or rise when it drops out or comes back (**U**: AnyBody's
/// default is not documented; a tenth of a second is ten frames of a 100 Hz recording).
const DEFAULT_WEIGHT_TRANSITION_TIME: f64 = 0.1;

/// What making the objects found.
#[derive(Default)]
pub(crate) struct Made {
    /// The objects whose values the made objects depend on (an edit of one of them means
    /// making them again).
    pub inputs: Vec<ObjectId>,
    /// Files that could not be read, settings that cannot be used.
    pub diagnostics: Vec<Diagnostic>,
}

impl Made {
    /// Adds what another maker of objects found.
    pub fn merge(&mut self, other: Made) {
        self.inputs.extend(other.inputs);
        self.inputs.sort_unstable();
        self.inputs.dedup();
        self.diagnostics.extend(other.diagnostics);
    }
}

/// Plans the objects every object of `class` (or of a subclass) in `model` makes from its file:
/// `plan` is called for each with one evaluator, which records what it reads, and the files'
/// sources. Every member of such an object, and every object its planning read, goes into
/// `made.inputs`: an edit of one of them means making the objects again.
pub(crate) fn plan_inputs<P>(
    provider: &dyn FileProvider,
    model: &Model,
    catalog: &Catalog,
    class: &str,
    made: &mut Made,
    mut plan: impl FnMut(&mut Evaluator<'_>, &mut SourceDb<'_>, ObjectId, &mut Made) -> Option<P>,
) -> Vec<P> {
    let inputs_of: Vec<ObjectId> = (0..model.objects().len())
        .map(|index| ObjectId(index as u32))
        .filter(|&id| catalog.is_subclass_of(&model.object(id).class, class))
        .collect();
    let mut plans = Vec::new();
    if inputs_of.is_empty() {
        return plans;
    }
    let mut evaluator = Evaluator::new(model, catalog);
    evaluator.record_reads();
    let mut sources = SourceDb::new(provider);
    for &object in &inputs_of {
        // Every member of the object shapes what it makes.
        let mut stack = vec![object];
        while let Some(id) = stack.pop() {
            made.inputs.push(id);
            stack.extend(model.object(id).children.iter().copied());
        }
        if let Some(planned) = plan(&mut evaluator, &mut sources, object, made) {
            plans.push(planned);
        }
    }
    made.inputs
        .extend(evaluator.take_reads().into_iter().map(|(_, read)| read));
    plans
}

/// Adds to `model` the objects of every `AnyInputC3D` whose file reads.
pub(crate) fn add_c3d_objects(
    provider: &dyn FileProvider,
    unit: &Unit,
    model: &mut Model,
    catalog: &Catalog,
) -> Made {
    let mut made = Made::default();
    let plans = plan_inputs(
        provider,
        model,
        catalog,
        C3D_CLASS,
        &mut made,
        |evaluator, sources, object, made| plan(model, unit, evaluator, sources, object, made),
    );
    let mut analog = Vec::new();
    for plan in plans {
        let Plan {
            object,
            site,
            planned,
            channels,
        } = plan;
        analog.push((object, site.clone(), channels));
        // The markers are exactly the file's labels; every other folder may have members
        // AnyBody makes and this does not.
        add_planned(model, object, planned, &site, |path, folder| {
            folder == "Markers"
                || (path.first().is_some_and(|first| first == "Analog")
                    && matches!(folder, "Data" | "DataFiltered"))
        });
    }
    add_filtered_channels(model, catalog, analog, &mut made);
    made.inputs.sort_unstable();
    made.inputs.dedup();
    made
}

/// The analog channels of one C3D file, to be filtered once its header is in the model.
struct Channels {
    /// The channels' object names.
    names: Vec<String>,
    /// Each channel's samples.
    samples: Vec<Vec<f64>>,
    /// Samples per second.
    rate: f64,
    /// Where the file is named, and the name as written, for a message.
    location: SourceLocation,
    file_name: String,
}

/// What one `AnyInputC3D` makes.
struct Plan {
    object: ObjectId,
    /// The unit range of its `FileName` statement.
    site: Range<u32>,
    planned: Vec<Planned>,
    channels: Channels,
}

/// Adds `Analog.DataFiltered.<name>` under each C3D object: AMMR's `AnalogFilter` is
/// `iffun(<enough samples by the header>, &LowPassFilter, None)` and its cutoff is relative to
/// the header's rates, so the filter is known only once the header is an object.
fn add_filtered_channels(
    model: &mut Model,
    catalog: &Catalog,
    analog: Vec<(ObjectId, Range<u32>, Channels)>,
    made: &mut Made,
) {
    let mut filtered = Vec::new();
    {
        let mut evaluator = Evaluator::new(model, catalog);
        evaluator.record_reads();
        for (object, site, channels) in analog {
            if channels.names.is_empty() {
                continue;
            }
            // None set (or `None`), the channels are not filtered (**I**).
            let filter = match model
                .child(object, "AnalogFilter")
                .map(|member| evaluator.object_value(member))
            {
                Some(Value::Pointer(filter)) if channels.rate > 0.0 => {
                    match butterworth_of(
                        model,
                        &mut evaluator,
                        filter,
                        channels.rate,
                        "AnalogFilter",
                    ) {
                        Ok(filter) => Some(filter),
                        Err(message) => {
                            made.diagnostics.push(Diagnostic::error(
                                channels.location.file,
                                channels.location.range.clone(),
                                C3D_UNREADABLE,
                                format!("'{}' : {message}", channels.file_name),
                            ));
                            continue;
                        }
                    }
                }
                _ => None,
            };
            let series: Vec<Vec<f64>> = channels
                .samples
                .into_iter()
                .map(|mut samples| {
                    if let Some((filter, zero_phase, automatic)) = &filter {
                        filter.apply(&mut samples, *zero_phase, *automatic);
                    }
                    samples
                })
                .collect();
            filtered.push((object, site, channels.names, series));
        }
        made.inputs
            .extend(evaluator.take_reads().into_iter().map(|(_, read)| read));
    }
    for (object, site, names, series) in filtered {
        let analog = match model.child(object, "Analog") {
            Some(existing) => existing,
            None => model.add_generated(object, "Analog", "AnyFolder", None, site.clone(), false),
        };
        let folder = model.add_generated(
            analog,
            "DataFiltered",
            "AnyFolder",
            None,
            site.clone(),
            true,
        );
        for (name, samples) in names.iter().zip(&series) {
            model.add_generated(
                folder,
                name,
                "AnyVector",
                Some(vector(samples, &site)),
                site.clone(),
                false,
            );
        }
    }
}

/// The data file an input object's `FileName` names, opened beside the file that sets it.
pub(crate) struct NamedFile<T> {
    /// The name as the model gives it.
    pub(crate) name: String,
    /// Where the name is set, for messages.
    pub(crate) location: SourceLocation,
    /// The path the file was read from.
    pub(crate) path: String,
    /// The unit range of the `FileName` statement.
    pub(crate) statement: Range<u32>,
    /// What `read` made of the file.
    pub(crate) contents: T,
}

impl<T> NamedFile<T> {
    /// An error `code` at the file's name: `'NAME' : MESSAGE`, as AnyBody words a bad data file.
    pub(crate) fn error(&self, code: &'static str, message: &str) -> Diagnostic {
        Diagnostic::error(
            self.location.file,
            self.location.range.clone(),
            code,
            format!("'{}' : {message}", self.name),
        )
    }
}

/// Opens the file `object`'s `FileName` names with `read` (text or bytes); `None` when the
/// object names no file known at load time, or (with a `data-file-not-found` error at the
/// name) when the file cannot be read.
pub(crate) fn open_named_file<T>(
    model: &Model,
    unit: &Unit,
    evaluator: &mut Evaluator<'_>,
    sources: &mut SourceDb<'_>,
    object: ObjectId,
    made: &mut Made,
    read: impl FnOnce(&dyn FileProvider, &str) -> Option<T>,
) -> Option<NamedFile<T>> {
    let member = model.child(object, "FileName")?;
    let site = model.object(member).values.last()?;
    let Value::Str(name) = evaluator.object_value(member) else {
        return None;
    };
    let statement = site.statement.clone();
    let (location, path) =
        unit.path_beside(statement.start as usize..statement.end as usize, &name)?;
    let resolved = sources.resolve(&path);
    let Some(contents) = resolved
        .as_deref()
        .and_then(|path| read(sources.provider(), path))
    else {
        made.diagnostics.push(Diagnostic::error(
            location.file,
            location.range,
            DATA_FILE_NOT_FOUND,
            format!("'{name}' : cannot open the data file {path}"),
        ));
        return None;
    };
    Some(NamedFile {
        name,
        location,
        path: resolved.unwrap_or(path),
        statement,
        contents,
    })
}

/// The objects one `AnyInputC3D` makes, with the unit range of its `FileName` statement.
fn plan(
    model: &Model,
    unit: &Unit,
    evaluator: &mut Evaluator<'_>,
    sources: &mut SourceDb<'_>,
    object: ObjectId,
    made: &mut Made,
) -> Option<Plan> {
    let file = open_named_file(
        model,
        unit,
        evaluator,
        sources,
        object,
        made,
        |provider, path| provider.read_bytes(path),
    )?;
    let c3d = match C3d::parse(&file.contents) {
        Ok(c3d) => c3d,
        Err(e) => {
            let message = format!("not a readable C3D file: {e}");
            made.diagnostics.push(file.error(C3D_UNREADABLE, &message));
            return None;
        }
    };
    let settings = match settings(model, evaluator, object, c3d.frame_rate) {
        Ok(settings) => settings,
        Err(message) => {
            made.diagnostics.push(file.error(C3D_UNREADABLE, &message));
            return None;
        }
    };
    let NamedFile {
        name,
        location,
        statement,
        ..
    } = file;
    let planned = planned(&c3d, &settings, &statement);
    let channels = Channels {
        names: unique_names(&c3d.analog_labels, &settings.unique),
        rate: c3d.frame_rate * c3d.analog_per_frame as f64,
        samples: c3d.analog,
        location,
        file_name: name,
    };
    Some(Plan {
        object,
        site: statement,
        planned,
        channels,
    })
}

/// The identifier a member is set to (`Type = LowPass;`), if it is set to one.
pub(crate) fn identifier(model: &Model, member: ObjectId) -> Option<String> {
    let site = Evaluator::winning_site(model, member)?;
    match &site.expr_unplaced().kind {
        ExprKind::Path { segments, .. } => segments.last().map(|s| s.name.clone()),
        _ => None,
    }
}

/// The Butterworth filter of the `AnyFunButterworthFilter` object `filter` for samples at
/// `rate` Hz: its cutoff `Fc` in Hz, or `W`, the cutoff over half the sampling rate (AMMR's
/// analog filter sets `W`); `what` names it in a message.
pub(crate) fn butterworth_of(
    model: &Model,
    evaluator: &mut Evaluator<'_>,
    filter: ObjectId,
    rate: f64,
    what: &str,
) -> Result<(Butterworth, bool, bool), String> {
    let mut number = |name: &str, default: Option<f64>| -> Result<Option<f64>, String> {
        let Some(member) = model.child(filter, name) else {
            return Ok(default);
        };
        match evaluator.object_value(member) {
            Value::Number(x) => Ok(Some(x)),
            Value::Array(items) if items.len() == 1 => items[0]
                .as_number()
                .map(Some)
                .ok_or_else(|| format!("{what}.{name} must be a number known at load time")),
            _ => Err(format!("{what}.{name} must be a number known at load time")),
        }
    };
    let order = number("N", Some(2.0))?.unwrap_or(2.0);
    let cutoff = match (number("Fc", None)?, number("W", None)?) {
        (Some(fc), _) => fc,
        (None, Some(w)) => w * rate / 2.0,
        (None, None) => 10.0,
    };
    let zero_phase = number("FilterForwardBackwardOnOff", Some(1.0))? != Some(0.0);
    let automatic = number("AutomaticInitialConditionOnOff", Some(1.0))? != Some(0.0);
    let pass = filter_pass(model, model.child(filter, "Type"), order, what)?;
    let butterworth =
        Butterworth::new(order as usize, cutoff, rate, pass).map_err(|e| format!("{what}: {e}"))?;
    Ok((butterworth, zero_phase, automatic))
}

/// The pass of a Butterworth filter from its `Type` member (low when it has none), once its
/// order `N` is checked to be a positive whole number; `prefix` names the filter in the
/// messages.
fn filter_pass(
    model: &Model,
    type_member: Option<ObjectId>,
    order: f64,
    prefix: &str,
) -> Result<Pass, String> {
    let pass = match type_member.and_then(|m| identifier(model, m)) {
        None => Pass::Low,
        Some(name) if name == "LowPass" => Pass::Low,
        Some(name) if name == "HighPass" => Pass::High,
        Some(other) => {
            return Err(format!(
                "{prefix}.Type {other} is not supported (LowPass, HighPass)"
            ));
        }
    };
    if order.fract() != 0.0 || order < 1.0 {
        return Err(format!(
            "{prefix}.N = {order} is not a positive whole number"
        ));
    }
    Ok(pass)
}

fn settings(
    model: &Model,
    evaluator: &mut Evaluator<'_>,
    object: ObjectId,
    frame_rate: f64,
) -> Result<Settings, String> {
    let unique = match model
        .member_at(object, "MakeNameUniqueStr")
        .map(|m| evaluator.object_value(m))
    {
        Some(Value::Str(text)) => text,
        _ => "_".to_owned(),
    };
    let mut number = |path: &str, default: f64| -> Result<f64, String> {
        let Some(member) = model.member_at(object, path) else {
            return Ok(default);
        };
        let value = evaluator.object_value(member);
        match value {
            Value::Number(x) => Ok(x),
            Value::Array(items) if items.len() == 1 => items[0]
                .as_number()
                .ok_or_else(|| format!("{path} must be a number known at load time")),
            _ => Err(format!("{path} must be a number known at load time")),
        }
    };
    let scale = number("PointsScaleFactor", 1.0)?;
    let order = number("Filter.N", 2.0)?;
    let cutoff = number("Filter.Fc", 10.0)?;
    let zero_phase = number("Filter.FilterForwardBackwardOnOff", 1.0)? != 0.0;
    let automatic = number("Filter.AutomaticInitialConditionOnOff", 1.0)? != 0.0;
    let spline_order = number("MarkerBsplineOrder", 4.0)?;
    let pass = filter_pass(
        model,
        model.member_at(object, "Filter.Type"),
        order,
        "Filter",
    )?;
    let filter = Butterworth::new(order as usize, cutoff, frame_rate, pass)
        .map_err(|e| format!("Filter: {e}"))?;
    let spline_order = match model
        .member_at(object, "MarkerInterPolType")
        .and_then(|m| identifier(model, m))
        .as_deref()
    {
        None | Some("Bspline") => {
            if spline_order.fract() != 0.0 || !(2.0..=20.0).contains(&spline_order) {
                return Err(format!(
                    "MarkerBsplineOrder = {spline_order} is not a whole number from 2 to 20"
                ));
            }
            Some(spline_order as usize)
        }
        Some("PiecewiseLinear") => None,
        Some(other) => {
            return Err(format!(
                "MarkerInterPolType {other} is not supported (Bspline, PiecewiseLinear)"
            ));
        }
    };
    // `MarkerFilterIndex = -1` (as `AnalogFilterIndex` shows) means no filter.
    let filtered = number("MarkerFilterIndex", 0.0)? >= 0.0;
    Ok(Settings {
        scale,
        filter: filtered.then_some((filter, zero_phase, automatic)),
        spline_order,
        unique,
        has_weight_transition_time: model.member_at(object, "WeightTransitionTime").is_some(),
    })
}

/// `label` as an AnyScript name.
pub(crate) fn object_name(label: &str) -> String {
    let mut name: String = label
        .trim()
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if name.is_empty() || name.starts_with(|c: char| c.is_ascii_digit()) {
        name.insert(0, '_');
    }
    name
}

/// Names for `labels`, made unique with `suffix` and a count.
fn unique_names(labels: &[String], suffix: &str) -> Vec<String> {
    let mut seen = HashSet::new();
    labels
        .iter()
        .map(|label| {
            let base = object_name(label);
            let mut name = base.clone();
            let mut count = 1;
            while !seen.insert(name.clone()) {
                name = format!("{base}{suffix}{count}");
                count += 1;
            }
            name
        })
        .collect()
}

fn literal(kind: ExprKind, site: &Range<u32>) -> Expr {
    Expr {
        kind,
        range: site.clone(),
    }
}

fn number(x: f64, site: &Range<u32>) -> Expr {
    literal(ExprKind::Number(x), site)
}

fn vector(values: &[f64], site: &Range<u32>) -> Expr {
    literal(
        ExprKind::Array(values.iter().map(|&x| number(x, site)).collect()),
        site,
    )
}

fn name(text: &str, site: &Range<u32>) -> Expr {
    literal(
        ExprKind::Path {
            dots: 0,
            segments: vec![Segment {
                name: text.to_owned(),
                range: site.clone(),
            }],
        },
        site,
    )
}

/// A parameter's values as nested arrays, the last stored dimension outermost (AMMR indexes
/// `CORNERS.Data[plate][corner][axis]`, stored axis fastest).
fn nested(values: &[f64], dimensions: &[usize], site: &Range<u32>) -> Expr {
    match dimensions.split_last() {
        None => number(values.first().copied().unwrap_or(0.0), site),
        Some((_, [])) => vector(values, site),
        Some((&outer, inner)) => {
            let stride: usize = inner.iter().product();
            literal(
                ExprKind::Array(
                    (0..outer)
                        .map(|k| {
                            let part = values.get(k * stride..(k + 1) * stride).unwrap_or(&[]);
                            nested(part, inner, site)
                        })
                        .collect(),
                ),
                site,
            )
        }
    }
}

/// One marker's samples with its gaps filled (linearly, held at the ends); `None` when it has
/// no valid sample at all.
fn filled(samples: &[Option<[f64; 3]>]) -> Option<Vec<[f64; 3]>> {
    let valid: Vec<usize> = (0..samples.len())
        .filter(|&k| samples[k].is_some())
        .collect();
    let (&first, &last) = (valid.first()?, valid.last()?);
    let mut out = Vec::with_capacity(samples.len());
    let mut next = 0;
    for k in 0..samples.len() {
        if let Some(xyz) = samples[k] {
            out.push(xyz);
            continue;
        }
        while next < valid.len() && valid[next] < k {
            next += 1;
        }
        let value = if k < first {
            samples[first]?
        } else if k > last {
            samples[last]?
        } else {
            let (a, b) = (valid[next - 1], valid[next]);
            let (pa, pb) = (samples[a]?, samples[b]?);
            let w = (k - a) as f64 / (b - a) as f64;
            [0, 1, 2].map(|i| pa[i] + w * (pb[i] - pa[i]))
        };
        out.push(value);
    }
    Some(out)
}

fn planned(c3d: &C3d, settings: &Settings, site: &Range<u32>) -> Vec<Planned> {
    let mut out = Vec::new();
    let add = |out: &mut Vec<Planned>, path: &[&str], class: &'static str, value: Option<Expr>| {
        out.push(Planned::new(path, class, value));
    };
    add(
        &mut out,
        &["Header", "FirstFrameNo"],
        "AnyInt",
        Some(number(c3d.first_frame as f64, site)),
    );
    add(
        &mut out,
        &["Header", "LastFrameNo"],
        "AnyInt",
        Some(number(c3d.last_frame as f64, site)),
    );
    add(
        &mut out,
        &["Header", "VideoFrameRate"],
        "AnyVar",
        Some(number(c3d.frame_rate, site)),
    );
    add(
        &mut out,
        &["Header", "NoAnalogSamplesPer3DFrame"],
        "AnyInt",
        Some(number(c3d.analog_per_frame as f64, site)),
    );
    let times: Vec<f64> = (c3d.first_frame..=c3d.last_frame)
        .map(|frame| frame as f64 / c3d.frame_rate)
        .collect();
    // The frames' times (AMMR's residual weights are sampled at `Points.Abscissa.t`).
    add(
        &mut out,
        &["Points", "Abscissa", "t"],
        "AnyVector",
        Some(vector(&times, site)),
    );
    if !settings.has_weight_transition_time {
        add(
            &mut out,
            &["WeightTransitionTime"],
            "AnyVar",
            Some(number(DEFAULT_WEIGHT_TRANSITION_TIME, site)),
        );
    }
    let names = unique_names(&c3d.labels, &settings.unique);
    // The points' labels as the markers are named (**I**, as `AnalogLabels`): AnyMoCap's marker
    // drivers look their marker up in them and stop the load when it is missing.
    add(
        &mut out,
        &["PointLabels"],
        "AnyStringArray",
        Some(literal(
            ExprKind::Array(
                names
                    .iter()
                    .map(|marker| literal(ExprKind::Str(marker.clone()), site))
                    .collect(),
            ),
            site,
        )),
    );
    for (samples, marker) in c3d.points.iter().zip(&names) {
        // Per frame, −1 where the file marks the sample invalid (a gap) and 0 elsewhere:
        // what AnyMoCap compares with its threshold 0 to weigh a marker that drops out.
        let residual: Vec<f64> = samples
            .iter()
            .map(|sample| if sample.is_some() { 0.0 } else { -1.0 })
            .collect();
        let Some(samples) = filled(samples) else {
            continue;
        };
        add(
            &mut out,
            &["Points", "Markers", marker.as_str(), "Residual"],
            "AnyVector",
            Some(vector(&residual, site)),
        );
        let unfiltered: Vec<Vec<f64>> = (0..3)
            .map(|axis| samples.iter().map(|p| p[axis] * settings.scale).collect())
            .collect();
        let filtered = settings
            .filter
            .as_ref()
            .map(|(filter, zero_phase, automatic)| {
                let mut rows = unfiltered.clone();
                for row in &mut rows {
                    filter.apply(row, *zero_phase, *automatic);
                }
                rows
            });
        let (rows, before_filter) = match &filtered {
            Some(rows) => (rows, Some(unfiltered.as_slice())),
            None => (&unfiltered, None),
        };
        trajectory(
            &["Points", "Markers", marker.as_str()],
            &times,
            rows,
            before_filter,
            settings.spline_order,
            site,
            &mut out,
        );
    }
    // The analog channels (force plates, EMG): `AnalogLabels` names each as an AnyScript
    // name and `Analog.Data.<name>` holds its samples (**I**: AMMR finds a channel by
    // `CompleteNameOf(&Analog.DataFiltered) + "." + AnalogLabels[i]`, so the labels are the
    // objects' names); `Analog.DataFiltered` is made once the header is in the model
    // ([`add_filtered_channels`]).
    let channels = unique_names(&c3d.analog_labels, &settings.unique);
    add(
        &mut out,
        &["AnalogLabels"],
        "AnyStringArray",
        Some(literal(
            ExprKind::Array(
                channels
                    .iter()
                    .map(|channel| literal(ExprKind::Str(channel.clone()), site))
                    .collect(),
            ),
            site,
        )),
    );
    for (samples, channel) in c3d.analog.iter().zip(&channels) {
        add(
            &mut out,
            &["Analog", "Data", channel.as_str()],
            "AnyVector",
            Some(vector(samples, site)),
        );
    }
    let mut groups_seen = HashSet::new();
    for parameter in &c3d.parameters {
        let (group, parameter_name) = (object_name(&parameter.group), object_name(&parameter.name));
        // A parameter met twice keeps its first value.
        if !groups_seen.insert((group.clone(), parameter_name.clone())) {
            continue;
        }
        let value = match &parameter.value {
            ParameterValue::Numbers(values) => nested(values, &parameter.dimensions, site),
            ParameterValue::Text(texts) if texts.len() == 1 && parameter.dimensions.len() <= 1 => {
                literal(ExprKind::Str(texts[0].clone()), site)
            }
            ParameterValue::Text(texts) => literal(
                ExprKind::Array(
                    texts
                        .iter()
                        .map(|text| literal(ExprKind::Str(text.clone()), site))
                        .collect(),
                ),
                site,
            ),
        };
        add(
            &mut out,
            &["Groups", group.as_str(), parameter_name.as_str(), "Data"],
            "AnyVar",
            Some(value),
        );
    }
    out
}

/// The samples of a trajectory and its interpolation under `prefix`: `Pos`, one row per frame
/// (**I**: AMMR reads a marker's `Pos'` as the rows of its positions), and `PosInterpol`, the
/// `AnyFunInterpol` of time through the filtered samples, a B-spline of `spline_order` or
/// piecewise linear, with `TPtr` pointing to its `T`; `rows` holds the x, y and z samples the
/// interpolation goes through, `unfiltered` the samples before the object's filter, when it
/// has one.
///
/// `Pos` holds the samples before the filter (**I**: AnyMoCap's marker with its own cutoff
/// filters `Pos'` "instead of using the default filter" of the C3D object, so `Pos` is not
/// filtered already); `TPtr` is how AnyMoCap's filtered marker takes the times of the
/// trajectory (`TPtr = .MarkerDataRef.PosInterpol.TPtr;`, docs/mechanics.md §6, C-4).
pub(crate) fn trajectory(
    prefix: &[&str],
    times: &[f64],
    rows: &[Vec<f64>],
    unfiltered: Option<&[Vec<f64>]>,
    spline_order: Option<usize>,
    site: &Range<u32>,
    out: &mut Vec<Planned>,
) {
    let at = |last: &[&'static str]| -> Vec<&str> { prefix.iter().chain(last).copied().collect() };
    let path = |names: &[&str]| {
        literal(
            ExprKind::Path {
                dots: 0,
                segments: names
                    .iter()
                    .map(|text| Segment {
                        name: (*text).to_owned(),
                        range: site.clone(),
                    })
                    .collect(),
            },
            site,
        )
    };
    match unfiltered {
        // The samples before the filter, written as the interpolation's rows transposed: three
        // rows of numbers cost less than one small vector per frame.
        Some(unfiltered) => {
            let rows = unfiltered.iter().map(|row| vector(row, site)).collect();
            out.push(Planned::new(
                &at(&["Pos"]),
                "AnyMatrix",
                Some(literal(
                    ExprKind::Transpose(Box::new(literal(ExprKind::Array(rows), site))),
                    site,
                )),
            ));
        }
        // Without a filter `Pos` is the interpolation's data transposed, read when asked: the
        // samples are kept once.
        None => out.push(Planned {
            reads_parent: true,
            ..Planned::new(
                &at(&["Pos"]),
                "AnyMatrix",
                Some(literal(
                    ExprKind::Transpose(Box::new(path(&["PosInterpol", "Data"]))),
                    site,
                )),
            )
        }),
    }
    out.push(Planned::new(&at(&["PosInterpol"]), "AnyFunInterpol", None));
    match spline_order {
        Some(order) => {
            out.push(Planned::new(
                &at(&["PosInterpol", "Type"]),
                "AnyEnum",
                Some(name("Bspline", site)),
            ));
            out.push(Planned::new(
                &at(&["PosInterpol", "BsplineOrder"]),
                "AnyInt",
                Some(number(order as f64, site)),
            ));
        }
        None => out.push(Planned::new(
            &at(&["PosInterpol", "Type"]),
            "AnyEnum",
            Some(name("PiecewiseLinear", site)),
        )),
    }
    out.push(Planned::new(
        &at(&["PosInterpol", "T"]),
        "AnyVector",
        Some(vector(times, site)),
    ));
    out.push(Planned {
        reads_parent: true,
        ..Planned::new(
            &at(&["PosInterpol", "TPtr"]),
            "AnyObjectPtr",
            Some(literal(ExprKind::Pointer(Box::new(path(&["T"]))), site)),
        )
    });
    out.push(Planned::new(
        &at(&["PosInterpol", "Data"]),
        "AnyMatrix",
        Some(literal(
            ExprKind::Array(rows.iter().map(|row| vector(row, site)).collect()),
            site,
        )),
    ));
}

/// Adds `planned` under `object`, each at its path: the folders on the way are those already
/// there, or new `AnyFolder`s, closed where `closed` says so (given the path and the folder).
pub(crate) fn add_planned(
    model: &mut Model,
    object: ObjectId,
    planned: Vec<Planned>,
    site: &Range<u32>,
    closed: impl Fn(&[String], &str) -> bool,
) {
    for item in planned {
        let mut parent = object;
        let Some((name, folders)) = item.path.split_last() else {
            continue;
        };
        for folder in folders {
            parent = match model.child(parent, folder) {
                Some(existing) => existing,
                None => {
                    let closed = closed(&item.path, folder);
                    model.add_generated(parent, folder, "AnyFolder", None, site.clone(), closed)
                }
            };
        }
        match item.value {
            Some(value) if item.reads_parent => {
                model.add_generated_reading_parent(parent, name, item.class, value, site.clone());
            }
            value => {
                model.add_generated(parent, name, item.class, value, site.clone(), false);
            }
        }
    }
}

/// Whether an edit of `changed` can change what [`add_c3d_objects`] made from `inputs`.
pub(crate) fn touches(inputs: &Arc<Vec<ObjectId>>, changed: &[ObjectId]) -> bool {
    changed.iter().any(|id| inputs.binary_search(id).is_ok())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_become_unique_anyscript_names() {
        let labels = ["L000", "LASI:1", "3rd", "L000", "L000", ""].map(String::from);
        assert_eq!(
            unique_names(&labels, "_"),
            ["L000", "LASI_1", "_3rd", "L000_1", "L000_2", "_"]
        );
    }

    #[test]
    fn gaps_are_filled_linearly_and_held_at_the_ends() {
        let samples = [
            None,
            Some([0.0, 0.0, 0.0]),
            None,
            None,
            Some([3.0, 6.0, -3.0]),
            None,
        ];
        let filled = filled(&samples).expect("valid samples");
        assert_eq!(filled[0], [0.0; 3]);
        assert_eq!(filled[2], [1.0, 2.0, -1.0]);
        assert_eq!(filled[3], [2.0, 4.0, -2.0]);
        assert_eq!(filled[5], [3.0, 6.0, -3.0]);
        assert!(super::filled(&[None, None]).is_none());
    }
}
