//! Evaluation of load-time constants: numbers, strings, vectors, matrices and tensors, the
//! arithmetic of AnyScript with broadcasting, `'` and `^`, references to other objects, and the
//! built-in functions that models use at load time. Values are computed lazily, once per object,
//! with cycle detection.
//!
//! What cannot be known before a study runs (a segment's position, a measure's value) evaluates
//! to [`Value::Unknown`], and so does anything this evaluator does not model; only definite
//! mistakes are reported (a division by zero, a function given the wrong number of arguments, a
//! vector of the wrong length for a member that must be a 3-vector, a value defined by itself).

mod builtin;
mod filter;
mod interpol;
mod transform;
mod types;
mod values;

use rustc_hash::FxHashMap as HashMap;
use std::ops::Range;
use std::sync::Arc;

pub use builtin::{Builtin, builtin, builtins};
pub use transform::{Kernel, LandmarkMode, Transform};
pub use values::flatten;

use crate::catalog::Catalog;
use crate::datafile::DataFiles;
use crate::interp::Interpolation;
use crate::model::ast::{BinaryOp, UnaryOp};
use crate::model::{
    Expr, ExprKind, FrameId, Model, ObjectId, ObjectKind, Resolution, Segment, ValueSite,
};
use values::{compare, from_matrix, map_numbers, matrix, multiply, transpose, vector, zip_numbers};

/// A value.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// A number (integers too).
    Number(f64),
    /// A string.
    Str(String),
    /// A vector, or a matrix as a vector of rows, or a tensor of any rank.
    Array(Vec<Value>),
    /// A pointer to an object (`&Main.Study`).
    Pointer(ObjectId),
    /// Not known at load time.
    Unknown,
}

impl Value {
    /// The shape of a numeric array: `[]` for a number, `[3]` for a 3-vector, `[3, 3]` for a
    /// matrix; `None` for ragged arrays, strings and unknowns.
    pub fn shape(&self) -> Option<Vec<usize>> {
        // The shape is read down the first items, then every item is checked against it: a
        // shape per item, compared with the first's, allocated once per element of a matrix.
        let mut shape = Vec::new();
        let mut value = self;
        loop {
            match value {
                Value::Number(_) => break,
                Value::Array(items) => {
                    shape.push(items.len());
                    match items.first() {
                        Some(first) => value = first,
                        None => break,
                    }
                }
                _ => return None,
            }
        }
        self.has_shape(&shape).then_some(shape)
    }

    /// Whether this is a numeric array of exactly `shape` (a number for `[]`).
    fn has_shape(&self, shape: &[usize]) -> bool {
        match (self, shape.split_first()) {
            (Value::Number(_), None) => true,
            (Value::Array(items), Some((&len, inner))) => {
                items.len() == len && items.iter().all(|item| item.has_shape(inner))
            }
            _ => false,
        }
    }

    /// The number, if this is one.
    pub fn as_number(&self) -> Option<f64> {
        match self {
            Value::Number(value) => Some(*value),
            _ => None,
        }
    }

    /// A short description for messages: `a number`, `a vector of 2 elements`, `a 2x3 matrix`.
    pub fn describe(&self) -> String {
        match self.shape() {
            Some(shape) if shape.is_empty() => "a number".to_owned(),
            Some(shape) if shape.len() == 1 => format!("a vector of {} elements", shape[0]),
            Some(shape) if shape.len() == 2 => format!("a {}x{} matrix", shape[0], shape[1]),
            Some(shape) => format!("an array of shape {shape:?}"),
            None => match self {
                Value::Str(_) => "a string".to_owned(),
                Value::Pointer(_) => "an object pointer".to_owned(),
                _ => "a value".to_owned(),
            },
        }
    }
}

/// A definite mistake found while evaluating.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Problem {
    /// Unit range of the expression at fault.
    pub range: Range<u32>,
    /// Stable code.
    pub code: &'static str,
    /// Message.
    pub message: String,
    /// The object whose value holds the expression at fault.
    pub owner: Option<ObjectId>,
}

/// Evaluates the values of a model's objects.
pub struct Evaluator<'a> {
    model: &'a Model,
    catalog: &'a Catalog,
    memo: HashMap<ObjectId, Value>,
    active: Vec<ObjectId>,
    problems: Vec<Problem>,
    /// The objects whose value has the wrong fixed shape (reported once, at the object): an
    /// operator that reads one of them is not reported again.
    misshapen: Vec<ObjectId>,
    depth: usize,
    /// (reader, read) for every value read while another was evaluated, when asked for.
    reads: Option<Vec<(ObjectId, ObjectId)>>,
    /// What calling an object gives (`..Study.MaxAct()`: the output function's series).
    call_values: HashMap<ObjectId, Value>,
    /// Values of members no statement assigns (a study's `tArray` after its run).
    member_values: HashMap<(ObjectId, String), Value>,
    /// The transformations of `AnyFunTransform3D` objects, once built (`None`: not known at
    /// load time).
    transforms: HashMap<ObjectId, Option<Arc<Transform>>>,
    /// The data files the analysis read (`FileName` tables), when the evaluator was given
    /// them ([`Self::with_data_files`]).
    data_files: Option<&'a DataFiles>,
    /// The interpolations of `AnyFunInterpol` objects called at load time, once built
    /// (`None`: not known at load time).
    interpolations: HashMap<ObjectId, Option<Arc<Interpolation>>>,
}

const MAX_DEPTH: usize = 200;

impl<'a> Evaluator<'a> {
    /// An evaluator over `model`.
    pub fn new(model: &'a Model, catalog: &'a Catalog) -> Self {
        Evaluator {
            model,
            catalog,
            memo: HashMap::default(),
            active: Vec::new(),
            problems: Vec::new(),
            misshapen: Vec::new(),
            depth: 0,
            reads: None,
            call_values: HashMap::default(),
            member_values: HashMap::default(),
            transforms: HashMap::default(),
            data_files: None,
            interpolations: HashMap::default(),
        }
    }

    /// This evaluator, reading the tables of `data_files` (the analysis's) where an
    /// `AnyFunInterpol` names a `FileName` instead of giving `T` and `Data`, so that a call
    /// of it at load time (`r0 = .MarkerData(Main.Study.tStart);`) is a number. Without
    /// them such a call is not known at load time.
    pub fn with_data_files(mut self, data_files: &'a DataFiles) -> Self {
        self.data_files = Some(data_files);
        self
    }

    /// Gives object `id` the value `value` in place of its expression's, for everything
    /// evaluated from now on (a design variable's value in a parameter or optimisation
    /// study). Call it before anything reads `id`: values already read are not recomputed.
    pub fn set_value(&mut self, id: ObjectId, value: Value) {
        self.memo.insert(id, value);
    }

    /// Makes the call `f()` of object `id` give `value` (an `AnyOutputFun` after its study
    /// ran: the series it recorded).
    pub fn set_call_value(&mut self, id: ObjectId, value: Value) {
        self.call_values.insert(id, value);
    }

    /// Gives member `name` of `owner`, which no statement assigns, the value `value` (a
    /// study's `tArray` after its run).
    pub fn set_member_value(&mut self, owner: ObjectId, name: &str, value: Value) {
        self.member_values.insert((owner, name.to_owned()), value);
    }

    /// Records from now on which object's value reads which (see [`Self::take_reads`]).
    pub fn record_reads(&mut self) {
        self.reads.get_or_insert_with(Vec::new);
    }

    /// The (reader, read) pairs recorded, sorted and without repeats.
    pub fn take_reads(&mut self) -> Vec<(ObjectId, ObjectId)> {
        let mut reads = self.reads.take().unwrap_or_default();
        reads.sort_unstable();
        reads.dedup();
        reads
    }

    /// The site whose value an object takes: the first plain `=`, else a `#var` default (the
    /// last one), else the first `??=`.
    pub fn winning_site(model: &Model, id: ObjectId) -> Option<&ValueSite> {
        let values = &model.object(id).values;
        values
            .iter()
            .find(|site| !site.optional && !site.var && !site.class_default)
            .or_else(|| {
                values
                    .iter()
                    .rev()
                    .find(|site| site.var && !site.class_default)
            })
            .or_else(|| {
                values
                    .iter()
                    .find(|site| site.optional && !site.class_default)
            })
    }

