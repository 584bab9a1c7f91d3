//! The mechanical system of a study, collected from the model: segments, frames, joints,
//! drivers and other kinematic constraints, reaction forces, applied forces, muscles and the
//! study's settings, each with the load-time values it needs (`r0`, `Axes0`, `Mass`, `Jii`,
//! `sRel`, `ARel`, `DriverPos`, ...), evaluated by [`anyscript_model::eval::Evaluator`].
//!
//! A study acts on exactly the objects reachable through its members (semantics §2.2): the
//! walk starts at the study's children, descends into every declared folder-like object and
//! follows references to folders (`AnyFolder &Model = .ArmModel;`) and to mechanical objects
//! (`AnyForce3D &F = .Loads.F;`), each object once. References inside a joint, driver or muscle
//! (`AnyRefNode &Node = ...;`) are its inputs, not members of the study. Choice (**I**): a
//! segment that only a joint or muscle of the study reaches (its node is referenced, but no
//! folder of the study holds it) is pulled into the system, since the constraint cannot act
//! without it.
//!
//! Nothing is solved here and nothing is reported as a diagnostic: what cannot be evaluated or
//! is not supported yet becomes a [`Problem`] that the run reports.

use nalgebra::{Matrix3, Vector3};
use rustc_hash::{FxHashMap, FxHashSet};

use super::hill::ThreeElementLaw;
use anyscript_model::catalog::Catalog;
use anyscript_model::datafile::{DataFiles, table_columns};
use anyscript_model::eval::{Evaluator, Value};
use anyscript_model::model::{Expr, ExprKind, FrameId, Model, ObjectId, ObjectKind};

/// A body a frame is fixed to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Body {
    /// The ground (a fixed reference frame).
    Ground,
    /// The segment with this index in [`MechSystem::segments`].
    Segment(usize),
}

/// A reference frame fixed to a body: a segment, a fixed frame or a node (nested or not).
#[derive(Debug, Clone)]
pub struct Frame {
    /// The object.
    pub object: ObjectId,
    /// Its absolute name.
    pub name: String,
    /// The body it moves with.
    pub body: Body,
    /// Its origin in the body's coordinates (for the ground: global coordinates).
    pub s: Vector3<f64>,
    /// Its axes in the body's coordinates, as columns (for the ground: global).
    pub axes: Matrix3<f64>,
}

/// A segment (`AnySeg`).
#[derive(Debug, Clone)]
pub struct Segment {
    /// The object.
    pub object: ObjectId,
    /// Absolute name.
    pub name: String,
    /// The name without its folders (`UpperArm`).
    pub short: String,
    /// Load-time position (the start guess of the kinematics).
    pub r0: Vector3<f64>,
    /// Load-time axes, orthonormalised.
    pub axes0: Matrix3<f64>,
    /// Mass.
    pub mass: f64,
    /// Inertia about the centre of mass, in segment coordinates.
    pub inertia: Matrix3<f64>,
    /// The centre of mass in segment coordinates.
    pub s_com: Vector3<f64>,
}

/// A coordinate axis of a frame: `x`, `y` or `z`.
pub type Axis = usize;

/// The kind of a joint, with its axes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// One rotation about `axis` (5 constraints).
    Revolute {
        /// The common axis.
        axis: Axis,
    },
    /// One translation along `axis` (5 constraints).
    Prismatic {
        /// The sliding axis of the first frame.
        axis: Axis,
    },
    /// Rotation about and translation along `axis` (4 constraints).
    Cylindrical {
        /// The axis.
        axis: Axis,
    },
    /// Coincident origins (3 constraints).
    Spherical,
    /// Coincident origins, `axis1` of the first frame perpendicular to `axis2` of the
    /// second (4 constraints).
    Universal {
        /// Axis of the first frame.
        axis1: Axis,
        /// Axis of the second frame.
        axis2: Axis,
    },
    /// `AnyTransSphericalJoint`: the second frame's origin slides on the line through the
    /// first frame's origin along `axis`, and turns freely (2 constraints). Choice (I): the
    /// reference gives only the counts; this is the point-on-line joint they describe.
    TransSpherical {
        /// The line's direction, an axis of the first frame.
        axis: Axis,
        /// The rotation axes of the orientation coordinates (`Orientation.Axis1..3`).
        orientation: [Axis; 3],
    },
    /// Rigid connection (6 constraints).
    Std,
}

impl JointKind {
    /// The number of constraints (semantics §1.3).
    pub fn constraints(self) -> usize {
        match self {
            JointKind::Revolute { .. } | JointKind::Prismatic { .. } => 5,
            JointKind::Cylindrical { .. } | JointKind::Universal { .. } => 4,
            JointKind::Spherical => 3,
            JointKind::TransSpherical { .. } => 2,
            JointKind::Std => 6,
        }
    }

    /// The number of joint coordinates: 6 minus the constraints.
    pub fn coordinates(self) -> usize {
        6 - self.constraints()
    }
}

/// A joint's geometry: its kind and its two frames (first = reference frame).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct JointGeometry {
    /// Kind and axes.
    pub kind: JointKind,
    /// The frames, indices into [`MechSystem::frames`].
    pub frames: [usize; 2],
}

/// The parameterisation of a rotational measure (`AnyKinRotational.Type`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RotationKind {
    /// `RotAxesAngles`: three successive rotations about `Axis1`, `Axis2`, `Axis3` of the
    /// turning frame (default z, y, x).
    AxesAngles,
    /// `RotVector`: the rotation vector, in the first frame's axes.
    Vector,
    /// `EulerParam`: the unit quaternion `e0, e1, e2, e3` (4 components).
    EulerParam,
    /// `PlanarAngles`: per axis `Axis1..3`, the planar angle of the turning frame about it.
    Planar,
}

/// How the components of a linear measure are expressed (`AnyKinLinear.Ref`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LinearRef {
    /// Global axes (`Ref = -1`).
    Global,
    /// The axes of the frame with this position in the measure's list (`Ref = 0` is the
    /// first).
    Frame(usize),
}

/// A kinematic measure: a vector function of the positions.
#[derive(Debug, Clone, PartialEq)]
pub enum Measure {
    /// The coordinates of a joint (an angle for a revolute joint, a length for a prismatic
    /// one).
    Joint(JointGeometry),
    /// `AnyKinLinear`: the vector from the first frame to the second.
    Linear {
        /// The first frame, `None` for the global origin.
        from: Option<usize>,
        /// The second frame.
        to: usize,
        /// Axes of the components.
        reference: LinearRef,
    },
    /// `AnyKinRotational`: the orientation of the second frame relative to the first.
    Rotational {
        /// The first frame, `None` for the global axes.
        from: Option<usize>,
        /// The second frame.
        to: usize,
        /// The parameterisation.
        kind: RotationKind,
        /// `Axis1`, `Axis2`, `Axis3`.
        axes: [Axis; 3],
    },
    /// `AnyKinCoM`: the centre of mass of these segments, in global coordinates.
    CoM(Vec<usize>),
    /// `AnyKinMeasureLinComb`: `Coef · (the parts' components) + Const`.
    LinComb {
        /// The measures, concatenated.
        parts: Vec<Measure>,
        /// One row per output component.
        coef: Vec<Vec<f64>>,
        /// Added to each output component.
        constant: Vec<f64>,
    },
    /// The length of a path through the frames' origins (`AnyKinPLine`, and via-point muscles
    /// and ligaments used as measures).
    PolyLine(Vec<usize>),
    /// The length of a string through the frames' origins that wraps over surfaces
    /// (`AnyKinSPLine`, and shortest-path muscles used as measures), as [`Path::Wrapped`].
    Wrapped {
        /// The frames, first to last.
        points: Vec<usize>,
        /// Per segment of the string, the surfaces it may wrap over.
        surfaces: Vec<Vec<WrapSurface>>,
    },
    /// `AnyKinMeasureFunComb1`: each component of the measures put through its own function
    /// (`Functions`, `AnyFunInterpol`s of one component, read with the component as their
    /// argument): AMMR's shoulder rhythm gears the humerus elevation so.
    FunComb {
        /// The measures, concatenated.
        parts: Vec<Measure>,
        /// One function per component.
        functions: Vec<super::interp::Interpolation>,
    },
    /// `AnyKinPointSurface`: how far each frame's origin lies outside a surface (negative
    /// inside), one component per frame in declaration order (AMMR's facet joints list 12).
    PointSurface {
        /// The frames whose origins are measured.
        points: Vec<usize>,
        /// The surface.
        surface: WrapSurface,
    },
    /// The components of several measures, concatenated, then selected (`MeasureOrganizer`).
    Org {
        /// The parts, in declaration order.
        parts: Vec<Measure>,
        /// The selected components (0-based), all when `None`.
        select: Option<Vec<usize>>,
    },
}

impl Measure {
    /// The number of components.
    pub fn dimension(&self) -> usize {
        match self {
            Measure::Joint(geometry) => geometry.kind.coordinates(),
            Measure::Linear { .. } => 3,
            Measure::Rotational { kind, .. } => {
                if *kind == RotationKind::EulerParam {
                    4
                } else {
                    3
                }
            }
            Measure::PolyLine(_) | Measure::Wrapped { .. } => 1,
            Measure::PointSurface { points, .. } => points.len(),
            Measure::FunComb { functions, .. } => functions.len(),
            Measure::CoM(_) => 3,
            Measure::LinComb { coef, .. } => coef.len(),
            Measure::Org { parts, select } => match select {
                Some(select) => select.len(),
                None => parts.iter().map(Measure::dimension).sum(),
            },
        }
    }

    /// The segments the measure depends on, in index order.
    pub fn segments(&self, frames: &[Frame]) -> Vec<usize> {
        let mut out = Vec::new();
        self.collect_segments(frames, &mut out);
        out.sort_unstable();
        out.dedup();
        out
    }

    fn collect_segments(&self, frames: &[Frame], out: &mut Vec<usize>) {
        let mut add = |frame: usize| {
            if let Body::Segment(segment) = frames[frame].body {
                out.push(segment);
            }
        };
        match self {
            Measure::Joint(geometry) => geometry.frames.iter().for_each(|&f| add(f)),
            Measure::Linear { from, to, .. } => {
                if let Some(from) = from {
                    add(*from);
                }
                add(*to);
            }
            Measure::Rotational { from, to, .. } => {
                if let Some(from) = from {
                    add(*from);
                }
                add(*to);
            }
            Measure::PolyLine(points) => points.iter().for_each(|&f| add(f)),
            Measure::Wrapped { points, surfaces } => {
                points.iter().for_each(|&f| add(f));
                surfaces.iter().flatten().for_each(|s| add(s.frame));
            }
            Measure::PointSurface { points, surface } => {
                points.iter().for_each(|&f| add(f));
                add(surface.frame);
            }
            Measure::FunComb { parts, .. } => {
                for part in parts {
                    part.collect_segments(frames, out);
                }
            }
            Measure::CoM(segments) => out.extend(segments.iter().copied()),
            Measure::LinComb { parts, .. } => {
                for part in parts {
                    part.collect_segments(frames, out);
                }
            }
            Measure::Org { parts, .. } => {
                for part in parts {
                    part.collect_segments(frames, out);
                }
            }
        }
    }
}

/// How a constraint is solved (`CType`): counted by type in the Mechanical System Information.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConstraintType {
    /// Solved exactly.
    Hard,
    /// Least squares (over-determinate solver).
    Soft,
    /// Force-dependent kinematics.
    ForceDep,
}

/// What a constraint object is, for the lists of the Mechanical System Information.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConstraintRole {
    /// A joint.
    Joint,
    /// A driver.
    Driver,
    /// Any other kinematic constraint (`AnyKinEq`).
    Other,
}

/// The prescribed motion of a driver.
#[derive(Debug, Clone, PartialEq)]
pub enum Motion {
    /// `AnyKinEqSimpleDriver` (`DriverPos`, `DriverVel`, `DriverAcc`) and `AnyKinDriver` /
    /// `AnyKinMotion` (`DriverPos0`, `DriverVel0`, `DriverAcc0`): `p + v t + a t²/2` with the
    /// absolute time `t` (semantics §1.5: **D** for `p + v t`, **I** for the `½`).
    Polynomial {
        /// Position at t = 0, one per component.
        pos: Vec<f64>,
        /// Velocity, one per component.
        vel: Vec<f64>,
        /// Acceleration, one per component.
        acc: Vec<f64>,
    },
    /// `AnyKinEqPolynomialDriver`: `Σ PolyCoef[row][i] tⁱ`, one row per component.
    PolyCoef(Vec<Vec<f64>>),
    /// `AnyKinEqFourierDriver`.
    Fourier(super::interp::Fourier),
    /// `AnyKinEqInterPolDriver`, or a driver function `AnyFunInterpol`.
    Interpolated(super::interp::Interpolation),
    /// `AnyKinEq`: every component is held at zero.
    Zero,
    /// A driver whose motion is not supported yet (a [`Problem`] says so); counted in the
    /// Mechanical System Information, never solved.
    Unsupported,
}

impl Motion {
    /// Position, velocity and acceleration of component `i` at time `t`; an interpolation
    /// has none outside its data.
    pub fn at(&self, i: usize, t: f64) -> Result<(f64, f64, f64), String> {
        match self {
            Motion::Fourier(series) => Ok(series.at(i, t)),
            Motion::Interpolated(data) => Ok(data.at(t)?.get(i).copied().unwrap_or_default()),
            _ => Ok(self.closed_form(i, t)),
        }
    }

    fn closed_form(&self, i: usize, t: f64) -> (f64, f64, f64) {
        match self {
            Motion::Polynomial { pos, vel, acc } => {
                let (p, v, a) = (
                    pos.get(i).copied().unwrap_or(0.0),
                    vel.get(i).copied().unwrap_or(0.0),
                    acc.get(i).copied().unwrap_or(0.0),
                );
                (p + v * t + 0.5 * a * t * t, v + a * t, a)
            }
            Motion::PolyCoef(rows) => {
                let Some(row) = rows.get(i) else {
                    return (0.0, 0.0, 0.0);
                };
                let (mut p, mut v, mut a) = (0.0, 0.0, 0.0);
                for (k, &c) in row.iter().enumerate() {
                    let k = k as i32;
                    p += c * t.powi(k);
                    if k >= 1 {
                        v += c * f64::from(k) * t.powi(k - 1);
                    }
                    if k >= 2 {
                        a += c * f64::from(k * (k - 1)) * t.powi(k - 2);
                    }
                }
                (p, v, a)
            }
            _ => (0.0, 0.0, 0.0),
        }
    }
}