    /// The class default of an unassigned member, where the catalog gives it as a number or a
    /// list of numbers (`sCoM` of a segment is `{0,0,0}`); unknown otherwise.
    fn class_default(&self, id: ObjectId) -> Value {
        let object = self.model.object(id);
        if object.kind != ObjectKind::Member {
            return Value::Unknown;
        }
        let Some(parent) = object.parent else {
            return Value::Unknown;
        };
        self.member_default(&self.model.object(parent).class, &object.name)
    }

    /// The default of member `name` of `class`, where the catalog gives it as numbers.
    /// A study's `tArray` that no statement sets: `nStep` times from `tStart` to `tEnd`, both
    /// included, with the defaults the mechanics takes (0, 1 and 100), as AnyBody has it
    /// before the study runs (AnyMoCap sizes its default joint angles by the marker tracking's
    /// `tArray`). Unknown for an object that is no study, or a time that is not known.
    fn study_times(&mut self, study: ObjectId) -> Value {
        if !self
            .catalog
            .is_subclass_of(&self.model.object(study).class, "AnyTimeStudy")
        {
            return Value::Unknown;
        }
        let mut number = |name: &str, default: f64| match self.model.child(study, name) {
            None => Some(default),
            Some(member) => self.object_value(member).as_number(),
        };
        let (Some(start), Some(end), Some(steps)) = (
            number("tStart", 0.0),
            number("tEnd", 1.0),
            number("nStep", 100.0),
        ) else {
            return Value::Unknown;
        };
        if !(steps >= 1.0 && steps.fract() == 0.0 && steps <= 1e6) {
            return Value::Unknown;
        }
        let n = steps as usize;
        if n == 1 {
            return Value::Array(vec![Value::Number(start)]);
        }
        Value::Array(
            (0..n)
                .map(|i| Value::Number(start + (end - start) * i as f64 / (n - 1) as f64))
                .collect(),
        )
    }

    fn member_default(&self, class: &str, name: &str) -> Value {
        if !self.catalog.may_have_default(name) {
            return Value::Unknown;
        }
        self.catalog
            .member(class, name)
            .and_then(|found| found.member.default.as_deref())
            .and_then(numeric_literal)
            .unwrap_or(Value::Unknown)
    }

    /// The default of a member of a member that the model does not set
    /// (`Kinematics.ApproxVelAccPerturb` of a study that sets nothing of its `Kinematics`):
    /// the path past the last object, `owner`, walked through the catalog's member classes.
    fn nested_member_default(
        &self,
        frame: FrameId,
        dots: u32,
        segments: &[Segment],
        owner: ObjectId,
    ) -> Value {
        let class = &self.model.object(owner).class;
        for split in (0..segments.len()).rev() {
            let reaches_owner = if split == 0 {
                let mut scope = Some(frame);
                for _ in 0..dots {
                    scope = scope.and_then(|f| self.model.frame(f).parent);
                }
                scope.is_some_and(|f| self.model.frame(f).object == owner)
            } else {
                self.model
                    .resolve(frame, dots, &segments[..split], self.catalog)
                    == Resolution::Object(owner)
            };
            if !reaches_owner {
                continue;
            }
            let rest: Vec<&str> = segments[split..].iter().map(|s| s.name.as_str()).collect();
            if rest.len() < 2 {
                return Value::Unknown;
            }
            let Ok(found) = self.catalog.member_path(class, &rest.join(".")) else {
                return Value::Unknown;
            };
            return found
                .last()
                .and_then(|last| last.member.default.as_deref())
                .and_then(numeric_literal)
                .unwrap_or(Value::Unknown);
        }
        Value::Unknown
    }

    /// The value of object `id`.
    pub fn object_value(&mut self, id: ObjectId) -> Value {
        if let (Some(reads), Some(&reader)) = (&mut self.reads, self.active.last()) {
            reads.push((reader, id));
        }
        if let Some(value) = self.memo.get(&id) {
            return value.clone();
        }
        let object = self.model.object(id);
        if object.kind == ObjectKind::Reference {
            return match self.model.follow(id, self.catalog) {
                Some(target) if target != id => self.object_value(target),
                _ => Value::Unknown,
            };
        }
        if self.active.contains(&id) {
            if let Some(site) = Self::winning_site(self.model, id) {
                let name = self.model.absolute_name(id);
                self.problem_of(
                    Some(id),
                    site.expr_range(),
                    "eval-cycle",
                    format!("{name} : the value depends on itself"),
                );
            }
            self.memo.insert(id, Value::Unknown);
            return Value::Unknown;
        }
        let Some(site) = Self::winning_site(self.model, id) else {
            let value = self.class_default(id);
            self.memo.insert(id, value.clone());
            return value;
        };
        let (expr, frame) = (site.expr(), site.frame);
        if self.depth > MAX_DEPTH {
            return Value::Unknown;
        }
        self.active.push(id);
        self.depth += 1;
        let value = self.eval(&expr, frame);
        self.depth -= 1;
        self.active.pop();
        if self.wrong_fixed_shape(id, &value) {
            self.misshapen.push(id);
        }
        self.memo.insert(id, value.clone());
        value
    }

    /// Whether `value` of the object `id`, a class of one shape (`AnyVec3`, `AnyMat33`), has
    /// another shape; if so, the `wrong-dimension` problem is recorded.
    #[inline(never)]
    fn wrong_fixed_shape(&mut self, id: ObjectId, value: &Value) -> bool {
        let object = self.model.object(id);
        let expected = match &*object.class {
            "AnyVec3" => [3].as_slice(),
            "AnyMat33" => [3, 3].as_slice(),
            _ => return false,
        };
        let Some(shape) = value.shape() else {
            return false;
        };
        if shape == expected {
            return false;
        }
        let Some(site) = Self::winning_site(self.model, id) else {
            return false;
        };
        let what = if expected.len() == 1 {
            "a 3-vector"
        } else {
            "a 3x3 matrix"
        };
        let message = format!(
            "{} : expected {what} ({}), got {}",
            object.name,
            object.class,
            value.describe()
        );
        self.problem_of(Some(id), site.expr_range(), "wrong-dimension", message);
        true
    }

    /// The value of the one argument of a call of the function object `id`, or `None` (with a
    /// `function-arguments` problem that says what `id` takes) when the call has another number.
    fn one_argument(
        &mut self,
        id: ObjectId,
        args: &[Expr],
        frame: FrameId,
        range: Range<u32>,
        takes: &str,
    ) -> Option<Value> {
        let mut values: Vec<Value> = args.iter().map(|arg| self.eval(arg, frame)).collect();
        if values.len() == 1 {
            return values.pop();
        }
        let name = self.model.absolute_name(id);
        self.problem(
            range,
            "function-arguments",
            format!("{name} takes 1 argument ({takes}), {} given", values.len()),
        );
        None
    }

    fn problem(&mut self, range: Range<u32>, code: &'static str, message: String) {
        self.problem_of(self.active.last().copied(), range, code, message);
    }

    fn problem_of(
        &mut self,
        owner: Option<ObjectId>,
        range: Range<u32>,
        code: &'static str,
        message: String,
    ) {
        let problem = Problem {
            range,
            code,
            message,
            owner,
        };
        if !self.problems.contains(&problem) {
            self.problems.push(problem);
        }
    }

    /// Evaluates every object and checks the shapes of vector and matrix members; returns the
    /// problems found.
    pub fn check_all(&mut self) -> Vec<Problem> {
        let ids = (0..self.model.objects().len()).map(|index| ObjectId(index as u32));
        self.check_objects(ids)
    }

    /// [`Self::check_all`] for the objects `ids` only (in the order given; the values they
    /// read are evaluated too, and their problems reported as well).
    pub fn check_objects(&mut self, ids: impl Iterator<Item = ObjectId>) -> Vec<Problem> {
        for id in ids {
            let object = self.model.object(id);
            if object.values.is_empty() || object.kind == ObjectKind::Reference {
                continue;
            }
            let value = self.object_value(id);
            if let Some((code, message)) = types::type_problem(
                &object.class,
                object.kind,
                || self.is_scalar_member(id),
                &object.name,
                &value,
            ) && let Some(site) = Self::winning_site(self.model, id)
            {
                self.problem_of(Some(id), site.expr_range(), code, message);
                continue;
            }
            if let Some((range, message)) = self.object_given_as_value(id, &value) {
                self.problem_of(Some(id), range, "wrong-type", message);
                continue;
            }
            // A value of the wrong fixed shape was reported when it was evaluated
            // (`wrong_fixed_shape`).
        }
        std::mem::take(&mut self.problems)
    }

    /// Whether `id` is a built-in member the catalog marks as holding one number.
    fn is_scalar_member(&self, id: ObjectId) -> bool {
        let object = self.model.object(id);
        if object.kind != ObjectKind::Member {
            return false;
        }
        object.parent.is_some_and(|parent| {
            self.catalog
                .member(&self.model.object(parent).class, &object.name)
                .is_some_and(|found| found.member.scalar)
        })
    }

    /// Where and why a value object's whole value is the path of an object that holds no
    /// value (`tEnd = .ArmModel;`, a folder or a segment where a number belongs): AnyBody
    /// cannot give it a value, whatever the catalog knows of the object's class.
    fn object_given_as_value(&self, id: ObjectId, value: &Value) -> Option<(Range<u32>, String)> {
        let object = self.model.object(id);
        // The evaluator gives the path of an object without a value as a pointer to it.
        if !matches!(value, Value::Unknown | Value::Pointer(_))
            || !matches!(object.kind, ObjectKind::Declared | ObjectKind::Member)
            || !types::is_value_class(&object.class)
        {
            return None;
        }
        let site = Self::winning_site(self.model, id)?;
        let ExprKind::Path { dots, segments } = &site.expr_unplaced().kind else {
            return None;
        };
        let Resolution::Object(target) =
            self.model
                .resolve(site.frame, *dots, segments, self.catalog)
        else {
            return None;
        };
        let target_object = self.model.object(target);
        let holds_no_value = target_object.kind == ObjectKind::Declared
            && target_object.values.is_empty()
            && self
                .catalog
                .class(&target_object.class)
                .is_some_and(|class| class.folder_like && class.value_class.is_none());
        holds_no_value.then(|| {
            let message = format!(
                "{} : expected a value ({}), got the object {} ({})",
                object.name,
                object.class,
                self.model.absolute_name(target),
                target_object.class
            );
            (site.expr_range(), message)
        })
    }

    /// Evaluates an expression read in `frame`.
    pub fn eval(&mut self, expr: &Expr, frame: FrameId) -> Value {
        match &expr.kind {
            ExprKind::Number(value) => Value::Number(*value),
            ExprKind::Str(text) => Value::Str(text.clone()),
            ExprKind::Array(items) => {
                Value::Array(items.iter().map(|item| self.eval(item, frame)).collect())
            }
            ExprKind::Path { dots, segments } => {
                match self.model.resolve(frame, *dots, segments, self.catalog) {
                    Resolution::Object(id) => {
                        let object = self.model.object(id);
                        if !object.values.is_empty() {
                            self.object_value(id)
                        } else {
                            match self.class_default(id) {
                                Value::Unknown => Value::Pointer(id),
                                default => default,
                            }
                        }
                    }
                    Resolution::Member { owner, name, .. } => {
                        match self.member_values.get(&(owner, name.clone())) {
                            Some(value) => value.clone(),
                            None if name == "tArray" => self.study_times(owner),
                            None => self.member_default(&self.model.object(owner).class, &name),
                        }
                    }
                    Resolution::Global(name) => constant(&name),
                    Resolution::Unverified { owner, .. } => {
                        // A plain name read in an object of a class known in part may be a
                        // member of an enclosing object that the run has given a value
                        // (`Reaction = {Type = repmat(nDim, Off);};` reads the driver's nDim).
                        if *dots == 0
                            && let [segment] = segments.as_slice()
                            && !self.member_values.is_empty()
                        {
                            let mut scope = Some(owner);
                            while let Some(current) = scope {
                                if let Some(value) =
                                    self.member_values.get(&(current, segment.name.clone()))
                                {
                                    return value.clone();
                                }
                                scope = self.model.object(current).parent;
                            }
                        }
                        self.nested_member_default(frame, *dots, segments, owner)
                    }
                    _ => Value::Unknown,
                }
            }
            ExprKind::Pointer(inner) => match &inner.kind {
                ExprKind::Path { dots, segments } => {
                    match self.model.resolve(frame, *dots, segments, self.catalog) {
                        Resolution::Object(id) => Value::Pointer(id),
                        _ => Value::Unknown,
                    }
                }
                _ => Value::Unknown,
            },
            ExprKind::Unary(op, inner) => {
                let value = self.eval(inner, frame);
                match op {
                    UnaryOp::Plus => value,
                    UnaryOp::Neg => map_numbers(&value, &|x| -x),
                    UnaryOp::Not => map_numbers(&value, &|x| f64::from(u8::from(x == 0.0))),
                }
            }
            ExprKind::Binary(op, left, right) => {
                let a = self.eval(left, frame);
                let b = self.eval(right, frame);
                // `a*b'` of two vectors is a row times a column: their inner product
                // (`cross(d1, d2)*d'` is a sign test in AMMR). Without the `'` the product
                // stays element-wise.
                if *op == BinaryOp::Mul
                    && matches!(right.kind, ExprKind::Transpose(_))
                    && let (Some(x), Some(y)) = (vector(&a), vector(&b))
                    && x.len() == y.len()
                    && a.shape().is_some_and(|s| s.len() == 1)
                {
                    return Value::Number(x.iter().zip(&y).map(|(p, q)| p * q).sum());
                }
                // `v'*M` with M of one row: a column times a row, their outer product (AMMR's
                // `NewCoordSys_sRel'*{Unit_Array}` repeats a point once per column).
                if *op == BinaryOp::Mul
                    && a.shape().is_some_and(|s| s.len() == 1)
                    && b.shape().is_some_and(|s| s.len() == 2 && s[0] == 1)
                    && self.is_column(left, frame)
                    && let (Some(column), Some(rows)) = (vector(&a), matrix(&b))
                    && column.len() * rows[0].len() <= 10_000_000
                {
                    return from_matrix(
                        column
                            .iter()
                            .map(|x| rows[0].iter().map(|y| x * y).collect())
                            .collect(),
                    );
                }
                self.binary(*op, (a, left), (b, right), frame, expr.range.clone())
            }
            ExprKind::Transpose(inner) => transpose(self.eval(inner, frame)),
            ExprKind::Index(object, index) => {
                let value = self.eval(object, frame);
                let index = self.eval(index, frame);
                match (value, index.as_number()) {
                    (Value::Array(items), Some(i)) => {
                        if i >= 0.0
                            && i.fract() == 0.0
                            && let Some(item) = items.get(i as usize)
                        {
                            return item.clone();
                        }
                        // An empty array is most often a search that found none of the
                        // built-in members AnyBody has: its size is in doubt.
                        if !items.is_empty() {
                            self.index_out_of_range(expr.range.clone(), i, items.len());
                        }
                        Value::Unknown
                    }
                    _ => Value::Unknown,
                }
            }
            ExprKind::Call(callee, args) => self.call(callee, args, frame, expr.range.clone()),
            _ => Value::Unknown,
        }
    }

    #[cold]
    #[inline(never)]
    fn index_out_of_range(&mut self, range: Range<u32>, index: f64, len: usize) {
        let valid = match len {
            1 => "the value has 1 element, index 0".to_owned(),
            n => format!("the value has {n} elements, indices 0 to {}", n - 1),
        };
        self.problem(
            range,
            "index-out-of-range",
            format!("Index {index} is out of range: {valid}"),
        );
    }

    /// Whether `expr` is a vector transposed into a column (`v'`, also scaled: `k*v'`,
    /// `-v'`): AnyScript's vectors have no orientation until `'` gives them one.
    fn is_column(&mut self, expr: &Expr, frame: FrameId) -> bool {
        match &expr.kind {
            ExprKind::Transpose(inner) => {
                !matches!(inner.kind, ExprKind::Transpose(_))
                    && self
                        .eval(inner, frame)
                        .shape()
                        .is_some_and(|s| s.len() == 1)
            }
            ExprKind::Unary(UnaryOp::Neg | UnaryOp::Plus, inner) => self.is_column(inner, frame),
            ExprKind::Binary(BinaryOp::Mul | BinaryOp::Div, left, right) => {
                let scalar = |this: &mut Self, e: &Expr| this.eval(e, frame).as_number().is_some();
                (self.is_column(left, frame) && scalar(self, right))
                    || (scalar(self, left) && self.is_column(right, frame))
            }
            _ => false,
        }
    }