/// A constraint object: a joint, a driver or another kinematic constraint.
#[derive(Debug, Clone)]
pub struct Constraint {
    /// The object.
    pub object: ObjectId,
    /// Absolute name.
    pub name: String,
    /// Short name.
    pub short: String,
    /// The class as written.
    pub class: String,
    /// Joint, driver or other.
    pub role: ConstraintRole,
    /// For a joint: its geometry; the constraint equations are the joint's own.
    pub joint: Option<JointGeometry>,
    /// For a driver or `AnyKinEq`: the driven measure.
    pub measure: Option<Measure>,
    /// The prescribed motion (drivers and `AnyKinEq`).
    pub motion: Motion,
    /// Per constraint equation, whether its reaction force is active.
    pub reactions: Vec<bool>,
    /// Per constraint equation, its type.
    pub types: Vec<ConstraintType>,
    /// Per constraint equation, its weight in the over-determinate solver's least squares
    /// (an `AnyKinDriverMarker`'s `WeightFun`); empty when all are 1.
    pub weights: Vec<f64>,
    /// Absolute name of the reaction object (`...Constraints.Reaction`, `...Reaction`).
    pub reaction_name: String,
}

impl Constraint {
    /// The number of constraint equations.
    pub fn count(&self) -> usize {
        match (&self.joint, &self.measure) {
            (Some(joint), _) => joint.kind.constraints(),
            (None, Some(measure)) => measure.dimension(),
            (None, None) => 0,
        }
    }

    /// The segments the constraint depends on, in index order.
    pub fn segments(&self, frames: &[Frame]) -> Vec<usize> {
        match (&self.joint, &self.measure) {
            (Some(joint), _) => Measure::Joint(*joint).segments(frames),
            (None, Some(measure)) => measure.segments(frames),
            (None, None) => Vec::new(),
        }
    }
}

/// An `AnyReacForce`: reaction forces on measures, without a kinematic constraint.
#[derive(Debug, Clone)]
pub struct ReactionForce {
    /// The object.
    pub object: ObjectId,
    /// Absolute name.
    pub name: String,
    /// The measures, concatenated.
    pub measure: Measure,
    /// Per component, whether it is active.
    pub active: Vec<bool>,
    /// Per component, the sense a one-sided reaction acts in (`Type = NonNegative`: +1,
    /// `NonPositive`: −1); `None` for a free one.
    pub one_sided: Vec<Option<f64>>,
}

/// A value that may depend on time.
#[derive(Debug, Clone, PartialEq)]
pub enum Quantity {
    /// Known at load time (flattened).
    Constant(Vec<f64>),
    /// An expression of `t`, read in a frame of the model.
    Timed {
        /// The expression.
        expr: Expr,
        /// Where its names resolve.
        frame: FrameId,
    },
}

/// What an applied force acts on.
#[derive(Debug, Clone, PartialEq)]
pub enum Load {
    /// `AnyForce3D`: `F` (global) and `Flocal` (the frame's axes) at the frame's origin.
    Force {
        /// The frame.
        frame: usize,
        /// Global force.
        global: Quantity,
        /// Force in the frame's axes.
        local: Quantity,
    },
    /// `AnyMoment3D`: `M` (global) and `Mlocal` on the frame's body.
    Moment {
        /// The frame.
        frame: usize,
        /// Global moment.
        global: Quantity,
        /// Moment in the frame's axes.
        local: Quantity,
    },
    /// `AnyForce`: a generalized force on a measure (positive does positive work).
    Generalized {
        /// The measure.
        measure: Measure,
        /// One entry per component.
        value: Quantity,
    },
    /// `AnyForceSurfaceContact`: the pressure between two STL surfaces that penetrate.
    Contact(Box<super::contact::Contact>),
}

/// An applied force.
#[derive(Debug, Clone)]
pub struct Force {
    /// The object.
    pub object: ObjectId,
    /// Absolute name.
    pub name: String,
    /// What it is.
    pub load: Load,
}

/// The line of action of a recruited force.
#[derive(Debug, Clone, PartialEq)]
pub enum Path {
    /// `AnyMuscleViaPoint`: straight lines through the frames' origins, origin first.
    ViaPoints(Vec<usize>),
    /// `AnyMuscleShortestPath`: straight lines between the points, wrapping over the muscle's
    /// surfaces (cylinders, spheres, ellipsoids) where a straight line would cut one. Every surface of the muscle is an
    /// obstacle for every segment of the string (`surfaces[k]`, between `points[k]` and
    /// `points[k + 1]`, the one listed there first): **D**, the lesson-5 arm's fibre length
    /// and its rate (0.333 m, −0.245 m/s at t = 0 on the chart) come out only so (0.3327,
    /// −0.2431); with the cylinder on its listed segment alone, 0.328 and −0.202.
    Wrapped {
        /// The frames, origin first.
        points: Vec<usize>,
        /// Per segment, the surfaces it may wrap over, each with its own side memory.
        surfaces: Vec<Vec<WrapSurface>>,
    },
    /// `AnyMuscleGeneric` / `AnyRecruitedActuator`: a generalized force on each component of
    /// a measure; `sign` is +1 for `NonNegative` (and `Bilateral`), −1 for `NonPositive`.
    Measure {
        /// The measure.
        measure: Measure,
        /// The direction the force may act in.
        sign: f64,
        /// `Bilateral`: either direction, the activity signed.
        bilateral: bool,
    },
}

/// `AnyForceMomentMeasure` and `AnyForceMomentMeasure2`: the listed forces' action on some
/// bodies, as one force and one moment, in global coordinates.
///
/// `AnyForceMomentMeasure` (semantics §1.6 and §6 E-3, **I**): the body is its frame's, "the
/// loads applied to the referred reference frame", and the moment is about the global origin,
/// where the lesson's own hand-written check takes it. `AnyForceMomentMeasure2` (AMMR's net
/// joint moments, **I** from its members): the bodies are its `IncludeSegments` (or the
/// segments it refers to), the moment is about its `RefPoint` (or the other frame it refers
/// to), and the included segments' weight and inertia forces count when `IncludeGravity` and
/// `IncludeInertiaForces` are on (off by default).
#[derive(Debug, Clone, PartialEq)]
pub struct ForceMeasure {
    /// Absolute name.
    pub name: String,
    /// The bodies whose loads it sums.
    pub bodies: Vec<Body>,
    /// The frame the moment is taken about; the global origin when `None`.
    pub about: Option<usize>,
    /// The listed forces the study has.
    pub parts: Vec<ForcePart>,
    /// Whether the included segments' weights count.
    pub gravity: bool,
    /// Whether the included segments' inertia forces (`−m a`, `−(J α + ω × J ω)`) count.
    pub inertia: bool,
}

/// One force an [`ForceMeasure`] sums.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ForcePart {
    /// [`MechSystem::forces`] index.
    Applied(usize),
    /// The reactions of [`MechSystem::constraints`] index.
    Constraint(usize),
    /// [`MechSystem::reaction_forces`] index.
    ReactionForce(usize),
    /// [`MechSystem::muscles`] index.
    Muscle(usize),
}

/// How a muscle's strength follows its state.
#[derive(Debug, Clone, PartialEq)]
pub enum StrengthModel {
    /// `AnyMuscleModel`, recruited actuators: constant.
    Constant,
    /// A recruited actuator whose `Strength` follows time or the state (AMMR's conditional
    /// contacts: the floor's strength is zero when the foot is off it), evaluated at each
    /// step; a step where it is zero recruits nothing of it.
    Varying(Quantity),
    /// `AnyMuscleModel2ELin` (semantics §4.2): a contractile element in series with a linear
    /// elastic tendon. The strength is `F0·(2·Lm/Lf0 − 1)·(1 − LmDot/V0)`, at least 0, with
    /// the fibre length `Lm = Lmt − Lt0` of the unstretched tendon and `LmDot = LmtDot` (T:
    /// the stretched fibre length is reported, not fed back). The tendon stretches
    /// linearly, `Lt = Lt0·(1 + Epsilon0·Ft/F0)` (**I**).
    TwoElement {
        /// The model object.
        object: ObjectId,
        /// Its absolute name.
        name: String,
        /// Optimal fibre length (`Lf0`, old `Lfbar`).
        lf0: f64,
        /// Tendon slack length.
        lt0: f64,
        /// Tendon strain at `F0` (`Epsilon0`, old `Epsilonbar`).
        epsilon0: f64,
        /// Shortening speed at which the strength vanishes (negative).
        v0: f64,
    },
    /// `AnyMuscleModel3E`: contractile, parallel-elastic and tendon elements
    /// ([`super::hill`]).
    ThreeElement {
        /// The model object.
        object: ObjectId,
        /// Its absolute name.
        name: String,
        /// Its parameters.
        law: ThreeElementLaw,
    },
}

/// The state of a muscle's elements at one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MuscleState {
    /// The strength (the force at full activity).
    pub strength: f64,
    /// Fibre length.
    pub lm: f64,
    /// Tendon length.
    pub lt: f64,
    /// Fibre lengthening speed.
    pub lm_dot: f64,
}

impl Muscle {
    /// The force the muscle carries at zero activity (`Ft0`): the passive pull of a
    /// three-element muscle, 0 for the other models.
    pub fn passive_force(&self, lmt: f64) -> f64 {
        match &self.model {
            StrengthModel::ThreeElement { law, .. } => law.passive_force(lmt),
            _ => 0.0,
        }
    }

    /// The strength and the element lengths at origin–insertion length `lmt`, its rate
    /// `lmt_dot`, and fibre force `force` (for the tendon's stretch).
    pub fn state(&self, lmt: f64, lmt_dot: f64, force: f64) -> MuscleState {
        match &self.model {
            StrengthModel::Constant | StrengthModel::Varying(_) => MuscleState {
                strength: self.strength,
                lm: 0.0,
                lt: 0.0,
                lm_dot: 0.0,
            },
            StrengthModel::TwoElement {
                lf0,
                lt0,
                epsilon0,
                v0,
                ..
            } => {
                let f0 = self.strength;
                let lm = lmt - lt0;
                let length_factor = 2.0 * lm / lf0 - 1.0;
                let speed_factor = 1.0 - lmt_dot / v0;
                let strength = (f0 * length_factor * speed_factor).max(0.0);
                let lt = lt0 * (1.0 + epsilon0 * force / f0);
                MuscleState {
                    strength,
                    lm: lmt - lt,
                    lt,
                    lm_dot: lmt_dot,
                }
            }
            StrengthModel::ThreeElement { law, .. } => {
                let state = law.corrected(lmt, lmt_dot, force);
                MuscleState {
                    strength: law.strength(lmt, lmt_dot),
                    lm: state.lm,
                    lt: state.lt,
                    lm_dot: lmt_dot,
                }
            }
        }
    }
}

/// The shape of a wrapping surface, in its own frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// `AnySurfCylinder`: infinite along the z axis (**I**: the length and caps are not
    /// modelled, the string is assumed to meet the mantle).
    Cylinder {
        /// The radius.
        radius: f64,
    },
    /// `AnySurfEllipsoid` (semi-axes `Radius` along x, y, z) and `AnySurfSphere` (all three
    /// the `Radius`).
    Ellipsoid {
        /// The semi-axes.
        radii: Vector3<f64>,
    },
    /// `AnySurfTorus`: the tube of radius `MinorRadius` round the circle of radius
    /// `MajorRadius` in the xy-plane ([`super::torus`]).
    Torus {
        /// `MajorRadius`.
        major: f64,
        /// `MinorRadius`.
        minor: f64,
    },
}

/// A surface a shortest-path muscle wraps over.
#[derive(Debug, Clone, PartialEq)]
pub struct WrapSurface {
    /// The surface's name (`WrapSurf`).
    pub short: String,
    /// The frame (the node holding the surface).
    pub frame: usize,
    /// The surface's place in that frame (its `sRel` and `ARel`).
    pub offset: Vector3<f64>,
    /// See `offset`.
    pub rotation: Matrix3<f64>,
    /// Its shape.
    pub shape: Shape,
    /// The number of points of the string over a curved surface (`SPLine.StringMesh`).
    pub mesh: usize,
    /// Its index among the wrapping surfaces of the study's muscles (for the side the string
    /// keeps, [`super::kin::State::sides`]).
    pub slot: usize,
    /// Where the string should pass: the mean of `SPLine.InitWrapPosVectors`, read in the
    /// surface's frame (**I**: the reference names no frame; read so, the points of the
    /// force-dependent-kinematics knee lie over the front of the condyle, where its
    /// quadriceps must run to extend the knee, while read globally they lie by the hip).
    /// The string keeps the hint's side of the cylinder; without a hint it runs straight
    /// when it clears the cylinder and the shorter way round otherwise.
    pub hint: Option<Vector3<f64>>,
}

impl WrapSurface {
    /// Whether `local` (a point in the surface's frame) lies inside the surface.
    pub fn contains(&self, local: &Vector3<f64>) -> bool {
        match &self.shape {
            Shape::Cylinder { radius } => local.xy().norm() < *radius,
            Shape::Ellipsoid { radii } => local.component_div(radii).norm_squared() < 1.0,
            Shape::Torus { major, minor } => super::torus::Torus {
                major: *major,
                minor: *minor,
            }
            .contains(local),
        }
    }
}

/// A recruited force: a muscle or an actuator.
#[derive(Debug, Clone)]
pub struct Muscle {
    /// The object.
    pub object: ObjectId,
    /// Absolute name.
    pub name: String,
    /// Its path.
    pub path: Path,
    /// The nominal strength (`F0` of the muscle model, or `Strength`).
    pub strength: f64,
    /// The strength model.
    pub model: StrengthModel,
    /// Whether it counts in `MaxMuscleActivity` (muscles) or in
    /// `MaxRecruitedActuatorActivity` (recruited actuators).
    pub is_muscle: bool,
}

/// `AnyLigamentModelPol`: the force of a ligament of length `L` (semantics §4.3, **D**): with
/// the strain `ε = (L − L0)/L0` and `x = ε/eps1`, zero for `ε ≤ 0`, then
/// `F/F1 = a0·x + ((4 − 3a0 − a1)/2)·x² + ((a0 + a1 − 2)/2)·x⁴` up to `x = 1` (value, slope
/// `a0·F1/eps1` at the slack point and `a1·F1/eps1` at `eps1` as the four conditions ask), and
/// with `LinRegionOnOff = On` the straight line `1 + a1·(x − 1)` beyond; with `Off` the
/// fourth-order polynomial goes on and diverges (T, Muscle modeling lesson 7).
#[derive(Debug, Clone, PartialEq)]
pub struct LigamentLaw {
    /// The model object.
    pub object: ObjectId,
    /// Its absolute name.
    pub name: String,
    /// Slack length; `None` when the model leaves it to `LigamentLengthAdjustment`.
    pub l0: Option<f64>,
    /// Strain at which the force is `f1`.
    pub eps1: f64,
    /// Force at `eps1`.
    pub f1: f64,
    /// Slope factor at the slack point.
    pub a0: f64,
    /// Slope factor at `eps1`.
    pub a1: f64,
    /// Whether the force goes on linearly beyond `eps1`.
    pub lin_region: bool,
}

impl LigamentLaw {
    /// The tension (≥ 0) at length `length` and its derivative with respect to the length.
    pub fn tension(&self, length: f64) -> (f64, f64) {
        let Some(l0) = self.l0.filter(|&l0| l0 > 0.0) else {
            return (0.0, 0.0);
        };
        let x = (length - l0) / l0 / self.eps1;
        if x <= 0.0 {
            return (0.0, 0.0);
        }
        let dx = 1.0 / (l0 * self.eps1);
        let (a0, a1) = (self.a0, self.a1);
        let (c2, c4) = ((4.0 - 3.0 * a0 - a1) / 2.0, (a0 + a1 - 2.0) / 2.0);
        let (f, df) = if x > 1.0 && self.lin_region {
            (1.0 + a1 * (x - 1.0), a1)
        } else {
            (
                a0 * x + c2 * x * x + c4 * x.powi(4),
                a0 + 2.0 * c2 * x + 4.0 * c4 * x.powi(3),
            )
        };
        (self.f1 * f, self.f1 * df * dx)
    }
}

/// A passive element on a path: `AnyLigamentViaPoint`.
#[derive(Debug, Clone)]
pub struct Ligament {
    /// The object.
    pub object: ObjectId,
    /// Absolute name.
    pub name: String,
    /// The frames of the path, origin first.
    pub points: Vec<usize>,
    /// Its force law.
    pub law: LigamentLaw,
}

/// The muscle recruitment criterion (`InverseDynamics.Criterion`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Criterion {
    /// `MR_Polynomial` (the default) with `Power`, and `MR_Quadratic` (power 2).
    Polynomial {
        /// The power (3 by default).
        power: f64,
    },
    /// `MR_Linear`: Σ activities.
    Linear,
    /// `MR_MinMaxStrict`: the largest activity.
    MinMax,
    /// `MR_QuadraticAux`: `Σ aᵢ² + w·Σ aᵢ` (`AuxLinearTerm.Weight`).
    QuadraticAux {
        /// `w`.
        linear: f64,
    },
    /// `MR_MinMaxAux`, and the v3 `RecruitmentSolver` with `RecruitmentLpPenalty` and
    /// `RecruitmentQpPenalty`: `β + e₁·Σ aᵢ + e₂·Σ aᵢ²` with `aᵢ ≤ β`.
    MinMaxAux {
        /// `e₁`.
        linear: f64,
        /// `e₂` (`AuxQuadraticTerm.Weight`).
        quadratic: f64,
    },
}

/// The settings of the study.
#[derive(Debug, Clone)]
pub struct Settings {
    /// Start time.
    pub t_start: f64,
    /// End time.
    pub t_end: f64,
    /// Number of time points, both ends included.
    pub n_step: usize,
    /// Explicit time points (`tArray` with `tArrayOnOff = On`).
    pub t_array: Option<Vec<f64>>,
    /// Gravity. Choice (**U** in the reference): zero when the study does not set it.
    pub gravity: Vector3<f64>,
    /// Recruitment criterion.
    pub criterion: Criterion,
    /// Whether activities are bounded by 1 (`UpperBoundOnOff`, default On).
    pub upper_bound: bool,
    /// Accepted constraint error (`Kinematics.KinematicTol`); choice (**U**): 1e-6.
    pub kinematic_tol: f64,
    /// Newton iterations allowed per step (`Kinematics.MaxIteration`); choice (**U**): 100.
    pub max_iteration: usize,
    /// `SolverType = KinSolOverDeterminate` (of `Kinematics` or `InitialConditions`): Soft
    /// constraints in the least-squares sense, more constraints than coordinates allowed.
    pub over_determinate: bool,
    /// `InverseDynamics.ForceDepKinOnOff = On`.
    pub force_dependent: bool,
}

impl Settings {
    /// The time points: `tArray`, or `nStep` points from `tStart` to `tEnd`, both included.
    pub fn times(&self) -> Vec<f64> {
        if let Some(times) = &self.t_array {
            return times.clone();
        }
        let n = self.n_step.max(1);
        if n == 1 {
            return vec![self.t_start];
        }
        (0..n)
            .map(|i| self.t_start + (self.t_end - self.t_start) * i as f64 / (n - 1) as f64)
            .collect()
    }
}

/// Something in the study that cannot be evaluated or is not supported yet.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Problem {
    /// The object concerned.
    pub object: ObjectId,
    /// What is wrong, with the object's name.
    pub message: String,
}

/// The mechanical system of one study.
#[derive(Debug, Clone)]
pub struct MechSystem {
    /// The study object.
    pub study: ObjectId,
    /// Its absolute name.
    pub study_name: String,
    /// Segments, in the order the walk finds them.
    pub segments: Vec<Segment>,
    /// Every frame used, and the nodes of the segments.
    pub frames: Vec<Frame>,
    /// Frames whose positions are reported (the nodes of the segments), indices into
    /// `frames`.
    pub output_frames: Vec<usize>,
    /// Joints, drivers and other constraints, in the order the walk finds them.
    pub constraints: Vec<Constraint>,
    /// `AnyReacForce` objects.
    pub reaction_forces: Vec<ReactionForce>,
    /// Applied forces.
    pub forces: Vec<Force>,
    /// Muscles and recruited actuators.
    pub muscles: Vec<Muscle>,
    /// Kinematic measures declared in the study's folders, by absolute name, for their
    /// `Pos`, `Vel` and `Acc` outputs.
    pub measures: Vec<(String, Measure)>,
    /// Ligaments.
    pub ligaments: Vec<Ligament>,
    /// The `AnyFunInterpol` objects that expressions of `t` call (`force(t)`).
    pub functions: FxHashMap<ObjectId, super::interp::Interpolation>,
    /// The measures whose `Pos` or `Vel` expressions read during the run (springs, dampers).
    pub state_measures: FxHashMap<ObjectId, Measure>,
    /// Every run-time output the expressions read (object, member).
    pub state_refs: Vec<(ObjectId, String)>,
    /// `AnyOutputFun` objects of the study: name, and their `Val` expression where it reads.
    pub output_funs: Vec<(String, Expr, FrameId)>,
    /// The `AnyForceMomentMeasure`s.
    pub force_measures: Vec<ForceMeasure>,
    /// The number of wrapping surfaces of the muscles and wrapping measures (each a slot of
    /// the sides the strings keep).
    pub wrap_slots: usize,
    /// Every wrapped string of the system (muscles' and measures'), whose sides each step
    /// records for the next ([`super::kin::update_sides`]).
    pub wrapped_strings: Vec<(Vec<usize>, Vec<Vec<WrapSurface>>)>,
    /// Study settings.
    pub settings: Settings,
    /// What could not be evaluated or is not supported.
    pub problems: Vec<Problem>,
    /// Output-only objects of the study that are not computed yet (their outputs are
    /// missing, the run is not affected), with the reason.
    pub not_computed: Vec<(ObjectId, String)>,
    /// Loads of the system that cannot be applied (not supported yet, or broken: a contact
    /// whose STL file cannot be read): the kinematics does not need them, the inverse
    /// dynamics would be wrong without them (reported there as errors).
    pub unsupported_loads: Vec<(ObjectId, String)>,
}

impl MechSystem {
    /// The number of velocity coordinates (6 per segment).
    pub fn dof(&self) -> usize {
        6 * self.segments.len()
    }

    /// The number of constraint equations.
    pub fn constraint_count(&self) -> usize {
        self.constraints.iter().map(Constraint::count).sum()
    }

    /// Puts calibrated values in place of the model's (`<ligament model>.L0`,
    /// `<muscle model>.Lt0`).
    pub fn calibrate(&mut self, calibration: &std::collections::BTreeMap<String, f64>) {
        for muscle in &mut self.muscles {
            let (name, lt0) = match &mut muscle.model {
                StrengthModel::TwoElement { name, lt0, .. } => (name, lt0),
                StrengthModel::ThreeElement { name, law, .. } => (name, &mut law.lt0),
                StrengthModel::Constant | StrengthModel::Varying(_) => continue,
            };
            if let Some(&value) = calibration.get(&format!("{name}.Lt0")) {
                *lt0 = value;
            }
        }
        for ligament in &mut self.ligaments {
            if let Some(&l0) = calibration.get(&format!("{}.L0", ligament.law.name)) {
                ligament.law.l0 = Some(l0);
            }
        }
    }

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
            Evaluator::new(model, catalog),
        )
    }

    /// [`Self::collect`] with the values `eval` gives (a design study's variables set).
    pub fn collect_with<'a>(
        model: &'a Model,
        catalog: &'a Catalog,
        data_files: &'a DataFiles,
        study: ObjectId,
        eval: Evaluator<'a>,
    ) -> MechSystem {
        let mut collector = Collector {
            model,
            catalog,
            data_files,
            eval,
            visited: FxHashSet::default(),
            frame_index: FxHashMap::default(),
            segment_index: FxHashMap::default(),
            pending_measures: Vec::new(),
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
                wrap_slots: 0,
                wrapped_strings: Vec::new(),
                settings: default_settings(),
                problems: Vec::new(),
            },
        };
        collector.system.settings = collector.settings(study);
        collector.visited.insert(study);
        for &child in &model.object(study).children {
            collector.visit(child);
        }
        collector.study_variables(study);
        collector.force_measures();
        collector.system
    }
}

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
    system: MechSystem,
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
/// frame's axes (semantics §1.2: a scaled rotation in `Demo.SliderCrank3D.any`); **U** whether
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
    let ExprKind::Path { dots, segments } = &site.expr.kind else {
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
    if let anyscript_model::model::Resolution::Unverified { owner } = resolution
        && let [.., last] = segments
        && matches!(last.name.as_str(), "Pos" | "Vel")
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
    resolution
}

/// What a run-time output member names: a kinematic measure's `Pos` or `Vel` (`lin.Pos` in a
/// spring's force), a segment's `r`, `rDot`, `rDDot`, `omega`, `omegaDot`, `Axes`, `Ekin` or
/// `Epot`, a node's `r`, or a study's `MaxMuscleActivity` (in an `AnyOutputFun`).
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
        return matches!(name.as_str(), "Pos" | "Vel").then(|| (*owner, name.clone()));
    }
    let owner = model.follow(*owner, catalog)?;
    let class = &model.object(owner).class;
    let is = |ancestor: &str| catalog.is_subclass_of(class, ancestor);
    let known = if is("AnySeg") {
        matches!(
            name.as_str(),
            "r" | "rDot" | "rDDot" | "omega" | "omegaDot" | "Axes" | "Ekin" | "Epot"
        )
    } else if is("AnyRefNode") {
        name == "r"
    } else if is("AnyRecruitedForce") && muscle_output(name) {
        // What inverse dynamics gives of a muscle or actuator at each step (a study's
        // `Pmet_total = r.Ham.Pmet + ...;` for an output function).
        true
    } else if is("AnyLigament") && matches!(name.as_str(), "Fin" | "Fout") {
        true
    } else if is("AnyKinMeasure") {
        // Muscles and ligaments are measures too (their `Pos` and `Vel`).
        matches!(name.as_str(), "Pos" | "Vel")
    } else if is("AnyKinStudy") {
        name == "MaxMuscleActivity"
    } else {
        false
    };
    known.then(|| (owner, name.clone()))
}