    /// `a op b`; `right` is the right operand's range and `whole` the expression's. Kept out
    /// of [`Self::eval`] so that the recursion's frame stays small (deep models).
    #[inline(never)]
    fn binary(
        &mut self,
        op: BinaryOp,
        (a, left): (Value, &Expr),
        (b, right): (Value, &Expr),
        frame: FrameId,
        whole: Range<u32>,
    ) -> Value {
        let result = self.combined(op, &a, &b, right.range.clone());
        if result != Value::Unknown {
            return result;
        }
        if let Some(message) = values::text_unfit(op, &a, &b) {
            if !self.reads_mistyped(left, frame) && !self.reads_mistyped(right, frame) {
                self.problem(whole, "wrong-type", message);
            }
        } else if let Some(message) = values::shapes_unfit(op, &a, &b)
            && !self.reads_misshapen(left, frame)
            && !self.reads_misshapen(right, frame)
        {
            self.problem(whole, "wrong-dimension", message);
        }
        result
    }

    /// The objects the paths in `expr` name, each as named and as followed through
    /// references.
    fn objects_read(&self, expr: &Expr, frame: FrameId) -> Vec<(ObjectId, ObjectId)> {
        let mut read = Vec::new();
        expr.walk(&mut |inner| {
            if let ExprKind::Path { dots, segments } = &inner.kind
                && let Resolution::Object(id) =
                    self.model.resolve(frame, *dots, segments, self.catalog)
            {
                read.push((id, self.model.follow(id, self.catalog).unwrap_or(id)));
            }
        });
        read
    }

    /// Whether `expr` reads an object whose value has the wrong fixed shape, which was
    /// reported at that object.
    fn reads_misshapen(&self, expr: &Expr, frame: FrameId) -> bool {
        !self.misshapen.is_empty()
            && (self.objects_read(expr, frame).into_iter()).any(|(id, target)| {
                self.misshapen.contains(&target) || self.misshapen.contains(&id)
            })
    }

    /// Whether `expr` reads a value object whose value its class cannot hold (`AnyVar L =
    /// "0.4";`), which is reported at that object.
    fn reads_mistyped(&mut self, expr: &Expr, frame: FrameId) -> bool {
        self.objects_read(expr, frame).into_iter().any(|(_, id)| {
            let value = self.object_value(id);
            let object = self.model.object(id);
            types::type_problem(
                &object.class,
                object.kind,
                || self.is_scalar_member(id),
                &object.name,
                &value,
            )
            .is_some()
        })
    }

    fn combined(&mut self, op: BinaryOp, a: &Value, b: &Value, right: Range<u32>) -> Value {
        match op {
            BinaryOp::Add => {
                if let (Value::Str(x), Value::Str(y)) = (a, b) {
                    return Value::Str(format!("{x}{y}"));
                }
                zip_numbers(a, b, &|x, y| x + y)
            }
            BinaryOp::Sub => zip_numbers(a, b, &|x, y| x - y),
            BinaryOp::Mul => multiply(a, b),
            BinaryOp::Div => {
                if b.as_number() == Some(0.0) && a.shape().is_some() {
                    self.problem(right, "division-by-zero", "Division by zero".to_owned());
                    return Value::Unknown;
                }
                zip_numbers(a, b, &|x, y| x / y)
            }
            BinaryOp::Pow => zip_numbers(a, b, &f64::powf),
            BinaryOp::Eq => compare(a, b, |o| o == std::cmp::Ordering::Equal),
            BinaryOp::Ne => compare(a, b, |o| o != std::cmp::Ordering::Equal),
            BinaryOp::Lt => compare(a, b, |o| o == std::cmp::Ordering::Less),
            BinaryOp::Gt => compare(a, b, |o| o == std::cmp::Ordering::Greater),
            BinaryOp::Le => compare(a, b, |o| o != std::cmp::Ordering::Greater),
            BinaryOp::Ge => compare(a, b, |o| o != std::cmp::Ordering::Less),
            BinaryOp::And => zip_numbers(a, b, &|x, y| f64::from(u8::from(x != 0.0 && y != 0.0))),
            BinaryOp::Or => zip_numbers(a, b, &|x, y| f64::from(u8::from(x != 0.0 || y != 0.0))),
        }
    }

    fn call(&mut self, callee: &Expr, args: &[Expr], frame: FrameId, range: Range<u32>) -> Value {
        // The object the callee names, if it names one: a value given for the call, a
        // transformation or an interpolation.
        let named = match &callee.kind {
            ExprKind::Path { dots, segments } => {
                match self.model.resolve(frame, *dots, segments, self.catalog) {
                    Resolution::Object(id) => self.model.follow(id, self.catalog),
                    _ => None,
                }
            }
            _ => None,
        };
        if let Some(target) = named {
            if args.is_empty()
                && let Some(value) = self.call_values.get(&target)
            {
                return value.clone();
            }
            let class = &self.model.object(target).class;
            if self.catalog.is_subclass_of(class, "AnyFunTransform3D") {
                return self.transform_call(target, args, frame, range);
            }
            if self.catalog.is_subclass_of(class, "AnyFunInterpol") {
                return self.interpolation_call(target, args, frame, range);
            }
            if self
                .catalog
                .is_subclass_of(class, "AnyFunButterworthFilter")
            {
                return self.filter_call(target, args, frame, range);
            }
        }
        let ExprKind::Path { dots: 0, segments } = &callee.kind else {
            for arg in args {
                self.eval(arg, frame);
            }
            return Value::Unknown;
        };
        if segments.len() != 1 {
            return Value::Unknown;
        }
        let name = segments[0].name.as_str();
        // A name the model declares (an AnyFunInterpol, an AnySearchFun) is called at run time.
        if !matches!(
            self.model.resolve(frame, 0, segments, self.catalog),
            Resolution::Global(_)
        ) {
            return Value::Unknown;
        }
        let Some(info) = self.catalog.function(name) else {
            return Value::Unknown;
        };
        let count = args.len() as u32;
        if !info.accepts(count) {
            let expected = match info.max_args {
                Some(max) if max == info.min_args => format!("{max}"),
                Some(max) => format!("{} to {max}", info.min_args),
                None => format!("at least {}", info.min_args),
            };
            let noun = if expected == "1" {
                "argument"
            } else {
                "arguments"
            };
            self.problem(
                range,
                "function-arguments",
                format!(
                    "{name} takes {expected} {noun}, {count} given: {}",
                    info.signature
                ),
            );
            return Value::Unknown;
        }
        let values: Vec<Value> = args.iter().map(|arg| self.eval(arg, frame)).collect();
        match name {
            "ObjSearchRecursive" => return self.search_recursive(&values, frame),
            "ObjSearch" => return self.search(&values, frame),
            "CompleteNameOf" => return self.complete_name(&values),
            "Obj2Num" => return self.pointed_values(&values),
            _ => {}
        }
        builtin(name, &values)
    }
}

fn constant(name: &str) -> Value {
    match name {
        "pi" => Value::Number(std::f64::consts::PI),
        "On" => Value::Number(1.0),
        "Off" => Value::Number(0.0),
        "x" => Value::Number(0.0),
        "y" => Value::Number(1.0),
        "z" => Value::Number(2.0),
        // The limits of the number types (**I**: a C++ double's and a 32-bit int's; `MinVal`
        // as the most negative value, as AMMR's `TFileMax` starts a maximum from it).
        "AnyScript.Float.MaxVal" => Value::Number(f64::MAX),
        "AnyScript.Float.MinVal" => Value::Number(f64::MIN),
        "AnyScript.Int.MaxVal" => Value::Number(f64::from(i32::MAX)),
        "AnyScript.Int.MinVal" => Value::Number(f64::from(i32::MIN)),
        _ => Value::Unknown,
    }
}

/// A number or a brace list of numbers (`{0,0,0}`, `{{1,0},{0,1}}`), as the catalog writes
/// defaults; `None` for anything else.
fn numeric_literal(text: &str) -> Option<Value> {
    fn list(text: &str) -> Option<(Value, &str)> {
        let text = text.trim_start();
        if let Some(mut rest) = text.strip_prefix('{') {
            let mut items = Vec::new();
            loop {
                rest = rest.trim_start();
                if let Some(after) = rest.strip_prefix('}') {
                    return Some((Value::Array(items), after));
                }
                let (item, after) = list(rest)?;
                items.push(item);
                rest = after.trim_start();
                rest = rest.strip_prefix(',').unwrap_or(rest);
            }
        }
        let end = text
            .find(|c: char| !(c.is_ascii_digit() || matches!(c, '.' | '-' | '+' | 'e' | 'E')))
            .unwrap_or(text.len());
        let number = text[..end].parse::<f64>().ok()?;
        Some((Value::Number(number), &text[end..]))
    }
    let (value, rest) = list(text)?;
    rest.trim().is_empty().then_some(value)
}

#[cfg(test)]
mod tests {
    use super::builtin::objects::glob_match;
    use super::*;
    use crate::catalog::catalog;

    fn value_of(source: &str, path: &str) -> (Value, Vec<Problem>) {
        let tree = anyscript_syntax::parse::parse(source);
        let model = Model::build(&tree, source, catalog());
        let mut id = model.root();
        for name in path.split('.').skip(1) {
            id = model.child(id, name).expect("object exists");
        }
        let mut evaluator = Evaluator::new(&model, catalog());
        let value = evaluator.object_value(id);
        (value, evaluator.check_all())
    }

    /// Shapes of numbers, vectors, matrices, tensors and empty arrays; ragged and non-numeric
    /// arrays have none.
    #[test]
    fn shapes_of_arrays() {
        let n = Value::Number;
        let array = Value::Array;
        let row = |values: &[f64]| array(values.iter().copied().map(n).collect());
        assert_eq!(n(1.0).shape(), Some(vec![]));
        assert_eq!(row(&[1.0, 2.0, 3.0]).shape(), Some(vec![3]));
        let matrix = array(vec![row(&[1.0, 2.0]), row(&[3.0, 4.0]), row(&[5.0, 6.0])]);
        assert_eq!(matrix.shape(), Some(vec![3, 2]));
        assert_eq!(
            array(vec![matrix.clone(), matrix.clone()]).shape(),
            Some(vec![2, 3, 2])
        );
        assert_eq!(array(vec![]).shape(), Some(vec![0]));
        assert_eq!(
            array(vec![array(vec![]), array(vec![])]).shape(),
            Some(vec![2, 0])
        );
        assert_eq!(array(vec![row(&[1.0, 2.0]), row(&[3.0])]).shape(), None);
        assert_eq!(array(vec![row(&[1.0]), n(3.0)]).shape(), None);
        assert_eq!(array(vec![n(3.0), row(&[1.0])]).shape(), None);
        assert_eq!(
            array(vec![matrix.clone(), row(&[1.0, 2.0, 3.0])]).shape(),
            None
        );
        assert_eq!(row(&[1.0]).shape().map(|s| s.len()), Some(1));
        assert_eq!(array(vec![n(1.0), Value::Str("a".into())]).shape(), None);
        assert_eq!(array(vec![Value::Unknown]).shape(), None);
    }

    #[test]
    fn a_shape_is_given_only_to_regular_numeric_arrays() {
        let number = || Value::Number(1.0);
        let array = Value::Array;
        assert_eq!(number().shape(), Some(vec![]));
        assert_eq!(array(vec![]).shape(), Some(vec![0]));
        assert_eq!(
            array(vec![array(vec![]), array(vec![])]).shape(),
            Some(vec![2, 0])
        );
        let matrix = array(vec![
            array(vec![number(), number(), number()]),
            array(vec![number(), number(), number()]),
        ]);
        assert_eq!(matrix.shape(), Some(vec![2, 3]));
        // Ragged: a shorter row, a row that is a number, a number that is a row, a string.
        let ragged = [
            array(vec![array(vec![number(), number()]), array(vec![number()])]),
            array(vec![array(vec![number()]), number()]),
            array(vec![number(), array(vec![number()])]),
            array(vec![array(vec![]), number()]),
            array(vec![number(), Value::Str("a".into())]),
            array(vec![Value::Str("a".into())]),
            Value::Str("a".into()),
        ];
        for value in ragged {
            assert_eq!(value.shape(), None, "{value:?}");
        }
    }