/// The outputs of a muscle or recruited actuator that inverse dynamics computes per step.
fn muscle_output(name: &str) -> bool {
    matches!(
        name,
        "Fm" | "Ft"
            | "Fp"
            | "Fout"
            | "Activity"
            | "CorrectedActivity"
            | "Strength"
            | "Pmet"
            | "Pmt"
            | "Lmt"
            | "LmtDot"
            | "Lm"
            | "Lt"
    )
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
                            Some(site) => walk(model, catalog, &site.expr, site.frame, depth + 1),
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

impl Collector<'_> {
    /// Resolves each `AnyForceMomentMeasure`: the body of its frame, and which of the study's
    /// forces it lists (a listed force the study does not have adds nothing); and each
    /// `AnyForceMomentMeasure2`: its segments, its point and its forces.
    fn force_measures(&mut self) {
        for id in std::mem::take(&mut self.pending_measures) {
            let name = self.model.absolute_name(id);
            let second = self.class(id) == "AnyForceMomentMeasure2";
            let mut bodies = Vec::new();
            let mut about = None;
            let mut parts = Vec::new();
            for &child in &self.model.object(id).children.clone() {
                if self.model.object(child).kind != ObjectKind::Reference {
                    continue;
                }
                let target = self.model.follow(child, self.catalog);
                if let Some(frame) = target
                    && self.is(frame, "AnyRefFrame")
                    && !self.is(frame, "AnyForceBase")
                {
                    if second && self.is(frame, "AnySeg") {
                        bodies.extend(self.body_of(frame));
                    } else if second && about.is_none() {
                        about = self.frame_of(frame);
                    } else if !second && bodies.is_empty() {
                        bodies.extend(self.body_of(frame));
                    }
                    continue;
                }
                // A reaction the model names only by its path (`&Joint.Constraints.Reaction`)
                // has no object; its name still finds it.
                let listed = match target {
                    Some(target) => Some(self.model.absolute_name(target)),
                    None => self.reference_name(child),
                };
                if let Some(listed) = listed {
                    parts.extend(self.force_part(target, &listed));
                }
            }
            let (mut gravity, mut inertia) = (false, false);
            if second {
                let lists = ["IncludeSegments", "IncludeForces", "RefPoint"]
                    .map(|member| (member, self.pointers(id, member)));
                if let Some((member, _)) = lists.iter().find(|(_, list)| list.is_none()) {
                    let text = format!(
                        "{name}.{member} : only pointers written out are followed (not a search such as ObjSearch): its outputs are missing"
                    );
                    self.system.not_computed.push((id, text));
                    continue;
                }
                let [segments, forces, point] = lists.map(|(_, list)| list.unwrap_or_default());
                for (target, _) in segments {
                    if let Some(target) = target {
                        bodies.extend(self.body_of(target));
                    }
                }
                for (target, listed) in forces {
                    parts.extend(self.force_part(target, &listed));
                }
                if let Some((Some(point), _)) = point.into_iter().next() {
                    about = self.frame_of(point);
                }
                gravity = self.number_or(id, "IncludeGravity", 0.0) != 0.0;
                inertia = self.number_or(id, "IncludeInertiaForces", 0.0) != 0.0;
            }
            bodies.dedup();
            if bodies.is_empty() {
                let text = if second {
                    format!("{name} : lists no segment (IncludeSegments): its outputs are missing")
                } else {
                    format!("{name} : refers to no frame: its outputs are missing")
                };
                self.system.not_computed.push((id, text));
                continue;
            }
            self.system.force_measures.push(ForceMeasure {
                name,
                bodies,
                about,
                parts,
                gravity,
                inertia,
            });
        }
    }

    /// The body of a frame.
    fn body_of(&mut self, frame: ObjectId) -> Option<Body> {
        self.frame_of(frame)
            .map(|frame| self.system.frames[frame].body)
    }

    /// The objects (or, for members without one, the absolute names) that a member holding
    /// pointers points at: `IncludeForces = {&.Constraints.Reaction, &.Muscle};`, or one
    /// pointer (`RefPoint = &.Node;`). Empty when the member is not set; `None` when it is set
    /// to something else than pointers written out (a search: `ObjSearch(...)`).
    fn pointers(&self, id: ObjectId, member: &str) -> Option<Vec<(Option<ObjectId>, String)>> {
        let Some(site) = self
            .member(id, member)
            .and_then(|member| Evaluator::winning_site(self.model, member))
        else {
            return Some(Vec::new());
        };
        let mut out = Vec::new();
        self.pointed(&site.expr, site.frame, 0, &mut out)?;
        Some(out)
    }

    /// What `expr` points at, into `out`: pointers (`&.Muscle`), arrays of them, and the
    /// pointer variables that hold them (`AnyObjectPtr List = {&.A, &.B};`); `None` for
    /// anything else.
    fn pointed(
        &self,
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
                let site = Evaluator::winning_site(self.model, object)?;
                self.pointed(&site.expr, site.frame, depth + 1, out)
            }
            _ => None,
        }
    }

    /// Which of the system's forces is the object `target` (or, with no object, the one named
    /// `name`).
    fn force_part(&self, target: Option<ObjectId>, name: &str) -> Option<ForcePart> {
        let is = |object: ObjectId| Some(object) == target;
        let system = &self.system;
        system
            .forces
            .iter()
            .position(|f| is(f.object))
            .map(ForcePart::Applied)
            .or_else(|| {
                system
                    .constraints
                    .iter()
                    .position(|c| is(c.object) || c.reaction_name == name)
                    .map(ForcePart::Constraint)
            })
            .or_else(|| {
                system
                    .reaction_forces
                    .iter()
                    .position(|r| is(r.object))
                    .map(ForcePart::ReactionForce)
            })
            .or_else(|| {
                system
                    .muscles
                    .iter()
                    .position(|m| is(m.object))
                    .map(ForcePart::Muscle)
            })
    }

    /// The absolute name a reference points at, also when that is a member of a built-in
    /// class with no object of its own.
    fn reference_name(&self, reference: ObjectId) -> Option<String> {
        let site = Evaluator::winning_site(self.model, reference)?;
        self.path_name(&site.expr, site.frame)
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

    /// The study's own variables whose values follow the motion or the time, such as the
    /// hand-written checks of `InverseDynamics = { AnyVec3 M = ...; };`: reported at every step
    /// like an `AnyOutputFun`'s `Val` (semantics §2.3; **I** that the study's folders are where
    /// such derived outputs live, as the tutorials write them).
    fn study_variables(&mut self, study: ObjectId) {
        let mut stack: Vec<ObjectId> = self.model.object(study).children.clone();
        stack.reverse();
        while let Some(id) = stack.pop() {
            let object = self.model.object(id);
            if !matches!(object.kind, ObjectKind::Declared | ObjectKind::Member)
                || self.is(id, "AnyStudy")
            {
                continue;
            }
            stack.extend(object.children.iter().rev().copied());
            // Settings (tEnd, Gravity) are members; only declared variables are outputs.
            if object.kind != ObjectKind::Declared || object.values.is_empty() {
                continue;
            }
            let Some(site) = Evaluator::winning_site(self.model, id).cloned() else {
                continue;
            };
            if !varies(self.model, self.catalog, &site.expr, site.frame) {
                continue;
            }
            self.collect_functions(&site.expr, site.frame, 0);
            let name = self.model.absolute_name(id);
            self.system.output_funs.push((name, site.expr, site.frame));
        }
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
        self.names(&site.expr, site.frame, depth, &mut out)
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
            let ExprKind::Path { dots, segments } = &site.expr.kind else {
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
        if !varies(self.model, self.catalog, &site.expr, site.frame) {
            return None;
        }
        self.collect_functions(&site.expr, site.frame, 0);
        Some(Quantity::Timed {
            expr: site.expr,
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
                    if (member == "Pos" || member == "Vel")
                        && !self.system.state_measures.contains_key(&owner)
                        && let Some(measure) = self.measure_of(owner)
                    {
                        self.system.state_measures.insert(owner, measure);
                    }
                    if !self.system.state_refs.contains(&(owner, member.clone())) {
                        self.system.state_refs.push((owner, member));
                    }
                } else if let anyscript_model::model::Resolution::Object(id) = resolution
                    && let Some(site) = Evaluator::winning_site(self.model, id).cloned()
                {
                    self.collect_functions(&site.expr, site.frame, depth + 1);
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

    fn settings(&mut self, study: ObjectId) -> Settings {
        let mut settings = default_settings();
        settings.t_start = self.number_or(study, "tStart", 0.0);
        settings.t_end = self.number_or(study, "tEnd", 1.0);
        let n_step = self.number_or(study, "nStep", 100.0);
        if n_step >= 1.0 && n_step.fract() == 0.0 {
            settings.n_step = n_step as usize;
        } else {
            let name = self.model.absolute_name(study);
            self.problem(
                study,
                format!("{name}.nStep : must be a whole number of at least 1"),
            );
        }
        if self.number_or(study, "tArrayOnOff", 0.0) != 0.0 {
            settings.t_array = self.vector(study, "tArray");
        }
        settings.gravity = self.vec3_or(study, "Gravity", Vector3::zeros());
        for operation in ["Kinematics", "KinematicAnalysis", "InitialConditions"] {
            let solver = self
                .identifiers(study, &format!("{operation}.SolverType"))
                .and_then(|names| names.first().cloned());
            if solver.as_deref() == Some("KinSolOverDeterminate") {
                settings.over_determinate = true;
            }
        }
        for operation in ["Kinematics", "KinematicAnalysis"] {
            if self.member(study, operation).is_some() {
                settings.kinematic_tol =
                    self.number_or(study, &format!("{operation}.KinematicTol"), 1e-6);
                let max = self.number_or(study, &format!("{operation}.MaxIteration"), 100.0);
                settings.max_iteration = max.max(1.0) as usize;
            }
        }
        // The v3 settings (semantics §5): min/max with an optional linear penalty e₁
        // (RecruitmentLpPenalty) and, for the QP solver only, a quadratic one e₂
        // (RecruitmentQpPenalty). A Criterion, when given, decides.
        let legacy = [
            "RecruitmentSolver",
            "RecruitmentLpPenalty",
            "RecruitmentQpPenalty",
        ];
        if legacy.iter().any(|m| self.member(study, m).is_some()) {
            let solver = self
                .identifiers(study, "RecruitmentSolver")
                .and_then(|names| names.first().cloned());
            let quadratic = match solver.as_deref() {
                Some("MinMaxOOSolQP") | None => self.number_or(study, "RecruitmentQpPenalty", 0.0),
                _ => 0.0,
            };
            settings.criterion = Criterion::MinMaxAux {
                linear: self.number_or(study, "RecruitmentLpPenalty", 0.0),
                quadratic,
            };
        }
        settings.force_dependent =
            self.number_or(study, "InverseDynamics.ForceDepKinOnOff", 0.0) != 0.0;
        for operation in ["InverseDynamics", "InverseDynamicAnalysis"] {
            let path = format!("{operation}.Criterion");
            if self.member(study, &path).is_none() {
                continue;
            }
            let kind = self
                .identifiers(study, &format!("{path}.Type"))
                .and_then(|names| names.first().cloned());
            let power = self.number_or(study, &format!("{path}.Power"), 3.0);
            settings.criterion = match kind.as_deref() {
                None | Some("MR_Polynomial") => Criterion::Polynomial { power },
                Some("MR_Quadratic") => Criterion::Polynomial { power: 2.0 },
                Some("MR_Linear") => Criterion::Linear,
                Some("MR_MinMaxStrict") => Criterion::MinMax,
                // Choice (U): the weights default to 0 (MR_QuadraticAux with weight 0 is
                // MR_Quadratic, T lesson 6).
                Some("MR_QuadraticAux") => Criterion::QuadraticAux {
                    linear: self.number_or(study, &format!("{path}.AuxLinearTerm.Weight"), 0.0),
                },
                Some("MR_MinMaxAux") => Criterion::MinMaxAux {
                    linear: self.number_or(study, &format!("{path}.AuxLinearTerm.Weight"), 0.0),
                    quadratic: self.number_or(
                        study,
                        &format!("{path}.AuxQuadraticTerm.Weight"),
                        0.0,
                    ),
                },
                Some(other) => {
                    let name = self.model.absolute_name(study);
                    self.problem(
                        study,
                        format!("{name}.{path}.Type : {other} is not supported yet"),
                    );
                    Criterion::Polynomial { power }
                }
            };
            if !(1.0..=5.0).contains(&power) {
                let name = self.model.absolute_name(study);
                self.problem(
                    study,
                    format!("{name}.{path}.Power : must lie between 1 and 5"),
                );
            }
            settings.upper_bound =
                self.number_or(study, &format!("{path}.UpperBoundOnOff"), 1.0) != 0.0;
        }
        settings
    }

    /// The joints and drivers declared inside a driver are constraints of the system too, not
    /// only its measures: `AnyKinEqSimpleDriver RHBoxDriver = {AnyRevoluteJoint RHBox = {...};
    /// ...};` (AMMR's box lift) holds the hand on the box with the joint's five constraints
    /// and drives the sixth. The measures declared there are the study's measures as well
    /// (their `Pos`, `Vel` and `Acc` are output).
    fn visit_declared_kinematics(&mut self, id: ObjectId) {
        for child in self.model.object(id).children.clone() {
            if self.model.object(child).kind == ObjectKind::Declared
                && (self.is(child, "AnyJoint")
                    || self.is(child, "AnyKinEq")
                    || self.is(child, "AnyKinMeasure"))
            {
                self.visit_object(child);
            }
        }
    }

    /// Visits a child of the study or of a folder the study reaches.
    fn visit(&mut self, id: ObjectId) {
        let object = self.model.object(id);
        match object.kind {
            // Nothing mechanical is made from a data file (an AnyInputC3D's folders hold
            // values and functions, which their users read).
            ObjectKind::Member | ObjectKind::Global | ObjectKind::Root | ObjectKind::Generated => {
                return;
            }
            ObjectKind::Reference => {
                let Some(target) = self.model.follow(id, self.catalog) else {
                    return;
                };
                // A reference to a frame or a measure is an input of its owner, not a member;
                // one to a member object (`&Joint.Constraints.Reaction`) names a part of an
                // object the study reaches by its own declaration or not at all.
                if self.is(target, "AnyRefFrame") && !self.is(target, "AnySeg")
                    || self.model.object(target).kind == ObjectKind::Member
                {
                    return;
                }
                self.visit_object(target);
                return;
            }
            ObjectKind::Declared => {}
        }
        self.visit_object(id);
    }

    fn visit_object(&mut self, id: ObjectId) {
        if !self.visited.insert(id) {
            return;
        }
        if self.is(id, "AnyStudy") {
            return;
        }
        if self.has_dangling_reference(id) {
            return;
        }
        if self.is(id, "AnySeg") {
            self.segment(id);
        } else if self.is(id, "AnyJoint") {
            self.joint(id);
            return;
        } else if self.is(id, "AnyKinEqDriver") || self.is(id, "AnyKinDriver") {
            self.driver(id, ConstraintRole::Driver);
            self.visit_declared_kinematics(id);
            return;
        } else if self.is(id, "AnyKinEq") {
            self.driver(id, ConstraintRole::Other);
            self.visit_declared_kinematics(id);
            return;
        } else if self.is(id, "AnyReacForce") {
            self.reaction_force(id);
            return;
        } else if self.is(id, "AnyForce3D") || self.is(id, "AnyMoment3D") {
            self.as_load(id, Self::force3d);
            return;
        } else if self.is(id, "AnyForce") {
            self.as_load(id, Self::generalized_force);
            return;
        } else if self.is(id, "AnyMuscle") || self.is(id, "AnyRecruitedActuator") {
            self.as_load(id, Self::muscle);
            return;
        } else if self.is(id, "AnyLigament") {
            self.as_load(id, Self::ligament);
            return;
        } else if self.is(id, "AnyKinMeasure") {
            // A measure acts only through the objects that use it; it is reported when it can
            // be evaluated, and never fails the study (a drawing-only AnyKinPLine, an
            // unsupported AnyKinCoM).
            let problems = self.system.problems.len();
            if let Some(measure) = self.measure_of(id) {
                let name = self.model.absolute_name(id);
                self.system.measures.push((name, measure));
            }
            self.system.problems.truncate(problems);
            return;
        } else if self.class(id) == "AnyOutputFun" {
            // User outputs (semantics §2.3): `Val` evaluated at every step.
            if let Some(member) = self.member(id, "Val")
                && let Some(site) = Evaluator::winning_site(self.model, member).cloned()
            {
                self.collect_functions(&site.expr, site.frame, 0);
                let name = self.model.absolute_name(id);
                self.system.output_funs.push((name, site.expr, site.frame));
            }
            return;
        } else if self.is(id, "AnyMuscleModel") || self.is(id, "AnyLigamentModel") {
            // Measures and strength models act only through the objects that use them.
            return;
        } else if self.is(id, "AnyForceSurfaceContact") {
            self.surface_contact(id);
            return;
        } else if let class = self.class(id)
            && class.starts_with("AnyForceMomentMeasure")
        {
            // Output only: the forces it sums are members of the study in their own right,
            // and reaching them through it would add nothing.
            if class == "AnyForceMomentMeasure" || class == "AnyForceMomentMeasure2" {
                self.pending_measures.push(id);
            } else {
                let name = self.model.absolute_name(id);
                self.system.not_computed.push((
                    id,
                    format!("{name} : {class} is not computed yet: its outputs are missing"),
                ));
            }
            return;
        }
        let children = self.model.object(id).children.clone();
        for child in children {
            self.visit(child);
        }
    }

    fn short_name(&self, id: ObjectId) -> String {
        self.model.object(id).name.to_string()
    }

    fn segment_of(&mut self, id: ObjectId) -> usize {
        if let Some(&index) = self.segment_index.get(&id) {
            return index;
        }
        let mass = self.number_or(id, "Mass", 0.0);
        if self.member(id, "Mass").is_none() {
            let name = self.model.absolute_name(id);
            self.problem(id, format!("{name}.Mass : missing"));
        }
        let jii = self.vec3_or(id, "Jii", Vector3::zeros());
        // Choice (U in the reference): Jij = {Jxy, Jxz, Jyz}, entered as the off-diagonal
        // entries of the inertia tensor.
        let jij = self.vec3_or(id, "Jij", Vector3::zeros());
        let s_com = self.vec3_or(id, "sCoM", Vector3::zeros());
        let about_com = self.number_or(id, "JaboutCoMOnOff", 0.0) != 0.0;
        let mut inertia = Matrix3::new(
            jii.x, jij.x, jij.y, //
            jij.x, jii.y, jij.z, //
            jij.y, jij.z, jii.z,
        );
        if !about_com {
            // Choice (I in the reference): with JaboutCoMOnOff = Off the inertia is about the
            // segment's origin; shift it to the centre of mass.
            inertia -=
                mass * (Matrix3::identity() * s_com.norm_squared() - s_com * s_com.transpose());
        }
        let r0 = self.vec3_or(id, "r0", Vector3::zeros());
        let axes0 = self.mat3_or(id, "Axes0");
        let index = self.system.segments.len();
        self.system.segments.push(Segment {
            object: id,
            name: self.model.absolute_name(id),
            short: self.short_name(id),
            r0,
            axes0,
            mass,
            inertia,
            s_com,
        });
        self.segment_index.insert(id, index);
        index
    }

    fn segment(&mut self, id: ObjectId) {
        self.segment_of(id);
        // Report the positions of every node of the segment.
        let mut stack = vec![id];
        while let Some(current) = stack.pop() {
            let children = self.model.object(current).children.clone();
            for child in children.into_iter().rev() {
                let object = self.model.object(child);
                if object.kind == ObjectKind::Declared && self.is(child, "AnyRefNode") {
                    if let Some(frame) = self.frame_of(child) {
                        self.system.output_frames.push(frame);
                    }
                    stack.push(child);
                }
            }
        }
    }

    /// The frame of a segment, fixed frame or node (following references).
    fn frame_of(&mut self, id: ObjectId) -> Option<usize> {
        let id = self.model.follow(id, self.catalog)?;
        if let Some(&index) = self.frame_index.get(&id) {
            return Some(index);
        }
        let (body, s, axes) = if self.is(id, "AnySeg") {
            (
                Body::Segment(self.segment_of(id)),
                Vector3::zeros(),
                Matrix3::identity(),
            )
        } else if self.is(id, "AnyFixedRefFrame") {
            let origin = self.vec3_or(id, "Origin", Vector3::zeros());
            let axes = self.mat3_or(id, "Axes");
            (Body::Ground, origin, axes)
        } else if self.is(id, "AnyRefNode") {
            let parent = self.model.object(id).parent?;
            let Some(parent_frame) = self.frame_of(parent) else {
                let name = self.model.absolute_name(id);
                self.problem(
                    id,
                    format!("{name} : a node must be inside a segment, a fixed frame or a node"),
                );
                return None;
            };
            let s_rel = self.vec3_or(id, "sRel", Vector3::zeros());
            let a_rel = self.mat3_or(id, "ARel");
            let parent = &self.system.frames[parent_frame];
            (
                parent.body,
                parent.s + parent.axes * s_rel,
                parent.axes * a_rel,
            )
        } else {
            let name = self.model.absolute_name(id);
            let class = self.class(id);
            self.problem(
                id,
                format!("{name} : {class} is not supported as a reference frame yet"),
            );
            return None;
        };
        let index = self.system.frames.len();
        self.system.frames.push(Frame {
            object: id,
            name: self.model.absolute_name(id),
            body,
            s,
            axes,
        });
        self.frame_index.insert(id, index);
        Some(index)
    }

    /// The reference and declared children of `id` whose (followed) class derives from
    /// `ancestor`, in declaration order, as their targets.
    /// A joint's `Linear` measure: the position of its second frame from its first, in the
    /// first frame's axes (**I**: as the joint's translational constraints measure it; the FDK
    /// knee lists the shank first so that x runs along the tibial plateau).
    fn joint_linear(&mut self, joint: ObjectId) -> Option<Measure> {
        let geometry = self.joint_geometry(joint)?;
        let [from, to] = geometry.frames;
        Some(Measure::Linear {
            from: Some(from),
            to,
            reference: LinearRef::Frame(0),
        })
    }

    /// Whether a mechanical element has a reference that leads to no object (reported): the
    /// load checks cannot tell for members of objects whose class builds them (an
    /// `AnyInputC3D`'s markers), and skipping it would run the element without its input.
    fn has_dangling_reference(&mut self, id: ObjectId) -> bool {
        const ELEMENTS: [&str; 12] = [
            "AnySeg",
            "AnyJoint",
            "AnyKinEqDriver",
            "AnyKinDriver",
            "AnyKinEq",
            "AnyReacForce",
            "AnyForce3D",
            "AnyMoment3D",
            "AnyForce",
            "AnyMuscle",
            "AnyRecruitedActuator",
            "AnyLigament",
        ];
        if !ELEMENTS.iter().any(|class| self.is(id, class)) {
            return false;
        }
        let dangling: Vec<ObjectId> = self
            .model
            .object(id)
            .children
            .iter()
            .copied()
            .filter(|&child| {
                self.model.object(child).kind == ObjectKind::Reference
                    && self.model.follow(child, self.catalog).is_none()
                    && joint_linear_reference(self.model, self.catalog, child).is_none()
            })
            .collect();
        for &child in &dangling {
            let Some(site) = self.model.object(child).values.first() else {
                continue;
            };
            let target = describe_path(&site.expr);
            let built_in = match &site.expr.kind {
                ExprKind::Path { dots, segments } => {
                    match self
                        .model
                        .resolve(site.frame, *dots, segments, self.catalog)
                    {
                        anyscript_model::model::Resolution::Member { owner, name, .. } => {
                            Some((self.model.absolute_name(owner), name, self.class(owner)))
                        }
                        _ => None,
                    }
                }
                _ => None,
            };
            let name = self.model.absolute_name(child);
            let message = match built_in {
                // `AnyKinLinear &lin = .KneeJoint.Linear;`: a part every object of the class
                // has, which the model never writes out.
                Some((owner, member, class)) => format!(
                    "{name} : the reference to {owner}.{member}, a built-in member of {class}, is not supported yet"
                ),
                None => format!("{name} : the reference {target} leads to no object of the model"),
            };
            self.problem(child, message);
        }
        !dangling.is_empty()
    }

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

    fn joint_geometry(&mut self, id: ObjectId) -> Option<JointGeometry> {
        let name = self.model.absolute_name(id);
        let class = self.class(id);
        let axis = |this: &mut Self, member: &str, default: Axis| -> Axis {
            match this.value(id, member) {
                None => default,
                Some(value) => axis_of(&value).unwrap_or_else(|| {
                    this.problem(id, format!("{name}.{member} : expected x, y or z"));
                    default
                }),
            }
        };
        let kind = match class.as_str() {
            "AnyRevoluteJoint" => JointKind::Revolute {
                axis: axis(self, "Axis", 2),
            },
            // Choice (I): the catalog states no default axis for these; z as for revolute.
            "AnyPrismaticJoint" => JointKind::Prismatic {
                axis: axis(self, "Axis", 2),
            },
            "AnyCylindricalJoint" => JointKind::Cylindrical {
                axis: axis(self, "Axis", 2),
            },
            "AnySphericalJoint" => JointKind::Spherical,
            // Choice (I): Axis1 = z, Axis2 = x when not given (as in Demo.SliderCrank3D).
            "AnyUniversalJoint" => JointKind::Universal {
                axis1: axis(self, "Axis1", 2),
                axis2: axis(self, "Axis2", 0),
            },
            // Choice (I): z when Axis is not given, as for the other joints.
            "AnyTransSphericalJoint" => JointKind::TransSpherical {
                axis: axis(self, "Axis", 2),
                orientation: self.joint_orientation(id)?,
            },
            "AnyStdJoint" => JointKind::Std,
            _ => {
                self.problem(id, format!("{name} : {class} is not supported yet"));
                return None;
            }
        };
        let frames = self.inputs(id, "AnyRefFrame");
        if frames.len() != 2 {
            self.problem(
                id,
                format!(
                    "{name} : a joint needs two reference frames, {} given",
                    frames.len()
                ),
            );
            return None;
        }
        let a = self.frame_of(frames[0])?;
        let b = self.frame_of(frames[1])?;
        Some(JointGeometry {
            kind,
            frames: [a, b],
        })
    }

    /// A joint: reactions on by default, constraints Hard by default.
    fn joint(&mut self, id: ObjectId) {
        let Some(geometry) = self.joint_geometry(id) else {
            return;
        };
        let count = geometry.kind.constraints();
        let name = self.model.absolute_name(id);
        let reactions = self.reaction_types(id, "Constraints.Reaction.Type", count, true);
        let types = self.constraint_types(id, "Constraints.CType", count, ConstraintType::Hard);
        self.system.constraints.push(Constraint {
            object: id,
            reaction_name: format!("{name}.Constraints.Reaction"),
            name,
            short: self.short_name(id),
            class: self.class(id),
            role: ConstraintRole::Joint,
            joint: Some(geometry),
            measure: None,
            motion: Motion::Zero,
            reactions,
            types,
            weights: Vec::new(),
        });
    }

    fn reaction_types(
        &mut self,
        id: ObjectId,
        path: &str,
        count: usize,
        default: bool,
    ) -> Vec<bool> {
        match self.value(id, path) {
            None => vec![default; count],
            Some(value) => match numbers(&value) {
                Some(v) if v.len() == count => v.iter().map(|&x| x != 0.0).collect(),
                Some(v) if v.len() == 1 => vec![v[0] != 0.0; count],
                _ => {
                    let name = self.model.absolute_name(id);
                    self.problem(
                        id,
                        format!("{name}.{path} : expected {count} values of On or Off"),
                    );
                    vec![default; count]
                }
            },
        }
    }

    fn constraint_types(
        &mut self,
        id: ObjectId,
        path: &str,
        count: usize,
        default: ConstraintType,
    ) -> Vec<ConstraintType> {
        let Some(names) = self.identifiers(id, path) else {
            return vec![default; count];
        };
        let parse = |name: &str| match name {
            "Hard" => Some(ConstraintType::Hard),
            "Soft" => Some(ConstraintType::Soft),
            "ForceDep" => Some(ConstraintType::ForceDep),
            _ => None,
        };
        self.per_component(id, path, &names, count, "Hard, Soft or ForceDep", parse)
            .unwrap_or_else(|| vec![default; count])
    }

    /// What each component's identifier of `names` (member `path` of `id`) means: one per
    /// component, or one for all; `None` after reporting anything else.
    fn per_component<T: Clone>(
        &mut self,
        id: ObjectId,
        path: &str,
        names: &[String],
        count: usize,
        allowed: &str,
        parse: impl Fn(&str) -> Option<T>,
    ) -> Option<Vec<T>> {
        let parsed: Option<Vec<T>> = names.iter().map(|n| parse(n)).collect();
        match parsed {
            Some(values) if values.len() == count => Some(values),
            Some(values) if values.len() == 1 => Some(vec![values[0].clone(); count]),
            _ => {
                let name = self.model.absolute_name(id);
                self.problem(
                    id,
                    format!("{name}.{path} : expected {count} values of {allowed}"),
                );
                None
            }
        }
    }

    /// The measure an object stands for.
    fn measure_of(&mut self, id: ObjectId) -> Option<Measure> {
        if let Some(joint) = joint_linear_reference(self.model, self.catalog, id) {
            return self.joint_linear(joint);
        }
        let name = self.model.absolute_name(id);
        if self.is(id, "AnyJoint") {
            return self.joint_geometry(id).map(Measure::Joint);
        }
        if self.is(id, "AnyKinLinear") {
            let frames = self.inputs(id, "AnyRefFrame");
            let mut indices = Vec::new();
            for frame in frames {
                indices.push(self.frame_of(frame)?);
            }
            // Choice (U in the reference): Ref = 0 (the first frame's axes) by default.
            let reference = self.number_or(id, "Ref", 0.0);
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
            return Some(Measure::Linear {
                from,
                to,
                reference,
            });
        }
        if self.is(id, "AnyKinRotational") {
            return self.rotational(id);
        }
        if self.class(id) == "AnyKinCoM" {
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
            return Some(Measure::CoM(segments));
        }
        if self.class(id) == "AnyKinMeasureLinComb" {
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
            return Some(Measure::LinComb {
                parts,
                coef,
                constant,
            });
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
                        format!(
                            "{name}.Functions : expected a list of functions known at load time"
                        ),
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
            return Some(Measure::FunComb { parts, functions });
        }
        if self.class(id) == "AnyKinPointSurface" {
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
            return Some(Measure::PointSurface { points, surface });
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
        let class = self.class(id);
        self.problem(
            id,
            format!("{name} : {class} is not supported as a kinematic measure yet"),
        );
        None
    }

    /// The segments an `AnyKinCoM` refers to: segments, and every segment inside the folders
    /// it refers to.
    fn segments_in(&mut self, id: ObjectId, out: &mut Vec<usize>, depth: usize) {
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

    /// The members `Axis1`, `Axis2`, `Axis3` under `prefix` (`Orientation.` in a joint, none
    /// in an `AnyKinRotational`); default order z, y, x (semantics §1.4: "Standard rotational
    /// order = z,y,x").
    fn rotation_axes(&mut self, id: ObjectId, prefix: &str) -> Option<[Axis; 3]> {
        let mut axes = [2, 1, 0];
        for (k, member) in ["Axis1", "Axis2", "Axis3"].into_iter().enumerate() {
            let path = format!("{prefix}{member}");
            if let Some(value) = self.value(id, &path) {
                match axis_of(&value) {
                    Some(axis) => axes[k] = axis,
                    None => {
                        let name = self.model.absolute_name(id);
                        self.problem(id, format!("{name}.{path} : expected x, y or z"));
                        return None;
                    }
                }
            }
        }
        Some(axes)
    }

    /// The rotation axes of a joint's `Orientation` (RotAxesAngles, default z, y, x).
    fn joint_orientation(&mut self, id: ObjectId) -> Option<[Axis; 3]> {
        let name = self.model.absolute_name(id);
        if let Some(kind) = self
            .identifiers(id, "Orientation.Type")
            .and_then(|names| names.first().cloned())
            && kind != "RotAxesAngles"
        {
            self.problem(
                id,
                format!("{name}.Orientation.Type : only RotAxesAngles is supported yet for joint coordinates, not {kind}"),
            );
            return None;
        }
        let axes = self.rotation_axes(id, "Orientation.")?;
        if axes[0] == axes[1] || axes[1] == axes[2] {
            self.problem(
                id,
                format!("{name}.Orientation : two successive rotation axes are the same (Axis1, Axis2, Axis3)"),
            );
            return None;
        }
        Some(axes)
    }

    fn rotational(&mut self, id: ObjectId) -> Option<Measure> {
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
        Some(Measure::Rotational {
            from,
            to,
            kind,
            axes,
        })
    }

    fn organizer(&mut self, id: ObjectId) -> Option<Vec<usize>> {
        let values = self.vector(id, "MeasureOrganizer")?;
        Some(values.iter().map(|&x| x.max(0.0) as usize).collect())
    }

    /// The measures of a driver, `AnyKinEq`, `AnyReacForce` or `AnyForce`, concatenated and
    /// organised.
    fn measures(&mut self, id: ObjectId) -> Option<Measure> {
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

    fn driver(&mut self, id: ObjectId, role: ConstraintRole) {
        let measure = if self.is(id, "AnyKinDriverMarker") {
            self.marker_measure(id)
        } else {
            self.measures(id)
        };
        let Some(measure) = measure else {
            return;
        };
        let count = measure.dimension();
        // `CType = repmat(nDim, Soft);` (AMMR's drivers): the built-in member is the count.
        self.eval
            .set_member_value(id, "nDim", Value::Number(count as f64));
        let name = self.model.absolute_name(id);
        let class = self.class(id);
        let motion = if role == ConstraintRole::Other {
            Motion::Zero
        } else {
            self.motion(id, &class, count)
        };
        // AnyKinMotion is AnyKinDriver with reactions Off (semantics §1.5, T); AnyKinEq has
        // reactions On (I). A marker's pull is no force of the body either (I): a marker
        // driver's reactions are Off.
        let reaction_default = class != "AnyKinMotion" && class != "AnyKinDriverMarker";
        let reactions = self.reaction_types(id, "Reaction.Type", count, reaction_default);
        // Choice (I, semantics §1.5): drivers are Soft by default (AMS 8 lists the arm's
        // AnyKinMotion drivers as (1:0,1,0)); AnyKinEq is Hard.
        let default_type = if role == ConstraintRole::Driver {
            ConstraintType::Soft
        } else {
            ConstraintType::Hard
        };
        let types = self.constraint_types(id, "CType", count, default_type);
        let weights = if self.is(id, "AnyKinDriverMarker") {
            match self.marker_weights(id, count) {
                Some(weights) => weights,
                None => return,
            }
        } else {
            // Any other driver's `WeightFun` weighs its rows in the over-determinate solver
            // too (AMMR's mannequin drivers are weak, 0.01, against the centre of mass's 1).
            // Weights this engine cannot read leave the rows unweighted, as before (I).
            let problems = self.system.problems.len();
            let weights = self.marker_weights(id, count).unwrap_or_default();
            self.system.problems.truncate(problems);
            weights
        };
        self.system.constraints.push(Constraint {
            object: id,
            reaction_name: format!("{name}.Reaction"),
            name,
            short: self.short_name(id),
            class,
            role,
            joint: None,
            measure: Some(measure),
            motion,
            reactions,
            types,
            weights,
        });
    }

    /// The measure of an `AnyKinDriverMarker`: the global position of its frame (Motion
    /// capture lesson 2: "Driving from GlobalRef is default"), in global axes unless
    /// `Linear.Ref` names the frame's own.
    fn marker_measure(&mut self, id: ObjectId) -> Option<Measure> {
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

    /// The weights of a marker driver's components (`WeightFun = {&.WeightFun};`, an
    /// `AnyFunConst` with one `Value` per component, as AMMR's marker classes write it); empty
    /// when not set. `None` after reporting what cannot be used.
    fn marker_weights(&mut self, id: ObjectId, count: usize) -> Option<Vec<f64>> {
        let name = self.model.absolute_name(id);
        let Some(pointed) = self.pointed_values(id, "WeightFun") else {
            return Some(Vec::new());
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
        if self.class(*function) != "AnyFunConst" {
            self.problem(
                id,
                format!(
                    "{name}.WeightFun : weights that vary in time ({}) are not supported yet: only AnyFunConst",
                    self.class(*function)
                ),
            );
            return None;
        }
        match self.vector(*function, "Value") {
            Some(weights) if weights.len() == count && weights.iter().all(|w| *w >= 0.0) => {
                Some(weights)
            }
            _ => {
                self.problem(
                    id,
                    format!("{name}.WeightFun : expected {count} weights of at least 0 known at load time"),
                );
                None
            }
        }
    }

    /// `PolyCoef` of `id` (a polynomial driver or function): one row of coefficients per
    /// component, in increasing powers of t.
    fn poly_coef(&mut self, id: ObjectId, name: &str, count: usize) -> Motion {
        let Some(value) = self.value(id, "PolyCoef") else {
            self.problem(id, format!("{name}.PolyCoef : missing"));
            return Motion::Unsupported;
        };
        let rows = match &value {
            Value::Array(rows) => rows.iter().map(numbers).collect::<Option<Vec<_>>>(),
            _ => None,
        };
        match rows {
            Some(rows) if rows.len() == count => Motion::PolyCoef(rows),
            _ => {
                self.problem(
                    id,
                    format!(
                        "{name}.PolyCoef : expected {count} rows of numbers known at load time"
                    ),
                );
                Motion::Unsupported
            }
        }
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

    /// `AnyKinEqFourierDriver`: `Type`, `Freq`, `A`, `B`.
    fn fourier(&mut self, id: ObjectId, name: &str, count: usize) -> Motion {
        use super::interp::{Fourier, FourierKind};
        let kind = match self
            .identifiers(id, "Type")
            .and_then(|names| names.first().cloned())
            .as_deref()
        {
            // Choice (U): the default form; CosSin is the first the tutorial lists.
            None | Some("CosSin") => FourierKind::CosSin,
            Some("Cos") => FourierKind::Cos,
            Some("Sin") => FourierKind::Sin,
            Some(other) => {
                self.problem(
                    id,
                    format!("{name}.Type : {other} is not CosSin, Cos or Sin"),
                );
                return Motion::Unsupported;
            }
        };
        if self.member(id, "Freq").is_none() {
            self.problem(id, format!("{name}.Freq : missing"));
            return Motion::Unsupported;
        }
        let freq = self.number_or(id, "Freq", 1.0);
        let (Some(a), Some(b)) = (self.rows(id, "A"), self.rows(id, "B")) else {
            self.problem(
                id,
                format!("{name} : A and B must be matrices of numbers known at load time"),
            );
            return Motion::Unsupported;
        };
        if a.len() != count || b.len() != count {
            self.problem(
                id,
                format!(
                    "{name} : A and B need one row per driven component ({count}), not {} and {}",
                    a.len(),
                    b.len()
                ),
            );
            return Motion::Unsupported;
        }
        if a.iter().zip(&b).any(|(x, y)| x.len() != y.len()) {
            self.problem(
                id,
                format!("{name} : A and B need as many harmonics in each row"),
            );
            return Motion::Unsupported;
        }
        Motion::Fourier(Fourier {
            kind,
            omega: std::f64::consts::TAU * freq,
            a,
            b,
        })
    }

    /// `AnyKinEqInterPolDriver` or `AnyFunInterpol` (`id`): `Type`, `BsplineOrder`, `T`,
    /// `Data` for a driver named `name` of `count` components.
    fn interpolation(&mut self, id: ObjectId, name: &str, count: usize) -> Motion {
        match self.interpolation_of(id) {
            Ok(data) if data.dimension() == count => Motion::Interpolated(data),
            Ok(data) => {
                let own = self.model.absolute_name(id);
                self.problem(
                    id,
                    format!(
                        "{own}.Data : {} rows for the {count} components of {name}",
                        data.dimension()
                    ),
                );
                Motion::Unsupported
            }
            Err(text) => {
                self.problem(id, text);
                Motion::Unsupported
            }
        }
    }

    /// The interpolation an `AnyKinEqInterPolDriver` or `AnyFunInterpol` describes.
    pub(crate) fn interpolation_of(
        &mut self,
        id: ObjectId,
    ) -> Result<super::interp::Interpolation, String> {
        use super::interp::{Interpolation, Scheme};
        let name = self.model.absolute_name(id);
        let scheme = match self
            .identifiers(id, "Type")
            .and_then(|names| names.first().cloned())
            .as_deref()
        {
            // Choice (U): the default scheme; the lesson says older versions interpolated
            // piecewise linearly, Bspline is what the current tutorials set.
            None | Some("Bspline") => {
                // Choice (I): order 4 (cubic) when not given, the order the tutorials use.
                let order = self.number_or(id, "BsplineOrder", 4.0);
                if order < 2.0 || order.fract() != 0.0 {
                    return Err(format!(
                        "{name}.BsplineOrder : must be a whole number of at least 2"
                    ));
                }
                Scheme::Bspline(order as usize)
            }
            Some("PiecewiseLinear") => Scheme::PiecewiseLinear,
            Some(other) => {
                return Err(format!(
                    "{name}.Type : {other} is not supported (PiecewiseLinear or Bspline)"
                ));
            }
        };
        // `FileName` (when `T` is not given) names a table of the time and the components.
        let from_file = self
            .member(id, "FileName")
            .filter(|_| self.member(id, "T").is_none())
            .and_then(|member| self.data_files.get(&member));
        let (times, rows) = match from_file {
            Some(file) => {
                let text = file.text.as_deref().ok_or_else(|| {
                    format!("{name}.FileName : cannot open the data file {}", file.path)
                })?;
                table_columns(text).map_err(|e| format!("{name}.FileName : {}: {e}", file.path))?
            }
            None => {
                let times = self
                    .vector(id, "T")
                    .ok_or_else(|| format!("{name}.T : missing or not known at load time"))?;
                let rows = self
                    .rows(id, "Data")
                    .ok_or_else(|| format!("{name}.Data : missing or not known at load time"))?;
                (times, rows)
            }
        };
        Interpolation::new(scheme, times, rows).map_err(|e| format!("{name} : {e}"))
    }

    /// The prescribed motion of a driver with `count` components.
    fn motion(&mut self, id: ObjectId, class: &str, count: usize) -> Motion {
        let name = self.model.absolute_name(id);
        let (pos, vel, acc) = match class {
            "AnyKinDriver" | "AnyKinMotion" | "AnyKinDriverMarker" => {
                ("DriverPos0", "DriverVel0", "DriverAcc0")
            }
            "AnyKinEqSimpleDriver" => ("DriverPos", "DriverVel", "DriverAcc"),
            "AnyKinEqPolynomialDriver" => return self.poly_coef(id, &name, count),
            "AnyKinEqFourierDriver" => return self.fourier(id, &name, count),
            "AnyKinEqInterPolDriver" => return self.interpolation(id, &name, count),
            _ => {
                self.problem(id, format!("{name} : {class} is not supported yet"));
                return Motion::Unsupported;
            }
        };
        // The functions it holds, except its weight functions (`WeightFun = {&Weak};`).
        let weight_functions: Vec<ObjectId> = self
            .pointed_values(id, "WeightFun")
            .into_iter()
            .flatten()
            .flatten()
            .collect();
        let mut functions: Vec<ObjectId> = self
            .inputs(id, "AnyFunction")
            .into_iter()
            .filter(|f| !weight_functions.contains(f))
            .collect();
        // `DriverFunctions = {&Fun};`: the functions by pointer.
        if functions.is_empty()
            && let Some(pointed) = self.pointed_values(id, "DriverFunctions")
        {
            functions.extend(pointed.into_iter().flatten());
        }
        let listed =
            |this: &Self| this.member(id, "DriverFunctions").is_none() || functions.len() == 1;
        if let [function] = functions.as_slice()
            && self.class(*function) == "AnyFunPolynomial"
            && listed(self)
        {
            // A driver function replaces DriverPos0 and DriverVel0: the angle is
            // Σ PolyCoef[row][i] tⁱ (lesson 5 of Getting started, T).
            return self.poly_coef(*function, &name, count);
        }
        if let [function] = functions.as_slice()
            && self.class(*function) == "AnyFunInterpol"
            && listed(self)
        {
            return self.interpolation(*function, &name, count);
        }
        if let [function] = functions.as_slice()
            && self.class(*function) == "AnyFunConst"
            && listed(self)
        {
            // A constant position (AMMR's centre-of-mass driver: `AnyFunConst Position =
            // {Value = Main.Model.CenterOfMassXZ;};`), at rest.
            let function = *function;
            return match self.vector(function, "Value") {
                Some(value) if value.len() == count => Motion::Polynomial {
                    pos: value,
                    vel: vec![0.0; count],
                    acc: vec![0.0; count],
                },
                Some(value) => {
                    let own = self.model.absolute_name(function);
                    self.problem(
                        function,
                        format!(
                            "{own}.Value : {} values for a measure of {count} components",
                            value.len()
                        ),
                    );
                    Motion::Unsupported
                }
                None => {
                    let own = self.model.absolute_name(function);
                    self.problem(
                        function,
                        format!("{own}.Value : missing or not known at load time"),
                    );
                    Motion::Unsupported
                }
            };
        }
        if !functions.is_empty() || self.member(id, "DriverFunctions").is_some() {
            self.problem(
                id,
                format!(
                    "{name} : driver functions other than AnyFunPolynomial, AnyFunInterpol and AnyFunConst are not supported yet"
                ),
            );
            return Motion::Unsupported;
        }
        let read = |this: &mut Self, member: &str| -> Vec<f64> {
            match this.vector(id, member) {
                None => vec![0.0; count],
                Some(v) if v.len() == count => v,
                Some(v) => {
                    this.problem(
                        id,
                        format!(
                            "{name}.{member} : {} values for a measure of {count} components",
                            v.len()
                        ),
                    );
                    vec![0.0; count]
                }
            }
        };
        Motion::Polynomial {
            pos: read(self, pos),
            vel: read(self, vel),
            acc: read(self, acc),
        }
    }

    fn reaction_force(&mut self, id: ObjectId) {
        let Some(measure) = self.measures(id) else {
            return;
        };
        let count = measure.dimension();
        // `Type = NonNegative;` (AMMR's scapula on the thorax): a reaction that can only push.
        let one_sided_type = self.identifiers(id, "Type").filter(|names| {
            names
                .iter()
                .any(|n| n == "NonNegative" || n == "NonPositive")
        });
        let (active, one_sided) = match one_sided_type {
            Some(names) => {
                let parse = |name: &str| match name {
                    "On" => Some((true, None)),
                    "Off" => Some((false, None)),
                    "NonNegative" => Some((true, Some(1.0))),
                    "NonPositive" => Some((true, Some(-1.0))),
                    _ => None,
                };
                let allowed = "On, Off, NonNegative or NonPositive";
                let Some(types) = self.per_component(id, "Type", &names, count, allowed, parse)
                else {
                    return;
                };
                types.into_iter().unzip()
            }
            None => (
                self.reaction_types(id, "Type", count, true),
                vec![None; count],
            ),
        };
        self.system.reaction_forces.push(ReactionForce {
            object: id,
            name: self.model.absolute_name(id),
            measure,
            active,
            one_sided,
        });
    }

    fn force3d(&mut self, id: ObjectId) {
        let name = self.model.absolute_name(id);
        let frames = self.inputs(id, "AnyRefFrame");
        let [frame] = frames.as_slice() else {
            self.problem(id, format!("{name} : expected one reference frame"));
            return;
        };
        let Some(frame) = self.frame_of(*frame) else {
            return;
        };
        let load = if self.is(id, "AnyForce3D") {
            Load::Force {
                frame,
                global: self.quantity(id, "F", 3),
                local: self.quantity(id, "Flocal", 3),
            }
        } else {
            Load::Moment {
                frame,
                global: self.quantity(id, "M", 3),
                local: self.quantity(id, "Mlocal", 3),
            }
        };
        self.system.forces.push(Force {
            object: id,
            name,
            load,
        });
    }

    /// `AnyForceSurfaceContact`: the master and the slave STL surface, and the module.
    fn surface_contact(&mut self, id: ObjectId) {
        let name = self.model.absolute_name(id);
        let surfaces = self.inputs(id, "AnySurface");
        let [master, slave] = surfaces[..] else {
            self.load_problem(
                id,
                format!(
                    "{name} : a contact needs two surfaces (master, then slave), {} given",
                    surfaces.len()
                ),
            );
            return;
        };
        let module = self.number_or(id, "PressureModule", f64::NAN);
        if module.is_nan() || module <= 0.0 {
            self.load_problem(
                id,
                format!("{name}.PressureModule : must be a positive number known at load time"),
            );
            return;
        }
        let (Some(master), Some(slave)) = (self.stl_surface(master), self.stl_surface(slave))
        else {
            return;
        };
        self.system.forces.push(Force {
            object: id,
            name,
            load: Load::Contact(Box::new(super::contact::Contact::new(
                master, slave, module,
            ))),
        });
    }

    /// An `AnySurfSTL` with its mesh read and scaled, on the frame that holds it.
    fn stl_surface(&mut self, id: ObjectId) -> Option<super::contact::ContactSurface> {
        let name = self.model.absolute_name(id);
        let class = self.class(id);
        if class != "AnySurfSTL" {
            self.load_problem(
                id,
                format!("{name} : contact over {class} is not supported yet (only AnySurfSTL)"),
            );
            return None;
        }
        let transformed = self
            .model
            .object(id)
            .children
            .iter()
            .any(|&child| self.is(child, "AnyFunTransform3D"));
        if transformed {
            self.load_problem(
                id,
                format!("{name} : a surface moved by an AnyFunTransform3D is not supported yet"),
            );
            return None;
        }
        let file = self
            .member(id, "FileName")
            .and_then(|member| self.data_files.get(&member));
        let Some(file) = file else {
            self.load_problem(
                id,
                format!("{name}.FileName : missing or not known at load time"),
            );
            return None;
        };
        let Some(bytes) = file.bytes.clone() else {
            self.load_problem(
                id,
                format!("{name}.FileName : cannot open the STL file {}", file.path),
            );
            return None;
        };
        let path = file.path.clone();
        if path.to_ascii_lowercase().contains(".anysurf") {
            self.load_problem(
                id,
                format!("{name}.FileName : {path}: AnySurf files are not supported yet, only STL"),
            );
            return None;
        }
        let mut mesh = match anyscript_formats::stl::Mesh::parse(&bytes) {
            Ok(mesh) => mesh,
            Err(e) => {
                self.load_problem(id, format!("{name}.FileName : {path}: {e}"));
                return None;
            }
        };
        let scale = self.vec3_or(id, "ScaleXYZ", Vector3::repeat(1.0));
        if scale.iter().any(|s| *s == 0.0 || !s.is_finite()) {
            self.load_problem(
                id,
                format!("{name}.ScaleXYZ : must be three non-zero numbers"),
            );
            return None;
        }
        for vertex in &mut mesh.vertices {
            *vertex = vertex.component_mul(&scale);
        }
        // A mirroring scale turns the triangles inside out: keep the normals outward.
        if scale.iter().filter(|s| **s < 0.0).count() % 2 == 1 {
            for triangle in &mut mesh.triangles {
                triangle.swap(1, 2);
            }
        }
        let parent = self.model.object(id).parent?;
        let frame = self.frame_of(parent)?;
        Some(super::contact::ContactSurface {
            name,
            frame,
            mesh: std::sync::Arc::new(mesh),
        })
    }

    /// Collects the load `id` (a force, muscle or ligament) with `collect`. What it cannot
    /// collect makes it a load that cannot be applied, not a problem of the system: the
    /// kinematics does not need it (a load changes no position), the inverse dynamics stops
    /// at it. (A muscle used as a measure is collected again as a measure, where a problem
    /// does count.)
    fn as_load(&mut self, id: ObjectId, collect: fn(&mut Self, ObjectId)) {
        let before = self.system.problems.len();
        collect(self, id);
        for problem in self.system.problems.split_off(before) {
            if !self
                .system
                .unsupported_loads
                .iter()
                .any(|(object, message)| *object == problem.object && *message == problem.message)
            {
                self.load_problem(problem.object, problem.message);
            }
        }
    }

    /// A load that cannot be applied: inverse dynamics stops at it, kinematics runs without
    /// it (it changes no position).
    fn load_problem(&mut self, object: ObjectId, message: String) {
        self.system.unsupported_loads.push((object, message));
    }

    fn generalized_force(&mut self, id: ObjectId) {
        let Some(measure) = self.measures(id) else {
            return;
        };
        let value = self.quantity(id, "F", measure.dimension());
        self.system.forces.push(Force {
            object: id,
            name: self.model.absolute_name(id),
            load: Load::Generalized { measure, value },
        });
    }

    fn muscle(&mut self, id: ObjectId) {
        let name = self.model.absolute_name(id);
        let class = self.class(id);
        let is_muscle = self.is(id, "AnyMuscle");
        let path = match class.as_str() {
            "AnyMuscleViaPoint" => {
                let points = self.inputs(id, "AnyRefFrame");
                let mut frames = Vec::new();
                for point in points {
                    match self.frame_of(point) {
                        Some(frame) => frames.push(frame),
                        None => return,
                    }
                }
                if frames.len() < 2 {
                    self.problem(id, format!("{name} : a muscle needs at least two points"));
                    return;
                }
                Path::ViaPoints(frames)
            }
            "AnyMuscleShortestPath" => match self.wrapped_path(id) {
                Some(path) => path,
                None => return,
            },
            "AnyMuscleGeneric" | "AnyRecruitedActuator" => {
                let Some(measure) = self.measures(id) else {
                    return;
                };
                // One force per component of the measure (**I**: AnyBody's residual actuators
                // on three-component measures act per component, each with the strength).
                let mut sign = -1.0;
                let mut bilateral = false;
                if let Some(names) = self.identifiers(id, "Type") {
                    match names.first().map(String::as_str) {
                        Some("NonNegative") => sign = 1.0,
                        Some("NonPositive") => sign = -1.0,
                        Some("Bilateral") => {
                            sign = 1.0;
                            bilateral = true;
                        }
                        _ => {
                            self.problem(
                                id,
                                format!(
                                    "{name}.Type : NonPositive, NonNegative or Bilateral expected"
                                ),
                            );
                        }
                    }
                } else if self.value(id, "ForceDirection") == Some(Value::Number(1.0)) {
                    sign = 1.0;
                }
                Path::Measure {
                    measure,
                    sign,
                    bilateral,
                }
            }
            _ => {
                self.problem(id, format!("{name} : {class} is not supported yet"));
                return;
            }
        };
        let strength = if is_muscle {
            self.muscle_strength(id)
        } else {
            // Evaluated once: as an expression of the state, or as a number at load time.
            match self.timed(id, "Strength") {
                Some(timed) => Some((1.0, StrengthModel::Varying(timed))),
                None => Some((self.number_or(id, "Strength", 0.0), StrengthModel::Constant)),
            }
        };
        let Some((strength, model)) = strength else {
            return;
        };
        let with_tendon = match &model {
            StrengthModel::TwoElement { .. } => Some("AnyMuscleModel2ELin"),
            StrengthModel::ThreeElement { .. } => Some("AnyMuscleModel3E"),
            StrengthModel::Constant | StrengthModel::Varying(_) => None,
        };
        if let Some(class) = with_tendon
            && matches!(path, Path::Measure { .. })
        {
            self.problem(
                id,
                format!("{name} : {class} needs a muscle with a path (a via-point muscle)"),
            );
            return;
        }
        if strength <= 0.0 {
            self.problem(id, format!("{name} : the strength must be positive"));
            return;
        }
        self.system.muscles.push(Muscle {
            object: id,
            name,
            path,
            strength,
            model,
            is_muscle,
        });
    }

    /// The points and wrapping surfaces of a shortest-path muscle, in declaration order.
    fn wrapped_path(&mut self, id: ObjectId) -> Option<Path> {
        self.wrapped_path_with(id, "SPLine.")
    }

    /// [`Self::wrapped_path`] with the string's settings (`StringMesh`,
    /// `InitWrapPosVectors`) under `settings` (`SPLine.` in a muscle, none in an
    /// `AnyKinSPLine`).
    fn wrapped_path_with(&mut self, id: ObjectId, settings: &str) -> Option<Path> {
        let name = self.model.absolute_name(id);
        let mut points = Vec::new();
        let mut placed: Vec<Option<WrapSurface>> = Vec::new();
        let mut all: Vec<WrapSurface> = Vec::new();
        let mut pending: Option<WrapSurface> = None;
        // AnyBody's default mesh of the string is not documented (**I**: 20 points). AMMR
        // gives some strings a list (`{.StringMesh, 3, 3, 3}`); one mesh serves every surface
        // here, so the list's largest is taken (**I**: the finest it asks for).
        let mesh_path = format!("{settings}StringMesh");
        let mesh = match self.value(id, &mesh_path) {
            Some(Value::Array(items)) if !items.is_empty() => items
                .iter()
                .map(Value::as_number)
                .try_fold(0.0_f64, |most, x| x.map(|x| most.max(x)))
                .unwrap_or_else(|| self.number_or(id, &mesh_path, 20.0)),
            _ => self.number_or(id, &mesh_path, 20.0),
        };
        let mesh = (mesh.round() as usize).clamp(4, 400);
        for child in self.model.object(id).children.clone() {
            let object = self.model.object(child);
            let target = match object.kind {
                ObjectKind::Reference => match self.model.follow(child, self.catalog) {
                    Some(target) => target,
                    None => continue,
                },
                _ => continue,
            };
            if self.is(target, "AnySurface") {
                let surface = self.wrap_surface(id, target, mesh)?;
                all.push(surface.clone());
                // A surface listed between two points belongs to that segment first; one
                // listed before the first point or after the last serves every segment.
                if points.is_empty() || pending.is_some() {
                    continue;
                }
                pending = Some(surface);
            } else if self.is(target, "AnyRefFrame") {
                let frame = self.frame_of(target)?;
                if !points.is_empty() {
                    placed.push(pending.take());
                }
                points.push(frame);
            }
        }
        // `StringSurfaceMap`: one row per segment of the string (between two consecutive
        // points), one On/Off column per surface in the order declared; the surfaces may then
        // be listed after all the points (AMMR's psoas).
        let map_path = format!("{settings}StringSurfaceMap");
        let surface_map = match self.value(id, &map_path) {
            None => None,
            Some(_) => {
                let segments = points.len().saturating_sub(1);
                match self.rows(id, &map_path) {
                    Some(rows)
                        if points.len() >= 2
                            && rows.len() == segments
                            && rows.iter().all(|row| row.len() == all.len()) =>
                    {
                        Some(
                            rows.iter()
                                .map(|row| row.iter().map(|on| *on != 0.0).collect::<Vec<_>>())
                                .collect::<Vec<_>>(),
                        )
                    }
                    _ => {
                        self.problem(
                            id,
                            format!(
                                "{name}.{map_path} : expected {segments} rows (one per segment between two points) of {} On/Off values (one per surface)",
                                all.len()
                            ),
                        );
                        return None;
                    }
                }
            }
        };
        if points.len() < 2 {
            self.problem(id, format!("{name} : a muscle needs at least two points"));
            return None;
        }
        // The initial wrapping points, one row each.
        if let Some(rows) = self.rows(id, &format!("{settings}InitWrapPosVectors"))
            && !rows.is_empty()
            && rows.iter().all(|row| row.len() == 3)
        {
            let mean = rows.iter().fold(Vector3::zeros(), |sum, row| {
                sum + Vector3::new(row[0], row[1], row[2])
            }) / rows.len() as f64;
            for cylinder in all.iter_mut().chain(placed.iter_mut().flatten()) {
                cylinder.hint = Some(mean);
            }
        }
        // Each segment: the surfaces its row of the map switches on; without a map, the
        // cylinder listed there first, then the muscle's others. Each candidate keeps its own
        // side.
        if let Some(map) = surface_map {
            let mut surfaces = Vec::with_capacity(map.len());
            for row in map {
                let mut candidates: Vec<WrapSurface> = all
                    .iter()
                    .zip(&row)
                    .filter(|(_, on)| **on)
                    .map(|(surface, _)| surface.clone())
                    .collect();
                for candidate in &mut candidates {
                    candidate.slot = self.system.wrap_slots;
                    self.system.wrap_slots += 1;
                }
                surfaces.push(candidates);
            }
            self.system
                .wrapped_strings
                .push((points.clone(), surfaces.clone()));
            return Some(Path::Wrapped { points, surfaces });
        }
        let mut surfaces = Vec::with_capacity(placed.len());
        for own in placed {
            let mut candidates: Vec<WrapSurface> = own.iter().cloned().collect();
            for cylinder in &all {
                if !candidates
                    .iter()
                    .any(|c| c.short == cylinder.short && c.frame == cylinder.frame)
                {
                    candidates.push(cylinder.clone());
                }
            }
            for candidate in &mut candidates {
                candidate.slot = self.system.wrap_slots;
                self.system.wrap_slots += 1;
            }
            surfaces.push(candidates);
        }
        self.system
            .wrapped_strings
            .push((points.clone(), surfaces.clone()));
        Some(Path::Wrapped { points, surfaces })
    }

    /// The wrapping surface `target` of the string of `owner`, with `mesh` points where the
    /// string lies on it; `None` after reporting what cannot be used.
    fn wrap_surface(
        &mut self,
        owner: ObjectId,
        target: ObjectId,
        mesh: usize,
    ) -> Option<WrapSurface> {
        let name = self.model.absolute_name(owner);
        let surface = self.model.absolute_name(target);
        let class = self.class(target);
        let shape = match class.as_str() {
            "AnySurfCylinder" => {
                let radius = self.number_or(target, "Radius", 0.0);
                if radius <= 0.0 {
                    self.problem(target, format!("{surface}.Radius : must be positive"));
                    return None;
                }
                Shape::Cylinder { radius }
            }
            "AnySurfSphere" => {
                let radius = self.number_or(target, "Radius", 0.0);
                if radius <= 0.0 {
                    self.problem(target, format!("{surface}.Radius : must be positive"));
                    return None;
                }
                Shape::Ellipsoid {
                    radii: Vector3::repeat(radius),
                }
            }
            "AnySurfEllipsoid" => {
                let radii = self.vec3_or(target, "Radius", Vector3::zeros());
                if radii.min() <= 0.0 {
                    self.problem(
                        target,
                        format!("{surface}.Radius : the three semi-axes must be positive"),
                    );
                    return None;
                }
                Shape::Ellipsoid { radii }
            }
            "AnySurfTorus" => {
                let major = self.number_or(target, "MajorRadius", 0.0);
                let minor = self.number_or(target, "MinorRadius", 0.0);
                if major <= 0.0 || minor <= 0.0 {
                    self.problem(
                        target,
                        format!("{surface} : MajorRadius and MinorRadius must be positive"),
                    );
                    return None;
                }
                Shape::Torus { major, minor }
            }
            _ => {
                self.problem(
                    owner,
                    format!("{name} : wrapping over {class} is not supported yet ({surface})"),
                );
                return None;
            }
        };
        let parent = self.model.object(target).parent?;
        let frame = self.frame_of(parent)?;
        Some(WrapSurface {
            short: self.model.object(target).name.to_string(),
            frame,
            offset: self.vec3_or(target, "sRel", Vector3::zeros()),
            rotation: self.mat3_or(target, "ARel"),
            shape,
            mesh,
            slot: 0,
            hint: None,
        })
    }

    /// The frames of a path (`AnyRefFrame` inputs in order), at least two.
    fn points(&mut self, id: ObjectId) -> Option<Vec<usize>> {
        let mut frames = Vec::new();
        for point in self.inputs(id, "AnyRefFrame") {
            frames.push(self.frame_of(point)?);
        }
        if frames.len() < 2 {
            let name = self.model.absolute_name(id);
            self.problem(id, format!("{name} : a path needs at least two points"));
            return None;
        }
        Some(frames)
    }

    fn ligament(&mut self, id: ObjectId) {
        let name = self.model.absolute_name(id);
        let class = self.class(id);
        if class != "AnyLigamentViaPoint" {
            self.problem(id, format!("{name} : {class} is not supported yet"));
            return;
        }
        let Some(points) = self.points(id) else {
            return;
        };
        let models = self.inputs(id, "AnyLigamentModel");
        let [model] = models.as_slice() else {
            self.problem(id, format!("{name} : expected one ligament model"));
            return;
        };
        let model = *model;
        let model_class = self.class(model);
        if model_class != "AnyLigamentModelPol" {
            self.problem(
                id,
                format!("{name} : the ligament model {model_class} is not supported yet"),
            );
            return;
        }
        let model_name = self.model.absolute_name(model);
        let l0 = self
            .assigned(model, "L0")
            .then(|| self.number_or(model, "L0", 0.0));
        let required = |this: &mut Self, member: &str| -> f64 {
            if !this.assigned(model, member) {
                this.problem(model, format!("{model_name}.{member} : missing"));
                return 1.0;
            }
            this.number_or(model, member, 1.0)
        };
        let eps1 = required(self, "eps1");
        let f1 = required(self, "F1");
        if eps1 <= 0.0 {
            self.problem(model, format!("{model_name}.eps1 : must be positive"));
        }
        let law = LigamentLaw {
            object: model,
            name: model_name,
            l0,
            eps1,
            f1,
            a0: self.number_or(model, "a0", 1.0),
            a1: self.number_or(model, "a1", 1.0),
            lin_region: self.number_or(model, "LinRegionOnOff", 1.0) != 0.0,
        };
        self.system.ligaments.push(Ligament {
            object: id,
            name,
            points,
            law,
        });
    }

    /// An `AnyMuscleModel3E`: the defaults are those of the class template (Muscle modeling
    /// lesson 5: `Epsilon0` 0.05, `Gamma0` 0, `Jt` = `Jpe` = 3, `K1` 2, `K2` 8, `PEFactor` 5);
    /// `Fcfast` has none.
    fn three_element(
        &mut self,
        model: ObjectId,
        model_name: String,
        f0: f64,
        lf0: f64,
        lt0: f64,
    ) -> Option<(f64, StrengthModel)> {
        let either = |this: &mut Self, names: [&str; 2], default: f64| match this
            .first_assigned(model, &names)
        {
            Some(member) => this.number_or(model, member, default),
            None => default,
        };
        let gamma0 = either(self, ["Gamma0", "Gammabar"], 0.0);
        let epsilon0 = either(self, ["Epsilon0", "Epsilonbar"], 0.05);
        if !self.assigned(model, "Fcfast") {
            self.problem(model, format!("{model_name}.Fcfast : missing"));
            return None;
        }
        let fc_fast = self.number_or(model, "Fcfast", 0.0);
        let (k1, k2) = (
            self.number_or(model, "K1", 2.0),
            self.number_or(model, "K2", 8.0),
        );
        let law = ThreeElementLaw {
            f0,
            lf0,
            lt0,
            gamma0,
            epsilon0,
            jt: self.number_or(model, "Jt", 3.0),
            jpe: self.number_or(model, "Jpe", 3.0),
            pe_factor: self.number_or(model, "PEFactor", 5.0),
            v_max: lf0 * (k1 + k2 * fc_fast),
        };
        let invalid = if lf0 <= 0.0 || lt0 <= 0.0 {
            Some("Lf0 and Lt0 must be positive")
        } else if epsilon0 <= 0.0 {
            Some("Epsilon0 must be positive")
        } else if law.pe_factor <= 1.0 {
            Some("PEFactor must be greater than 1")
        } else if !(0.0..std::f64::consts::FRAC_PI_2).contains(&gamma0) {
            Some("Gamma0 must lie in [0, pi/2)")
        } else {
            None
        };
        if let Some(text) = invalid {
            self.problem(model, format!("{model_name} : {text}"));
            return None;
        }
        Some((
            f0,
            StrengthModel::ThreeElement {
                object: model,
                name: model_name,
                law,
            },
        ))
    }

    fn muscle_strength(&mut self, id: ObjectId) -> Option<(f64, StrengthModel)> {
        let name = self.model.absolute_name(id);
        let mut models = self.inputs(id, "AnyMuscleModel");
        if models.is_empty()
            && let Some(Value::Pointer(target)) = self.value(id, "MuscleModel")
        {
            models.push(target);
        }
        let [model] = models.as_slice() else {
            self.problem(id, format!("{name} : expected one muscle model"));
            return None;
        };
        let model = *model;
        let class = self.class(model);
        if !matches!(
            class.as_str(),
            "AnyMuscleModel" | "AnyMuscleModel2ELin" | "AnyMuscleModel3E"
        ) {
            self.problem(
                id,
                format!("{name} : the strength model {class} is not supported yet"),
            );
            return None;
        }
        let model_name = self.model.absolute_name(model);
        if !self.assigned(model, "F0") {
            self.problem(model, format!("{model_name}.F0 : missing"));
            return None;
        }
        let f0 = self.number_or(model, "F0", 0.0);
        if class == "AnyMuscleModel" {
            return Some((f0, StrengthModel::Constant));
        }
        // The current names, or the v3 ones (Lfbar, Epsilonbar: semantics §0).
        let read = |this: &mut Self, names: &[&str]| -> Option<f64> {
            match this.first_assigned(model, names) {
                Some(member) => Some(this.number_or(model, member, 0.0)),
                None => {
                    this.problem(model, format!("{model_name}.{} : missing", names[0]));
                    None
                }
            }
        };
        let lf0 = read(self, &["Lf0", "Lfbar"])?;
        let lt0 = read(self, &["Lt0"])?;
        if class == "AnyMuscleModel3E" {
            return self.three_element(model, model_name, f0, lf0, lt0);
        }
        let epsilon0 = read(self, &["Epsilon0", "Epsilonbar"])?;
        let v0 = read(self, &["V0"])?;
        if lf0 <= 0.0 || v0 == 0.0 {
            self.problem(
                model,
                format!("{model_name} : Lf0 must be positive and V0 not zero"),
            );
            return None;
        }
        Some((
            f0,
            StrengthModel::TwoElement {
                object: model,
                name: model_name,
                lf0,
                lt0,
                epsilon0,
                v0,
            },
        ))
    }
}

/// A path expression as written (`..Leg.R1`), for messages.
fn describe_path(expr: &Expr) -> String {
    match &expr.kind {
        ExprKind::Path { dots, segments } => {
            let names: Vec<&str> = segments.iter().map(|s| s.name.as_str()).collect();
            format!("{}{}", ".".repeat(*dots as usize), names.join("."))
        }
        _ => "(not a name)".to_owned(),
    }
}