    #[test]
    fn an_object_that_holds_no_value_is_no_value() {
        let source = "Main = {
            AnyFolder F = { AnyVar q = 1; };
            AnyVar B = Main.F;
            AnyVar C = Main.F.q;
        };";
        let (_, problems) = value_of(source, "Main.B");
        let messages: Vec<_> = problems
            .iter()
            .map(|p| (p.code, p.message.as_str()))
            .collect();
        assert_eq!(
            messages,
            [(
                "wrong-type",
                "B : expected a value (AnyVar), got the object Main.F (AnyFolder)"
            )]
        );
    }

    #[test]
    fn an_index_past_the_end_and_operands_that_do_not_fit_are_errors() {
        let problems = |value: &str| {
            let source = format!("Main = {{ AnyFloat a = {value}; }};");
            let (_, problems) = value_of(&source, "Main.a");
            problems
                .into_iter()
                .map(|p| (p.code, p.message))
                .collect::<Vec<_>>()
        };
        assert_eq!(
            problems("{1, 2}[2]"),
            [(
                "index-out-of-range",
                "Index 2 is out of range: the value has 2 elements, indices 0 to 1".to_owned()
            )]
        );
        assert_eq!(problems("{{1, 2}, {3, 4}}[1][-1]").len(), 1);
        assert_eq!(
            problems("{{1, 0}, {0, 1}}*{1, 2, 3}"),
            [(
                "wrong-dimension",
                "The operands of '*' do not fit: a 2x2 matrix and a vector of 3 elements"
                    .to_owned()
            )]
        );
        assert_eq!(problems("{1, 2, 3} + {1, 2}").len(), 1);
        // What fits, and what is in doubt: a scalar with anything, an empty array (a search
        // that found none of the built-in members), a matrix with a vector element-wise.
        for fits in [
            "{1, 2}[1]",
            "{{1, 0}, {0, 1}}*{1, 2}",
            "{1, 2, 3}*{1, 2, 3}",
            "2*{{1, 2}, {3, 4}}",
            "{1, 2} + 1",
            "{{1, 2}, {3, 4}} + {{1, 1}, {1, 1}}",
            "{{1, 2}, {3, 4}} + {1, 2}",
        ] {
            assert_eq!(problems(fits), [], "{fits}");
        }
    }

    #[test]
    fn strings_are_compared_element_wise() {
        let source = "Main = {
            AnyStringArray Labels = {\"Tip\", \"Mid\"};
            AnyIntArray Found = eqfun(Labels, \"Mid\");
            AnyInt Missing = not(sum(eqfun(Labels, \"Knee\")));
            AnyInt Other = neqfun(\"a\", \"b\");
            AnyVar Max = AnyScript.Float.MaxVal;
        };";
        assert_eq!(
            value_of(source, "Main.Found").0,
            Value::Array(vec![Value::Number(0.0), Value::Number(1.0)])
        );
        assert_eq!(value_of(source, "Main.Missing").0, Value::Number(1.0));
        assert_eq!(value_of(source, "Main.Other").0, Value::Number(1.0));
        assert_eq!(value_of(source, "Main.Max").0, Value::Number(f64::MAX));
    }

    #[test]
    fn arithmetic_broadcasting_and_references() {
        let source = "Main = {
            AnyVar a = 2;
            AnyVar b = 2*a + 1;
            AnyVec3 v = {1, 2, 3}*a;
            AnyMat33 M = RotMat(pi/2, z);
            AnyVec3 r = M*{1, 0, 0};
            AnyVar n = vnorm(v);
            AnyVar p = -2^2;
            AnyVar i = iffun(eqfun(a, 2), 10, 20);
        };";
        assert_eq!(value_of(source, "Main.b").0, Value::Number(5.0));
        assert_eq!(
            value_of(source, "Main.v").0,
            Value::Array(vec![
                Value::Number(2.0),
                Value::Number(4.0),
                Value::Number(6.0)
            ])
        );
        let Value::Array(r) = value_of(source, "Main.r").0 else {
            panic!("not an array")
        };
        assert!((r[1].as_number().unwrap() - 1.0).abs() < 1e-12);
        assert_eq!(value_of(source, "Main.p").0, Value::Number(-4.0));
        assert_eq!(value_of(source, "Main.i").0, Value::Number(10.0));
    }

    #[test]
    fn an_unset_member_reads_as_its_class_default() {
        let source = "Main = {
            AnySeg Bone = {
                Mass = 1;
                AnyRefNode CoM = { sRel = .sCoM; };
            };
            AnyVec3 Moved = Bone.sCoM + {1, 0, 0};
        };";
        let zeros = Value::Array(vec![Value::Number(0.0); 3]);
        assert_eq!(value_of(source, "Main.Bone.CoM.sRel").0, zeros);
        assert_eq!(
            value_of(source, "Main.Moved").0,
            Value::Array(vec![
                Value::Number(1.0),
                Value::Number(0.0),
                Value::Number(0.0)
            ])
        );
        assert_eq!(
            numeric_literal("{{1, 0}, {0, 1}}"),
            Some(Value::Array(vec![
                Value::Array(vec![Value::Number(1.0), Value::Number(0.0)]),
                Value::Array(vec![Value::Number(0.0), Value::Number(1.0)]),
            ]))
        );
        assert_eq!(numeric_literal("Off"), None);
        assert_eq!(numeric_literal("{0, 0"), None);
    }

    #[test]
    fn definite_mistakes_are_problems() {
        let (_, problems) = value_of(
            "Main = { AnyVar a = 1/0; AnyVec3 v = {1, 2}; AnyVar c = c + 1; AnyVar s = sin(1, 2); };",
            "Main.a",
        );
        let codes: Vec<_> = problems.iter().map(|p| p.code).collect();
        assert_eq!(
            codes,
            [
                "division-by-zero",
                "wrong-dimension",
                "eval-cycle",
                "function-arguments"
            ]
        );
    }

    /// What a design study gives the evaluator after an analysis: a design variable's value
    /// in place of the model's, an output function's series for its call, a study's `tArray`.
    #[test]
    fn provided_values_replace_the_models() {
        let source = "Main = {
            AnyVar Height = 0.6;
            AnyVar Seat = Height + 0.1;
            AnyBodyStudy Study = {
                AnyOutputFun Power = { Val = 1; };
            };
            AnyVar Work = secint(Study.Power(), Study.tArray);
            AnyVar Peak = max(Main.Study.Power());
        };";
        let tree = anyscript_syntax::parse::parse(source);
        let model = Model::build(&tree, source, catalog());
        let id = |path: &str| {
            path.split('.').skip(1).fold(model.root(), |id, name| {
                model.child(id, name).expect("exists")
            })
        };
        let numbers = |xs: &[f64]| Value::Array(xs.iter().copied().map(Value::Number).collect());
        let mut evaluator = Evaluator::new(&model, catalog());
        evaluator.set_value(id("Main.Height"), Value::Number(0.5));
        evaluator.set_call_value(id("Main.Study.Power"), numbers(&[0.0, 2.0, 2.0]));
        evaluator.set_member_value(id("Main.Study"), "tArray", numbers(&[0.0, 1.0, 3.0]));
        assert_eq!(evaluator.object_value(id("Main.Seat")), Value::Number(0.6));
        assert_eq!(evaluator.object_value(id("Main.Work")), Value::Number(5.0));
        assert_eq!(evaluator.object_value(id("Main.Peak")), Value::Number(2.0));
        // Without them, the model's own values.
        let mut plain = Evaluator::new(&model, catalog());
        assert_eq!(plain.object_value(id("Main.Seat")), Value::Number(0.7));
        assert_eq!(plain.object_value(id("Main.Work")), Value::Unknown);
    }

    fn numbers(value: &Value) -> Vec<f64> {
        let mut out = Vec::new();
        assert!(flatten(value, &mut out), "not numbers: {value:?}");
        out
    }

    fn assert_close(value: &Value, expected: &[f64]) {
        let got = numbers(value);
        assert_eq!(got.len(), expected.len(), "{got:?} vs {expected:?}");
        for (a, b) in got.iter().zip(expected) {
            assert!((a - b).abs() < 1e-9, "{got:?} vs {expected:?}");
        }
    }

    /// AMMR's scaling: a segment's nodes are `.Scale(p)`, where `Scale` chains linear maps
    /// through `PreTransforms` (by pointer, through references and object pointers).
    #[test]
    fn transformations_are_called_like_functions() {
        let source = "Main = {
            AnyVar Factor = DesignVar(2);
            AnyFunTransform3DLin Stretch = { ScaleMat = diag({.Factor, 1, 1}); Offset = {1, 0, 0}; };
            AnyFunTransform3DLin Lift = { ScaleMat = {{1,0,0},{0,1,0},{0,0,1}}; Offset = {0, 0, 5}; };
            AnyFunTransform3D &Alias = Stretch;
            AnyFolder Config = { AnyObjectPtr Chosen = &.Lift; };
            AnyFunTransform3D Chain = { PreTransforms = {&.Alias, .Config.Chosen}; };
            AnyFunTransform3DIdentity Same = {};
            AnyVec3 p = Chain({1, 2, 3});
            AnyMatrix ps = Chain({{0, 0, 0}, {1, 1, 1}});
            AnyVec3 q = Same({1, 2, 3});
            AnyMat33 Frame = RotMat({0,0,0}, {0,2,0}, {5,1,0});
        };";
        assert_close(&value_of(source, "Main.p").0, &[4.0, 2.0, 8.0]);
        assert_close(
            &value_of(source, "Main.ps").0,
            &[2.0, 0.0, 5.0, 4.0, 1.0, 6.0],
        );
        assert_close(&value_of(source, "Main.q").0, &[1.0, 2.0, 3.0]);
        // x towards p1 (global y), y towards p2 in the plane (global x), z = x × y.
        assert_close(
            &value_of(source, "Main.Frame").0,
            &[0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0],
        );
    }

    #[test]
    fn fitted_transformations_match_their_landmarks() {
        let source = "Main = {
            AnyMatrix From = {{0,0,0},{1,0,0},{0,1,0},{0,0,1},{0.3,0.2,0.4}};
            AnyMatrix To = From*2 + {{0,0,1},{0,0,1},{0,0,1},{0,0,1},{0,0,1}};
            AnyFunTransform3DLin2 Affine = { Points0 = .From; Points1 = .To; Mode = VTK_LANDMARK_AFFINE; };
            AnyFunTransform3DRBF Warp = {
                PreTransforms = {&.Affine};
                Points0 = .From; Points1 = .To + {{0,0.1,0},{0,0,0},{0,0,0},{0,0,0},{0,0,0}};
                PolynomDegree = 1; RBFDef.Type = RBF_Triharmonic;
                BoundingBoxOnOff = On; BoundingBox.ScaleXYZ = {3, 3, 3};
            };
            AnyVec3 a = Affine({1, 1, 1});
            AnyVec3 w = Warp({0, 0, 0});
            AnyFunTransform3DLin2 Flat = {
                Points0 = {{0,0,0},{1,0,0},{0,1,0},{1,1,0}}; Points1 = Points0; Mode = VTK_LANDMARK_AFFINE;
            };
            AnyVec3 f = Flat({0, 0, 0});
        };";
        assert_close(&value_of(source, "Main.a").0, &[2.0, 2.0, 3.0]);
        assert_close(&value_of(source, "Main.w").0, &[0.0, 0.1, 1.0]);
        let (flat, problems) = value_of(source, "Main.f");
        assert_eq!(flat, Value::Unknown);
        let fit = problems
            .iter()
            .find(|p| p.code == "transform-fit")
            .expect("a fit problem");
        assert!(fit.message.contains("Main.Flat"), "{}", fit.message);
    }

    /// A transformation this engine does not compute is unknown, not an error; so is a chain
    /// that loops.
    #[test]
    fn transformations_not_computed_are_unknown() {
        let source = "Main = {
            AnyFunTransform3DSTL Surface = {};
            AnyVec3 s = Surface({1, 2, 3});
            AnyFunTransform3D Loop = { PreTransforms = {&.Loop}; };
            AnyVec3 l = Loop({1, 2, 3});
        };";
        let (value, problems) = value_of(source, "Main.s");
        assert_eq!(value, Value::Unknown);
        assert!(problems.is_empty(), "{problems:?}");
        assert_eq!(value_of(source, "Main.l").0, Value::Unknown);
    }

    /// An `AnyFunInterpol` called at load time: at a number, at a vector of points (a
    /// vector for one component, a matrix of one row per point otherwise), outside its `T`.
    #[test]
    fn an_interpolation_is_called_at_load_time() {
        let source = "Main = {
            AnyFunInterpol F = {Type = PiecewiseLinear; T = {0, 1, 2}; Data = {{0, 10, 40}};};
            AnyFunInterpol G = {Type = PiecewiseLinear; T = {0, 1}; Data = {{0, 1}, {2, 4}};};
            AnyFunInterpol S = {T = {0, 1, 2, 3}; Data = {{0, 1, 2, 3}};};
            AnyFloat Points = F({0.5, 1.5})';
            AnyFloat One = F(1.5);
            AnyFloat Rows = G({0.5, 1});
            AnyFloat Straight = S({0.5, 2.5});
            AnyFloat Outside = F(3.0);
        };";
        assert_close(&value_of(source, "Main.Points").0, &[5.0, 25.0]);
        assert_eq!(value_of(source, "Main.Points").0.shape(), Some(vec![2]));
        assert_close(&value_of(source, "Main.One").0, &[25.0]);
        assert_close(&value_of(source, "Main.Rows").0, &[0.5, 3.0, 1.0, 4.0]);
        assert_eq!(value_of(source, "Main.Rows").0.shape(), Some(vec![2, 2]));
        // A cubic B-spline through evenly spaced points on a line is that line.
        assert_close(&value_of(source, "Main.Straight").0, &[0.5, 2.5]);
        assert_eq!(value_of(source, "Main.Outside").0, Value::Unknown);
    }

    /// An `AnyFunInterpol` whose points are the table its `FileName` names (AMMR's marker
    /// movers: `r0 = .MarkerData(Main.Study.tStart);`), called at load time with the
    /// analysis's data files: the table's times and columns, by the function's `Type`; a `T`
    /// the model sets is read instead of the file; without the data files, not known.
    #[test]
    fn an_interpolation_reads_its_file_at_load_time() {
        use crate::analysis::{AnalysisOptions, analyze};
        use anyscript_syntax::source::MemoryFiles;
        let main = r#"Main = {
            AnyString Name = "Input/marker.txt";
            AnyFunInterpol Linear = {Type = PiecewiseLinear; FileName = .Name;};
            AnyFunInterpol Spline = {Type = Bspline; BsplineOrder = 4; FileName = "Input/line.txt";};
            AnyFunInterpol Given = {Type = PiecewiseLinear; T = {0, 1}; Data = {{7, 9}}; FileName = "Input/marker.txt";};
            AnyVec3 Start = Linear(0.0);
            AnyVec3 Between = Linear(0.75);
            AnyVar OnLine = Spline(1.5)[0];
            AnyVar FromT = Given(0.5)[0];
            AnyVar Outside = Linear(2.5)[0];
        };"#;
        let mut files = MemoryFiles::new();
        files.insert("/m/main.any", main);
        files.insert(
            "/m/Input/marker.txt",
            "0\t1\t2\t3\n0.5\t2\t2\t5\n1.0\t4\t2\t7\n",
        );
        // A cubic B-spline through evenly spaced points on a line is that line.
        files.insert("/m/Input/line.txt", "0 0\n1 2\n2 4\n3 6\n");
        let analysis = analyze(&files, "/m/main.any", &AnalysisOptions::default());
        assert_eq!(analysis.error_count(), 0, "{:#?}", analysis.diagnostics);
        let model = &analysis.model;
        let at = |name: &str| model.member_at(model.root(), name).expect("declared");
        let mut evaluator = Evaluator::new(model, catalog()).with_data_files(&analysis.data_files);
        assert_close(&evaluator.object_value(at("Start")), &[1.0, 2.0, 3.0]);
        assert_close(&evaluator.object_value(at("Between")), &[3.0, 2.0, 6.0]);
        assert_close(&evaluator.object_value(at("OnLine")), &[3.0]);
        assert_close(&evaluator.object_value(at("FromT")), &[8.0]);
        assert_eq!(evaluator.object_value(at("Outside")), Value::Unknown);
        let mut without = Evaluator::new(model, catalog());
        assert_eq!(without.object_value(at("Start")), Value::Unknown);
        assert_close(&without.object_value(at("FromT")), &[8.0]);
    }

    /// AMMR's kinematic-limit template: a column of a partly unknown matrix, `assert`,
    /// `smoothramp`.
    #[test]
    fn kinematic_limit_helpers_as_ammr_uses_them() {
        let source = "Main = {
            AnyVar Unknown = Main.Nothing;
            AnyMatrix M = {{0, Unknown}, {80, 2}, {160, 3}};
            AnyVector First = M'[0];
            AnyInt Check = assert(gteqfun(2, 1), \"2 is at least 1\");
            AnyInt Failed = assert(0, \"never\");
            AnyVar Checked = 5 + 0*Check;
            AnyFloat Ramp = smoothramp(0, 1, {-1, 0.5, 1, 2});
        };";
        assert_close(&value_of(source, "Main.First").0, &[0.0, 80.0, 160.0]);
        assert_eq!(value_of(source, "Main.Check").0, Value::Number(1.0));
        assert_eq!(value_of(source, "Main.Failed").0, Value::Unknown);
        assert_eq!(value_of(source, "Main.Checked").0, Value::Number(5.0));
        // s = x/2: 0 below the edge, the smoother step of 0.25, 0.5 at edge1, then 2s - 0.5.
        assert_close(
            &value_of(source, "Main.Ramp").0,
            &[0.0, 0.103515625, 0.5, 1.5],
        );
    }

    /// The array built-ins AMMR's bodies read at load time, each as AMMR uses it.
    #[test]
    fn array_built_ins_as_ammr_uses_them() {
        let source = "Main = {
            AnyIntArray Picked = iarr(0, 3, 17) + 2;
            AnyIntArray Dependent = set_difference(iarr(0, 5), {1, 4});
            AnyFloat Steps = farr(0.5, 0.25, 3);
            AnyFloat Rows = repmat(1, 3, {1, 2, 3});
            AnyFloat Column = repmat(5, 1, {{7, 8, 9}});
            AnyFloat Lengths = vnorm({{3, 0}, {4, 1}});
            AnyVar Single = vnorm(-2, 2);
            AnyVar Dot = {1, 2, 3}*{4, 5, 6}';
            AnyFloat Each = {1, 2, 3}*{4, 5, 6};
            AnyFloat Grid = reshape({1, 2, 3, 4, 5, 6}, {2, 3});
            AnyInt Used = reshape({3}, repmat(0, 0));
            AnyFloat Zero = zeros(3);
            AnyFloat Chosen = take({10, 20, 30}, {2, 0});
            AnyFloat Outer = ({1, 2}'*{{1, 1, 1}})';
            AnyFloat Scaled = (2*{0, 1}'*{{1, 1}})';
        };";
        assert_close(
            &value_of(source, "Main.Picked").0,
            &[2.0, 5.0, 8.0, 11.0, 14.0, 17.0],
        );
        assert_close(&value_of(source, "Main.Dependent").0, &[0.0, 2.0, 3.0, 5.0]);
        assert_close(&value_of(source, "Main.Steps").0, &[0.5, 0.75, 1.0]);
        assert_close(
            &value_of(source, "Main.Rows").0,
            &[1.0, 2.0, 3.0, 1.0, 2.0, 3.0, 1.0, 2.0, 3.0],
        );
        assert_eq!(value_of(source, "Main.Rows").0.shape(), Some(vec![3, 3]));
        assert_eq!(value_of(source, "Main.Column").0.shape(), Some(vec![5, 3]));
        assert_close(&value_of(source, "Main.Lengths").0, &[5.0, 1.0]);
        assert_eq!(value_of(source, "Main.Single").0, Value::Number(2.0));
        assert_eq!(value_of(source, "Main.Dot").0, Value::Number(32.0));
        assert_close(&value_of(source, "Main.Each").0, &[4.0, 10.0, 18.0]);
        assert_eq!(value_of(source, "Main.Grid").0.shape(), Some(vec![2, 3]));
        assert_eq!(value_of(source, "Main.Used").0, Value::Number(3.0));
        assert_close(&value_of(source, "Main.Zero").0, &[0.0, 0.0, 0.0]);
        assert_close(&value_of(source, "Main.Chosen").0, &[30.0, 10.0]);
        // A point repeated once per row, as AMMR's foot nodes are made.
        assert_close(
            &value_of(source, "Main.Outer").0,
            &[1.0, 2.0, 1.0, 2.0, 1.0, 2.0],
        );
        assert_close(&value_of(source, "Main.Scaled").0, &[0.0, 2.0, 0.0, 2.0]);
    }

    /// The absolute names of the objects the pointers of `path`'s value (a list) point at.
    fn pointer_names(source: &str, path: &str) -> Vec<String> {
        let tree = anyscript_syntax::parse::parse(source);
        let model = Model::build(&tree, source, catalog());
        let Value::Array(items) = value_of(source, path).0 else {
            panic!("not a list: {path}")
        };
        items
            .iter()
            .map(|item| match item {
                Value::Pointer(id) => model.absolute_name(*id),
                other => panic!("not a pointer: {other:?}"),
            })
            .collect()
    }

    /// A reduction of one matrix reduces each row, as AMMR's femoral torsion tool takes the
    /// mean of two points (the rows of a 2×3 matrix) by the mean of its 3×2 transpose; a vector
    /// and several arguments still reduce to one number.
    #[test]
    fn reductions_of_a_matrix_reduce_each_row() {
        let source = "Main = {
            AnyFloat Points = {{0.01, 0.34, 0.015}, {-0.015, 0.35, 0.021}};
            AnyVec3 Centre = mean(Points');
            AnyFloat Sums = sum({{1, 2, 3}, {4, 5, 6}});
            AnyFloat Largest = max({{1, 7}, {9, 2}});
            AnyFloat Smallest = min({{{1, 7}, {9, 2}}, {{-1, 0}, {3, 4}}});
            AnyVar OfVector = mean({1, 2, 6});
            AnyVar OfSeveral = max({1, 2}, 5);
        };";
        let (centre, _) = value_of(source, "Main.Centre");
        assert_eq!(centre.shape(), Some(vec![3]));
        assert_close(&centre, &[-0.0025, 0.345, 0.018]);
        assert_close(&value_of(source, "Main.Sums").0, &[6.0, 15.0]);
        assert_close(&value_of(source, "Main.Largest").0, &[7.0, 9.0]);
        let (smallest, _) = value_of(source, "Main.Smallest");
        assert_eq!(smallest.shape(), Some(vec![2, 2]));
        assert_close(&smallest, &[1.0, 2.0, -1.0, 3.0]);
        assert_eq!(value_of(source, "Main.OfVector").0, Value::Number(3.0));
        assert_eq!(value_of(source, "Main.OfSeveral").0, Value::Number(5.0));
    }

    /// `ObjSearchRecursive` (AMMR's body centre of mass takes every segment of the body so):
    /// the objects declared below the folder, depth first, filtered by name and class.
    #[test]
    fn a_recursive_search_finds_the_declared_objects() {
        let source = "Main = {
            AnyFolder Body = {
                AnySeg Thigh = { AnyRefNode Knee = {}; };
                AnyFolder Arm = { AnySeg Hand = {}; AnySeg Thumb = {}; };
                AnySeg &Again = Thigh;
            };
            AnyObjectPtrArray Segs = ObjSearchRecursive(&Body, \"*\", \"AnySeg\");
            AnyObjectPtrArray Th = ObjSearchRecursive(&Body, \"Th*\");
            AnyObjectPtrArray Top = ObjSearchRecursive(&Body, \"*\", \"AnySeg\", 1);
            AnyObjectPtrArray None = ObjSearchRecursive(&Body, \"H?nd?\");
            AnyObjectPtrArray ByName = ObjSearchRecursive(CompleteNameOf(&Body.Arm), \"*\", \"AnySeg\");
            AnyRevoluteJoint Hinge = { AnyRefNode &a = .Body.Thigh.Knee; AnySeg &b = .Body.Arm.Hand; };
            AnyObjectPtrArray Start = ObjSearchRecursive(&Hinge, \"*\", \"AnyMechObject\");
            AnyObjectPtrArray Mechanical = ObjSearchRecursive(&Body, \"T*\", \"AnyMechObject\");
        };";
        let names = |path: &str| pointer_names(source, path);
        assert_eq!(
            names("Main.Segs"),
            [
                "Main.Body.Thigh",
                "Main.Body.Arm.Hand",
                "Main.Body.Arm.Thumb"
            ]
        );
        assert_eq!(names("Main.Th"), ["Main.Body.Thigh", "Main.Body.Arm.Thumb"]);
        assert_eq!(names("Main.Top"), ["Main.Body.Thigh"]);
        assert!(names("Main.None").is_empty());
        assert_eq!(
            names("Main.ByName"),
            ["Main.Body.Arm.Hand", "Main.Body.Arm.Thumb"]
        );
        // With a class, the start itself is a result when it matches (a joint, whose parts
        // the model does not declare); frames, joints, drivers and forces are AnyMechObjects.
        assert_eq!(names("Main.Start"), ["Main.Hinge"]);
        assert_eq!(
            names("Main.Mechanical"),
            ["Main.Body.Thigh", "Main.Body.Arm.Thumb"]
        );
        assert!(glob_match("a*b?c", "aXXbYc") && !glob_match("a*b?c", "aXXbc"));
    }

    /// A study's `tArray` before it runs: its time points, as AnyMoCap reads the marker
    /// tracking's to size the inverse dynamics' default joint angles.
    #[test]
    fn a_study_s_time_points_are_known_before_it_runs() {
        let source = "Main = {
            AnyBodyStudy Study = { tStart = 1; tEnd = 2; nStep = 5; };
            AnyBodyStudy Defaults = {};
            AnyVector Times = Study.tArray;
            AnyInt Count = NumElemOf(Defaults.tArray);
            AnyVar Last = Defaults.tArray[99];
        };";
        assert_close(
            &value_of(source, "Main.Times").0,
            &[1.0, 1.25, 1.5, 1.75, 2.0],
        );
        assert_close(&value_of(source, "Main.Count").0, &[100.0]);
        assert_close(&value_of(source, "Main.Last").0, &[1.0]);
    }

    /// `ObjSearch` by a complete name built with `CompleteNameOf`, and `Obj2Num` of what it
    /// finds: how AMMR's force plates read an analog channel of a C3D file.
    #[test]
    fn a_search_by_complete_name_finds_objects_whose_values_obj2num_reads() {
        let source = "Main = {
            AnyFolder Channels = { AnyVector Fx1 = {1, 2, 3}; AnyVector Fy1 = {4, 5, 6}; AnyVar Gain = 2; };
            AnyFolder &Alias = Channels;
            AnyStringArray Labels = {\"Fx1\", \"Fy1\"};
            AnyString Name = CompleteNameOf(&Alias);
            AnyObjectPtrVar Fy = ObjSearch(CompleteNameOf(&Channels) + \".\" + Labels[1])[0];
            AnyVector Numbers = Obj2Num(Fy);
            AnyObjectPtrArray Vectors = ObjSearch(\"Main.Alias.F*\", \"AnyVector\");
            AnyVar Count = NumElemOf(ObjSearch(\"Main.Channels.*\"));
            AnyMatrix Both = Obj2Num(Vectors);
            AnyVar Relative = NumElemOf(ObjSearch(\"..Channels.*\"));
            AnyVar Nothing = NumElemOf(ObjSearch(\"Main.Channels.Mz*\"));
            AnyFolder Inner = {
              AnyObjectPtrArray Near = ObjSearch(\".Channels.F*\", \"AnyVector\");
              AnyObjectPtrArray Below = ObjSearchRecursive(\".Channels\", \"*\", \"AnyVar\");
              AnyVar NoFolder = NumElemOf(ObjSearchRecursive(\".Missing\", \"*\"));
            };
        };";
        assert_eq!(
            value_of(source, "Main.Name").0,
            Value::Str("Main.Channels".to_owned())
        );
        assert_close(&value_of(source, "Main.Numbers").0, &[4.0, 5.0, 6.0]);
        assert_close(&value_of(source, "Main.Count").0, &[3.0]);
        assert_close(
            &value_of(source, "Main.Both").0,
            &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
        );
        // A pattern relative to where the call is written, with the dots of a path written
        // there (from `Inner`'s body, one dot is `Main`); dots past `Main` are unknown, not
        // guessed; a pattern that finds nothing in the model's own folders finds nothing, and
        // a recursive search below a folder that does not exist too.
        let names = |path: &str| pointer_names(source, path);
        assert_eq!(
            names("Main.Inner.Near"),
            ["Main.Channels.Fx1", "Main.Channels.Fy1"]
        );
        assert_eq!(names("Main.Inner.Below"), ["Main.Channels.Gain"]);
        assert_close(&value_of(source, "Main.Inner.NoFolder").0, &[0.0]);
        assert_eq!(value_of(source, "Main.Relative").0, Value::Unknown);
        assert_close(&value_of(source, "Main.Nothing").0, &[0.0]);
    }
}
