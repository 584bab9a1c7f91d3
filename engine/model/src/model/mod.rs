//! The model tree: every object of the unit (declarations, references, re-opened folders and the
//! members that assignments give values to), with name resolution as AnyScript scopes it.
//!
//! Built from the unit's syntax tree in two steps. The walk creates an object for each
//! declaration and queues every re-open (`X = {...}`, `a.b = {...}`, `Main.a = {...}`) and every
//! member assignment; the queue is then worked until nothing more resolves, because declaration
//! order does not matter in AnyScript (a folder may be re-opened before the line that declares
//! it). Statements are read in *frames*: a frame is an object as reached by the text, so that
//! `..X` climbs the way the text went (a dotted re-open adds one level per component, a re-open
//! through a reference climbs from the reference), not the object's real parents.
//!
//! The model knows nothing about files: ranges are unit ranges, which [`crate::preprocess::Unit`]
//! maps back. It reports nothing itself; [`crate::check`] turns what it finds into diagnostics.

pub mod ast;
mod patch;

use std::borrow::Cow;
use std::hash::BuildHasher;
use std::sync::Arc;

use rustc_hash::{FxBuildHasher, FxHashMap};
use std::ops::Range;

use tree_sitter::{Node, Tree};

use crate::catalog::{Catalog, MemberKind};
use ast::fields;
pub use ast::{Expr, ExprKind, Segment};

/// Identifies an object of a [`Model`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct ObjectId(pub u32);

/// Identifies a frame (an object as reached by the text) of a [`Model`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct FrameId(pub u32);

/// How an object came to be.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObjectKind {
    /// The file level, above `Main`: where top-level statements of the main file stand.
    Global,
    /// `Main`, the root of the model.
    Root,
    /// Declared with a class: `AnySeg S = {...};`, `AnyVar a = 1;`.
    Declared,
    /// Declared as a reference: `AnyFolder &R = .X;`.
    Reference,
    /// A member of a built-in class that the model assigns or re-opens without declaring it
    /// (`Mass = 2;`, `viewRefFrame = {...};`).
    Member,
    /// Made from a data file the model reads, not written in any file: the header, marker
    /// trajectories and parameters of an `AnyInputC3D` (see [`crate::mocap`]), the times and
    /// data of an `AnyInputFile` (see [`crate::inputfile`]).
    Generated,
}

/// One value given to an object: its declaration's initialiser or an assignment.
#[derive(Debug, Clone)]
pub struct ValueSite {
    /// The value, shared by the models patched from this one: an edit before the statement
    /// moves it as a whole, which `expr_moved` records instead of copying it. Read it through
    /// [`ValueSite::expr`].
    expr: Arc<Expr>,
    /// How far every unit range of `expr` has moved since it was built.
    expr_moved: i32,
    /// The frame it is read in (where its names resolve).
    pub frame: FrameId,
    /// `??=`: used only if no plain `=` assigns the object.
    pub optional: bool,
    /// `#var`: a default that one later assignment may override.
    pub var: bool,
    /// `#var X = #default;`: keep the class default.
    pub class_default: bool,
    /// Unit range of the whole statement.
    pub statement: Range<u32>,
    /// Unit range of the assigned name (the declaration's name or the assignment's left side).
    pub target: Range<u32>,
    /// Whether it is the initialiser of a declaration.
    pub declaration: bool,
}

impl ValueSite {
    /// The value, its unit ranges where they are now: borrowed, or for a value that an edit
    /// before it moved, a moved copy.
    pub fn expr(&self) -> Cow<'_, Expr> {
        if self.expr_moved == 0 {
            return Cow::Borrowed(&self.expr);
        }
        let mut expr = Expr::clone(&self.expr);
        expr.offset(self.expr_moved);
        Cow::Owned(expr)
    }

    /// The value with its unit ranges as they were built, which an edit may since have moved:
    /// for the readers that use no range of it and must not copy it (name resolution, the
    /// mechanics, which evaluates values and places its messages at objects, not expressions).
    pub fn expr_unplaced(&self) -> &Expr {
        &self.expr
    }

    /// The unit range of the whole value, where it is now.
    pub fn expr_range(&self) -> Range<u32> {
        let range = self.expr.range.clone();
        range.start.wrapping_add_signed(self.expr_moved)
            ..range.end.wrapping_add_signed(self.expr_moved)
    }

    /// Replaces the value by `expr`, whose ranges are where they are now.
    pub(crate) fn set_expr(&mut self, expr: Expr) {
        self.expr = Arc::new(expr);
        self.expr_moved = 0;
    }
}

impl PartialEq for ValueSite {
    /// Equal when they give the same value at the same places, however the ranges are kept.
    fn eq(&self, other: &Self) -> bool {
        self.frame == other.frame
            && self.optional == other.optional
            && self.var == other.var
            && self.class_default == other.class_default
            && self.statement == other.statement
            && self.target == other.target
            && self.declaration == other.declaration
            && *self.expr() == *other.expr()
    }
}

/// An object of the model.
#[derive(Debug, Clone, PartialEq)]
pub struct Object {
    /// Its name (`Main` for the root). Shared: a re-analysis copies the model.
    pub name: Arc<str>,
    /// The class as written in the declaration (`AnySeg`), or for a member the member's type
    /// in the catalog; empty when unknown.
    pub class: Arc<str>,
    /// How it came to be.
    pub kind: ObjectKind,
    /// The object it belongs to.
    pub parent: Option<ObjectId>,
    /// Unit range of the declared name (None for members and the root).
    pub name_range: Option<Range<u32>>,
    /// Unit range of the declaring statement.
    pub statement: Option<Range<u32>>,
    /// Whether the declaration has a body (`= {...}`).
    pub has_body: bool,
    /// Declared with `#var`.
    pub var: bool,
    /// Declared without any value (`#var AnyVar X;`): the instance must give it one.
    pub required: bool,
    /// Values given to it, in unit order.
    pub values: Vec<ValueSite>,
    /// Children, in the order they were added.
    pub children: Vec<ObjectId>,
    /// Unit ranges of the left sides of the re-opens of this object.
    pub reopened: Vec<Range<u32>>,
    /// The frame each re-open's left side is read in, parallel to `reopened`.
    pub reopen_frames: Vec<FrameId>,
    /// The frame the declaration stands in (where a reference's target resolves).
    pub frame: Option<FrameId>,
    /// For a [`ObjectKind::Generated`] object: whether its children are all it has (the
    /// markers of a C3D file are exactly its labels). Otherwise AnyBody may give it members
    /// that were not made, and a name not found in it is not an error.
    pub closed: bool,
}

/// A frame: an object as the text reaches it, with the frame it was reached from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Frame {
    /// The object whose members plain names look up.
    pub object: ObjectId,
    /// The frame one `.` climbs to.
    pub parent: Option<FrameId>,
}

/// What a name or path stands for.
#[derive(Debug, Clone, PartialEq)]
pub enum Resolution {
    /// An object of the model (references already followed when `follow` was asked).
    Object(ObjectId),
    /// A member of a built-in class that the model does not set (e.g. `.Seg.Axes0`); `owner`
    /// is the object, `ty` the member's type in the catalog.
    Member {
        /// The object the member belongs to.
        owner: ObjectId,
        /// The member's name.
        name: String,
        /// The member's type.
        ty: String,
    },
    /// A member of an object whose class the catalog does not fully know: it may exist.
    Unverified {
        /// The object whose member it would be.
        owner: ObjectId,
        /// The index of the segment that `owner` neither declares nor has as a known member,
        /// when that is why the path is unverified; `None` when the doubt lies elsewhere (a
        /// reference on the way that does not follow, a member of a built-in member).
        segment: Option<usize>,
    },
    /// A built-in constant, enumeration value or function.
    Global(String),
    /// Nothing: `segment` is the index of the first segment that did not resolve, looked up in
    /// `within` (the object searched), `None` when the dots climbed past the top.
    NotFound {
        /// Index of the segment that failed.
        segment: usize,
        /// Where it was looked up.
        within: Option<ObjectId>,
    },
}

/// A statement the walk could not place.
#[derive(Debug, Clone, PartialEq)]
pub enum Finding {
    /// A name declared twice in one object: the two declarations' name ranges.
    Duplicate {
        /// The object declared twice.
        first: ObjectId,
        /// Unit range of the second declaration's name.
        second: Range<u32>,
    },
    /// A re-open or assignment whose target does not resolve: the target's unit range and
    /// what failed.
    UnresolvedTarget {
        /// Unit range of the left-hand side.
        range: Range<u32>,
        /// The name that did not resolve.
        name: String,
        /// Unit range of that name.
        name_range: Range<u32>,
        /// The object it was looked for in.
        within: Option<ObjectId>,
    },
    /// A macro statement left in the unit: the macro is not defined.
    UnknownMacro {
        /// Unit range of the statement.
        range: Range<u32>,
        /// The name used.
        name: String,
    },
    /// `Name = {...};` re-opens a name nothing declares: a new folder is made.
    ImplicitFolder {
        /// Unit range of the name.
        range: Range<u32>,
        /// The name.
        name: String,
    },
    /// A class-inserter placeholder as a name or class.
    Placeholder {
        /// Unit range.
        range: Range<u32>,
        /// The placeholder's text.
        text: String,
    },
}

/// The model tree of one unit.
#[derive(Debug, Default, Clone)]
pub struct Model {
    /// Shared with the models patched from this one: a re-analysis copies only the objects
    /// whose ranges an edit moves.
    objects: Vec<Arc<Object>>,
    /// Shared like the objects: an edit of a value changes no frame.
    frames: Arc<Vec<Frame>>,
    /// Children by (parent, hash of the name): a lookup hashes the name it is given instead of
    /// allocating a key; the name is checked, and a rare collision falls back to a scan. Shared
    /// like the frames.
    children: Arc<FxHashMap<(ObjectId, u64), ObjectId>>,
    global: Option<ObjectId>,
    root: Option<ObjectId>,
    /// Statements the walk could not place, for the checks.
    pub findings: Vec<Finding>,
}

/// The most references one resolution may follow, counting those its intermediate segments
/// follow in turn. A reference met again while it is being followed ends the walk (a cycle);
/// this bounds the rest: paths of many segments that are references, each leading to more,
/// branch at each level. A resolution in AMMR follows a handful.
const MAX_REFERENCE_STEPS: usize = 1_024;

/// One resolution's walk through references: what it may still spend, the references being
/// followed (outermost first), and the cycle it met, if any.
///
/// The references of a path's segments are followed by resolving their own paths, so the walk
/// recurses: references that name each other through a member (`&A = Main.B.x;`,
/// `&B = Main.A.y;`) recursed without end, past any thread's stack, until the walk kept the
/// references it is inside.
struct ReferenceWalk {
    steps: usize,
    following: Vec<ObjectId>,
    cycle: Option<Vec<ObjectId>>,
}

impl ReferenceWalk {
    fn new() -> ReferenceWalk {
        ReferenceWalk {
            steps: MAX_REFERENCE_STEPS,
            following: Vec::new(),
            cycle: None,
        }
    }
}

/// The member every object has: the time of the running study.
const TIME_MEMBER: &str = "t";

impl Model {
    /// Builds the model of the unit whose text is `source` and syntax tree `tree`.
    pub fn build(tree: &Tree, source: &str, catalog: &Catalog) -> Model {
        let mut model = Model::default();
        let global = model.add_object(Object::new("", "AnyFolder", ObjectKind::Global, None));
        let root = model.add_object(Object::new(
            "Main",
            "AnyFolder",
            ObjectKind::Root,
            Some(global),
        ));
        Arc::make_mut(&mut model.children).insert((global, name_hash("Main")), root);
        model.object_mut(global).children.push(root);
        model.global = Some(global);
        model.root = Some(root);
        let global_frame = model.add_frame(global, None);
        let mut builder = Builder {
            model,
            source,
            catalog,
            queue: Vec::new(),
        };
        builder.walk_statements(tree.root_node(), global_frame);
        builder.work_queue();
        builder.model
    }

    /// Every object, indexed by [`ObjectId`].
    pub fn objects(&self) -> &[Arc<Object>] {
        &self.objects
    }

    /// The object with id `id`.
    pub fn object(&self, id: ObjectId) -> &Object {
        &self.objects[id.0 as usize]
    }

    /// The frame with id `id`.
    pub fn frame(&self, id: FrameId) -> Frame {
        self.frames[id.0 as usize]
    }

    /// The frame a path with `dots` leading dots, read in `frame`, starts from: `dots` frames
    /// up; `None` past the outermost.
    pub fn frame_above(&self, frame: FrameId, dots: u32) -> Option<FrameId> {
        let mut frame = frame;
        for _ in 0..dots {
            frame = self.frame(frame).parent?;
        }
        Some(frame)
    }

    /// `Main`.
    pub fn root(&self) -> ObjectId {
        self.root.unwrap_or(ObjectId(0))
    }

    /// The member under `object` reached by a dotted path of child names (`Header.TitleSectionOnOff`),
    /// if the model has it; references are not followed.
    pub fn member_at(&self, object: ObjectId, path: &str) -> Option<ObjectId> {
        path.split('.')
            .try_fold(object, |owner, name| self.child(owner, name))
    }

    /// The child of `object` named `name`, if declared (references not followed).
    pub fn child(&self, object: ObjectId, name: &str) -> Option<ObjectId> {
        // Every child's (parent, hash) has a slot (`add_child`), so a missing slot means no
        // child of that name. Only a slot held by another name (a collision) needs the scan:
        // scanning on every miss made building a folder of n objects quadratic, since each
        // declaration first asks whether its name is taken.
        let &slot = self.children.get(&(object, name_hash(name)))?;
        if *self.objects[slot.0 as usize].name == *name {
            return Some(slot);
        }
        self.objects[object.0 as usize]
            .children
            .iter()
            .copied()
            .find(|&child| *self.objects[child.0 as usize].name == *name)
    }

    /// The absolute name of an object: `Main.ArmModel.Segs.UpperArm`.
    pub fn absolute_name(&self, id: ObjectId) -> String {
        let mut names = Vec::new();
        let mut current = Some(id);
        while let Some(object) = current {
            let entry = self.object(object);
            if entry.kind == ObjectKind::Global {
                break;
            }
            names.push(&*entry.name);
            current = entry.parent;
        }
        names.reverse();
        names.join(".")
    }

    /// The object a reference stands for, following chains of references; the object itself if
    /// it is no reference; `None` if the chain does not resolve or loops.
    pub fn follow(&self, id: ObjectId, catalog: &Catalog) -> Option<ObjectId> {
        self.follow_walk(id, catalog, &mut ReferenceWalk::new())
    }

    /// The references that following reference `id` comes back to `id` through, `id` first:
    /// a chain (`&A = Main.B;`, `&B = Main.A;`) or a path through a member of one of them
    /// (`&A = Main.B.x;`, `&B = Main.A.y;`); `None` if following `id` meets no cycle, or one
    /// that `id` is not on.
    pub fn reference_cycle(&self, id: ObjectId, catalog: &Catalog) -> Option<Vec<ObjectId>> {
        let mut walk = ReferenceWalk::new();
        self.follow_walk(id, catalog, &mut walk);
        walk.cycle.filter(|cycle| cycle.first() == Some(&id))
    }

    /// [`Self::follow`] as a part of `walk`.
    fn follow_walk(
        &self,
        id: ObjectId,
        catalog: &Catalog,
        walk: &mut ReferenceWalk,
    ) -> Option<ObjectId> {
        let outer = walk.following.len();
        let target = self.follow_chain(id, catalog, walk);
        walk.following.truncate(outer);
        target
    }

    fn follow_chain(
        &self,
        id: ObjectId,
        catalog: &Catalog,
        walk: &mut ReferenceWalk,
    ) -> Option<ObjectId> {
        let mut current = id;
        loop {
            let object = self.object(current);
            if object.kind != ObjectKind::Reference {
                return Some(current);
            }
            if let Some(at) = walk.following.iter().position(|&r| r == current) {
                walk.cycle
                    .get_or_insert_with(|| walk.following[at..].to_vec());
                return None;
            }
            walk.steps = walk.steps.checked_sub(1)?;
            walk.following.push(current);
            let site = object.values.first()?;
            // Resolution reads names only, not the ranges that an edit may have moved.
            let ExprKind::Path { dots, segments } = &site.expr_unplaced().kind else {
                return None;
            };
            match self.resolve_walk(site.frame, *dots, segments, catalog, false, walk) {
                Resolution::Object(next) => current = next,
                _ => return None,
            }
        }
    }

    /// Resolves a path read in `frame`, following references.
    pub fn resolve(
        &self,
        frame: FrameId,
        dots: u32,
        segments: &[Segment],
        catalog: &Catalog,
    ) -> Resolution {
        self.resolve_path_inner(frame, dots, segments, catalog, true)
    }

    /// Resolves a path read in `frame`; with `follow_last`, a reference at the end of the path
    /// is followed to its target too.
    pub fn resolve_path_inner(
        &self,
        frame: FrameId,
        dots: u32,
        segments: &[Segment],
        catalog: &Catalog,
        follow_last: bool,
    ) -> Resolution {
        self.resolve_walk(
            frame,
            dots,
            segments,
            catalog,
            follow_last,
            &mut ReferenceWalk::new(),
        )
    }

    /// [`Self::resolve_path_inner`] as a part of `walk`: a reference it cannot follow (a cycle,
    /// or the walk's steps spent) leaves the path unverified.
    fn resolve_walk(
        &self,
        frame: FrameId,
        dots: u32,
        segments: &[Segment],
        catalog: &Catalog,
        follow_last: bool,
        walk: &mut ReferenceWalk,
    ) -> Resolution {
        let Some(first) = segments.first() else {
            return Resolution::NotFound {
                segment: 0,
                within: None,
            };
        };
        let mut current;
        let mut index;
        if dots == 0 && first.name == "Main" {
            current = self.root();
            index = 1;
        } else {
            let Some(frame) = self.frame_above(frame, dots) else {
                return Resolution::NotFound {
                    segment: 0,
                    within: None,
                };
            };
            let scope = self.frame(frame).object;
            if first.name == "Main" {
                return self.resolve_walk(frame, 0, segments, catalog, follow_last, walk);
            }
            match self.lookup(scope, &first.name, catalog) {
                Lookup::Object(found) => {
                    current = found;
                    index = 1;
                }
                Lookup::Member { ty } => {
                    return self.member_tail(scope, &first.name, ty, segments.len() == 1);
                }
                // `AnyScript.Float.MaxVal`: the global object of the language's own constants,
                // found from every scope that does not declare the name.
                Lookup::Unverified | Lookup::None if dots == 0 && first.name == "AnyScript" => {
                    let path: Vec<&str> = segments.iter().map(|s| &*s.name).collect();
                    return Resolution::Global(path.join("."));
                }
                // A built-in function or constant is not a member of a class the catalog knows
                // in part either: `sin(...)` in a study is the function.
                Lookup::Unverified
                    if !(dots == 0
                        && segments.len() == 1
                        && is_global_name(&first.name, catalog)) =>
                {
                    return Resolution::Unverified {
                        owner: scope,
                        segment: Some(0),
                    };
                }
                Lookup::Unverified | Lookup::None => {
                    if dots == 0 && segments.len() == 1 && is_global_name(&first.name, catalog) {
                        return Resolution::Global(first.name.clone());
                    }
                    return Resolution::NotFound {
                        segment: 0,
                        within: Some(scope),
                    };
                }
            }
        }
        while index < segments.len() {
            let name = &segments[index].name;
            if name == "Main" {
                // `Main` is visible everywhere, even after dots or in the middle of a path.
                current = self.root();
                index += 1;
                continue;
            }
            let Some(target) = self.follow_walk(current, catalog, walk) else {
                return Resolution::Unverified {
                    owner: current,
                    segment: None,
                };
            };
            match self.lookup(target, name, catalog) {
                Lookup::Object(found) => current = found,
                Lookup::Member { ty } => {
                    return self.member_tail(target, name, ty, index + 1 == segments.len());
                }
                Lookup::Unverified => {
                    return Resolution::Unverified {
                        owner: target,
                        segment: Some(index),
                    };
                }
                Lookup::None => {
                    return Resolution::NotFound {
                        segment: index,
                        within: Some(target),
                    };
                }
            }
            index += 1;
        }
        if follow_last {
            match self.follow_walk(current, catalog, walk) {
                Some(target) => Resolution::Object(target),
                None => Resolution::Unverified {
                    owner: current,
                    segment: None,
                },
            }
        } else {
            Resolution::Object(current)
        }
    }

    fn member_tail(&self, owner: ObjectId, name: &str, ty: String, last: bool) -> Resolution {
        if last {
            Resolution::Member {
                owner,
                name: name.to_owned(),
                ty,
            }
        } else {
            // A member of a member that the model never sets (`.Seg.Axes0.x`): the catalog does
            // not list members of members, so it cannot be checked.
            Resolution::Unverified {
                owner,
                segment: None,
            }
        }
    }

    /// The class of an object as the catalog knows it, if it does.
    pub fn class_of<'c>(
        &self,
        id: ObjectId,
        catalog: &'c Catalog,
    ) -> Option<&'c crate::catalog::ClassInfo> {
        let class = &self.object(id).class;
        if class.is_empty() {
            return None;
        }
        catalog.canonical_class(class).map(|(info, _)| info)
    }

    fn lookup(&self, object: ObjectId, name: &str, catalog: &Catalog) -> Lookup {
        if let Some(child) = self.child(object, name) {
            return Lookup::Object(child);
        }
        let entry = self.object(object);
        if entry.kind == ObjectKind::Global {
            return Lookup::None;
        }
        let Some(class) = self.class_of(object, catalog) else {
            // An unknown class (a new class, or one the catalog lacks): anything may be there.
            return Lookup::Unverified;
        };
        if let Some(found) = catalog.member(&class.name, name) {
            return Lookup::Member {
                ty: found.member.ty.clone(),
            };
        }
        if name == TIME_MEMBER {
            // The time: AMMR reads `.t` from draw objects inside nodes and from drivers
            // (docs/language.md §1.6: "the time member, mostly written `.t`"), so AnyBody has it on
            // every object, not only on studies.
            return Lookup::Member {
                ty: "AnyVar".to_owned(),
            };
        }
        if entry.kind == ObjectKind::Generated && !entry.closed {
            return Lookup::Unverified;
        }
        if catalog.member_list_complete(&class.name) {
            Lookup::None
        } else {
            Lookup::Unverified
        }
    }

    /// Adds a [`ObjectKind::Generated`] object `name` of class `class` under `parent`, with
    /// `value` (a literal) as its value if it has one. `site` is the unit range of the
    /// statement that made it (the `FileName` of the data file): its value, and anything
    /// reported about it, points there. `closed`: its children will be all it has
    /// ([`Object::closed`]).
    pub fn add_generated(
        &mut self,
        parent: ObjectId,
        name: &str,
        class: &str,
        value: Option<Expr>,
        site: Range<u32>,
        closed: bool,
    ) -> ObjectId {
        let mut object = Object::new(name, class, ObjectKind::Generated, Some(parent));
        object.statement = Some(site.clone());
        object.has_body = value.is_none();
        object.closed = closed;
        let id = self.add_child(parent, object);
        let frame = self.add_frame(id, None);
        let object = self.object_mut(id);
        object.frame = Some(frame);
        if let Some(expr) = value {
            object.values.push(ValueSite {
                expr: Arc::new(expr),
                expr_moved: 0,
                frame,
                optional: false,
                var: false,
                class_default: false,
                statement: site.clone(),
                target: site,
                declaration: true,
            });
        }
        id
    }

    /// Adds a [`ObjectKind::Generated`] object like [`Self::add_generated`], whose `value`
    /// reads names as a statement written in `parent`'s body would: an `AnyInputFile`'s
    /// `T = iffun(AlwaysUseData0, T0, TFile)` reads its sibling members, which the model may
    /// set, so that the choice follows the model's values rather than being made once.
    pub fn add_generated_reading_parent(
        &mut self,
        parent: ObjectId,
        name: &str,
        class: &str,
        value: Expr,
        site: Range<u32>,
    ) -> ObjectId {
        let id = self.add_generated(parent, name, class, None, site.clone(), false);
        let declared_in = self.object(parent).frame;
        let body = self.add_frame(parent, declared_in);
        let object = self.object_mut(id);
        object.has_body = false;
        object.values.push(ValueSite {
            expr: Arc::new(value),
            expr_moved: 0,
            frame: body,
            optional: false,
            var: false,
            class_default: false,
            statement: site.clone(),
            target: site,
            declaration: true,
        });
        id
    }

    /// Makes `id` an object of the data file whose `FileName` statement is `site`, of class
    /// `class`, when the model left it a member of unknown class: an object the model reaches
    /// only through re-opens of what a data file makes (`Seg = { AnyRefNode N = {...}; };` on a
    /// segment of a BVH file) is made while the model is built, before the file is read; the
    /// file then says what it is. Anything else is left as the model has it.
    pub fn adopt_as_generated(&mut self, id: ObjectId, class: &str, site: Range<u32>) {
        let object = self.object(id);
        if object.kind == ObjectKind::Member && object.class.is_empty() {
            let object = self.object_mut(id);
            object.class = Arc::from(class);
            object.kind = ObjectKind::Generated;
            object.statement = Some(site);
        }
    }

    /// Whether any object was made from a data file ([`Self::add_generated`]).
    pub fn has_generated(&self) -> bool {
        self.objects
            .iter()
            .any(|object| object.kind == ObjectKind::Generated)
    }

    fn add_object(&mut self, object: Object) -> ObjectId {
        let id = ObjectId(self.objects.len() as u32);
        self.objects.push(Arc::new(object));
        id
    }

    /// The object with id `id`, to change (copied first if a patched model shares it).
    fn object_mut(&mut self, id: ObjectId) -> &mut Object {
        Arc::make_mut(&mut self.objects[id.0 as usize])
    }

    fn add_frame(&mut self, object: ObjectId, parent: Option<FrameId>) -> FrameId {
        let id = FrameId(self.frames.len() as u32);
        Arc::make_mut(&mut self.frames).push(Frame { object, parent });
        id
    }

    fn add_child(&mut self, parent: ObjectId, mut object: Object) -> ObjectId {
        object.parent = Some(parent);
        let hash = name_hash(&object.name);
        let id = self.add_object(object);
        // The first child of a name keeps the slot; `child` finds a later one by its scan.
        Arc::make_mut(&mut self.children)
            .entry((parent, hash))
            .or_insert(id);
        self.object_mut(parent).children.push(id);
        id
    }
}

fn name_hash(name: &str) -> u64 {
    FxBuildHasher.hash_one(name)
}

/// Whether `name` is a built-in constant, enumeration value or function.
pub fn is_global_name(name: &str, catalog: &Catalog) -> bool {
    catalog.constant(name).is_some()
        || catalog.function(name).is_some()
        || catalog
            .enumerations()
            .any(|(_, values)| values.iter().any(|value| value == name))
}

enum Lookup {
    Object(ObjectId),
    Member { ty: String },
    Unverified,
    None,
}

impl Object {
    fn new(name: &str, class: &str, kind: ObjectKind, parent: Option<ObjectId>) -> Object {
        Object {
            name: Arc::from(name),
            class: Arc::from(class),
            kind,
            parent,
            name_range: None,
            statement: None,
            has_body: false,
            var: false,
            required: false,
            values: Vec::new(),
            children: Vec::new(),
            reopened: Vec::new(),
            reopen_frames: Vec::new(),
            frame: None,
            closed: false,
        }
    }
}

// ---------------------------------------------------------------------------------------------

enum Pending<'t> {
    /// `a.b = { body };`
    Reopen {
        frame: FrameId,
        dots: u32,
        segments: Vec<Segment>,
        lhs: Range<u32>,
        body: Node<'t>,
    },
    /// `a.b = value;`
    Assign {
        frame: FrameId,
        dots: u32,
        segments: Vec<Segment>,
        site: ValueSite,
    },
}

struct Builder<'a, 't> {
    model: Model,
    source: &'a str,
    catalog: &'a Catalog,
    queue: Vec<Pending<'t>>,
}

/// The expression a statement's `value` node gives (not a body or `#default`).
pub fn value_expr(value: Node<'_>, source: &str) -> Expr {
    if value.kind() == "stringify_expression" {
        let text = source
            .get(value.byte_range())
            .unwrap_or("")
            .trim_start_matches('#')
            .to_owned();
        return Expr {
            kind: ExprKind::Str(text),
            range: urange(value),
        };
    }
    ast::convert(value, source)
}

fn urange(node: Node<'_>) -> Range<u32> {
    node.start_byte() as u32..node.end_byte() as u32
}

impl<'t> Builder<'_, 't> {
    fn text(&self, node: Node<'_>) -> &str {
        self.source.get(node.byte_range()).unwrap_or("")
    }

    /// Walks the statements of a body (or of the file) in `frame`.
    fn walk_statements(&mut self, node: Node<'t>, frame: FrameId) {
        let mut cursor = node.walk();
        let children: Vec<Node<'t>> = node.named_children(&mut cursor).collect();
        for child in children {
            match child.kind() {
                "declaration" => self.declaration(child, frame),
                "assignment" => self.assignment(child, frame),
                "var_member" => self.var_member(child, frame),
                "macro_statement" => {
                    let name = child
                        .named_child(0)
                        .map(|first| match first.kind() {
                            "macro_call" => fields::MACRO
                                .child(first)
                                .map(|m| self.text(m).to_owned())
                                .unwrap_or_default(),
                            _ => self.text(first).to_owned(),
                        })
                        .unwrap_or_default();
                    self.model.findings.push(Finding::UnknownMacro {
                        range: urange(child),
                        name,
                    });
                }
                "element_list" => {}
                _ => {}
            }
        }
    }

    fn placeholder_check(&mut self, node: Option<Node<'_>>) {
        if let Some(node) = node.filter(|node| node.kind() == "placeholder") {
            self.model.findings.push(Finding::Placeholder {
                range: urange(node),
                text: self.text(node).to_owned(),
            });
        }
    }

    fn declaration(&mut self, node: Node<'t>, frame: FrameId) {
        let name_node = fields::NAME.child(node);
        let type_node = fields::TYPE.child(node);
        self.placeholder_check(name_node);
        self.placeholder_check(type_node);
        let Some(name_node) = name_node else {
            return;
        };
        let name = ast::name_text(name_node, self.source);
        let class = type_node
            .map(|ty| ast::name_text(ty, self.source))
            .unwrap_or_default();
        let reference = fields::REFERENCE.child(node).is_some();
        let var = fields::MODIFIER.child(node).is_some();
        let optional = fields::OPERATOR
            .child(node)
            .is_some_and(|op| op.kind() == "??=");
        let value = fields::VALUE.child(node);
        let scope = self.model.frame(frame).object;
        let kind = if reference {
            ObjectKind::Reference
        } else {
            ObjectKind::Declared
        };
        let mut object = Object::new(&name, &class, kind, Some(scope));
        object.name_range = Some(urange(name_node));
        object.statement = Some(urange(node));
        object.var = var;
        object.frame = Some(frame);
        object.required = value.is_none();
        if let Some(existing) = self.model.child(scope, &name) {
            let previous = self.model.object(existing);
            // A member the model assigned before this line declares it (forward re-open), or a
            // `#var` default redeclared: the declaration takes the object over.
            if previous.kind == ObjectKind::Member || previous.var || var {
                let previous_values = std::mem::take(&mut self.model.object_mut(existing).values);
                let previous_children =
                    std::mem::take(&mut self.model.object_mut(existing).children);
                let previous_reopened =
                    std::mem::take(&mut self.model.object_mut(existing).reopened);
                let previous_reopen_frames =
                    std::mem::take(&mut self.model.object_mut(existing).reopen_frames);
                object.values = previous_values;
                object.children = previous_children;
                object.reopened = previous_reopened;
                object.reopen_frames = previous_reopen_frames;
                *self.model.object_mut(existing) = Object {
                    parent: Some(scope),
                    ..object
                };
                self.declaration_value(existing, value, node, frame, optional, var);
                return;
            }
            self.model.findings.push(Finding::Duplicate {
                first: existing,
                second: urange(name_node),
            });
            return;
        }
        let id = self.model.add_child(scope, object);
        self.declaration_value(id, value, node, frame, optional, var);
    }

    fn declaration_value(
        &mut self,
        id: ObjectId,
        value: Option<Node<'t>>,
        node: Node<'t>,
        frame: FrameId,
        optional: bool,
        var: bool,
    ) {
        let Some(value) = value else {
            return;
        };
        let target = self
            .model
            .object(id)
            .name_range
            .clone()
            .unwrap_or_else(|| urange(node));
        match value.kind() {
            "body" => {
                self.model.object_mut(id).has_body = true;
                let body_frame = self.model.add_frame(id, Some(frame));
                self.walk_statements(value, body_frame);
            }
            "default_value" => self.model.object_mut(id).values.push(ValueSite {
                expr: Arc::new(Expr {
                    kind: ExprKind::Invalid,
                    range: urange(value),
                }),
                expr_moved: 0,
                frame,
                optional,
                var,
                class_default: true,
                statement: urange(node),
                target,
                declaration: true,
            }),
            _ => {
                let expr = self.value_expr(value);
                self.model.object_mut(id).values.push(ValueSite {
                    expr: Arc::new(expr),
                    expr_moved: 0,
                    frame,
                    optional,
                    var,
                    class_default: false,
                    statement: urange(node),
                    target,
                    declaration: true,
                });
            }
        }
    }

    fn value_expr(&self, value: Node<'_>) -> Expr {
        value_expr(value, self.source)
    }

    fn lhs_path(&self, left: Node<'_>) -> Option<(u32, Vec<Segment>)> {
        match left.kind() {
            "identifier" | "concatenated_identifier" => Some((
                0,
                vec![Segment {
                    name: ast::name_text(left, self.source),
                    range: urange(left),
                }],
            )),
            "path" | "scoped_path" => {
                let (dots, segments) = ast::split_path(self.text(left), left.start_byte() as u32);
                // A path of dots alone (the parser's recovery from `. =`) names nothing; its
                // syntax error is the report.
                (!segments.is_empty()).then_some((dots, segments))
            }
            _ => None,
        }
    }

    fn assignment(&mut self, node: Node<'t>, frame: FrameId) {
        let Some(left) = fields::LEFT.child(node) else {
            return;
        };
        self.placeholder_check(Some(left));
        if left.kind() == "macro_call" {
            let name = fields::MACRO
                .child(left)
                .map(|m| self.text(m).to_owned())
                .unwrap_or_default();
            self.model.findings.push(Finding::UnknownMacro {
                range: urange(left),
                name,
            });
            return;
        }
        let Some((dots, segments)) = self.lhs_path(left) else {
            return;
        };
        let Some(value) = fields::VALUE.child(node) else {
            return;
        };
        let var = fields::MODIFIER.child(node).is_some();
        let optional = fields::OPERATOR
            .child(node)
            .is_some_and(|op| op.kind() == "??=");
        if value.kind() == "body" {
            self.queue.push(Pending::Reopen {
                frame,
                dots,
                segments,
                lhs: urange(left),
                body: value,
            });
            return;
        }
        let (expr, class_default) = if value.kind() == "default_value" {
            (
                Expr {
                    kind: ExprKind::Invalid,
                    range: urange(value),
                },
                true,
            )
        } else {
            (self.value_expr(value), false)
        };
        let site = ValueSite {
            expr: Arc::new(expr),
            expr_moved: 0,
            frame,
            optional,
            var,
            class_default,
            statement: urange(node),
            target: urange(left),
            declaration: false,
        };
        self.queue.push(Pending::Assign {
            frame,
            dots,
            segments,
            site,
        });
    }

    fn var_member(&mut self, node: Node<'t>, frame: FrameId) {
        let Some(left) = fields::LEFT.child(node) else {
            return;
        };
        let Some((dots, segments)) = self.lhs_path(left) else {
            return;
        };
        // `#var X;` exposes a member for the instance to assign: resolve it like a re-open so
        // that the member object exists.
        let _ = self.target(frame, dots, &segments, true);
    }

    /// Resolves the target of a re-open or assignment, creating member objects for members of
    /// built-in classes along the way. Returns the frames of each step (the last is the
    /// target's) or, if a name does not resolve yet, the index of that name and the object.
    fn target(
        &mut self,
        frame: FrameId,
        dots: u32,
        segments: &[Segment],
        create_last: bool,
    ) -> Result<(ObjectId, FrameId), (usize, Option<ObjectId>)> {
        let catalog = self.catalog;
        let mut frame_now = frame;
        let mut start = 0;
        let mut current = if dots == 0 && segments.first().is_some_and(|s| s.name == "Main") {
            start = 1;
            let root = self.model.root();
            frame_now = self.model.add_frame(root, Some(frame_now));
            root
        } else {
            for _ in 0..dots {
                match self.model.frame(frame_now).parent {
                    Some(parent) => frame_now = parent,
                    None => return Err((0, None)),
                }
            }
            self.model.frame(frame_now).object
        };
        for (index, segment) in segments.iter().enumerate().skip(start) {
            let last = index + 1 == segments.len();
            if segment.name == "Main" {
                let root = self.model.root();
                frame_now = self.model.add_frame(root, Some(frame_now));
                current = root;
                continue;
            }
            let owner = match self.model.follow(current, catalog) {
                Some(target) => target,
                None => return Err((index, Some(current))),
            };
            let found = match self.model.lookup(owner, &segment.name, catalog) {
                Lookup::Object(found) => found,
                Lookup::Member { ty } => {
                    if last && !create_last {
                        return Ok((owner, frame_now));
                    }
                    self.member_object(owner, &segment.name, &ty)
                }
                Lookup::Unverified => {
                    if last && !create_last {
                        return Ok((owner, frame_now));
                    }
                    self.member_object(owner, &segment.name, "")
                }
                Lookup::None => return Err((index, Some(owner))),
            };
            if last && !create_last {
                return Ok((owner, frame_now));
            }
            let target = match self.model.follow(found, catalog) {
                Some(target) => target,
                None => return Err((index, Some(owner))),
            };
            frame_now = self.model.add_frame(target, Some(frame_now));
            current = target;
        }
        Ok((current, frame_now))
    }

    fn member_object(&mut self, owner: ObjectId, name: &str, ty: &str) -> ObjectId {
        let object = Object::new(name, ty, ObjectKind::Member, Some(owner));
        self.model.add_child(owner, object)
    }

    /// Works the queue of re-opens and assignments until nothing more resolves; what is left
    /// is reported.
    fn work_queue(&mut self) {
        loop {
            let pending = std::mem::take(&mut self.queue);
            if pending.is_empty() {
                return;
            }
            let count = pending.len();
            let mut retry = Vec::new();
            for item in pending {
                if let Some(item) = self.apply(item) {
                    retry.push(item);
                }
            }
            // New items queued while applying (bodies of re-opens) come after the retries.
            let progress = retry.len() < count || !self.queue.is_empty();
            retry.append(&mut self.queue);
            self.queue = retry;
            if !progress {
                break;
            }
        }
        for item in std::mem::take(&mut self.queue) {
            let (frame, dots, segments, lhs) = match &item {
                Pending::Reopen {
                    frame,
                    dots,
                    segments,
                    lhs,
                    ..
                } => (*frame, *dots, segments.clone(), lhs.clone()),
                Pending::Assign {
                    frame,
                    dots,
                    segments,
                    site,
                } => (*frame, *dots, segments.clone(), site.target.clone()),
            };
            let create_last = matches!(item, Pending::Reopen { .. });
            let scope = self.model.frame(frame).object;
            if let Pending::Reopen { body, .. } = &item
                && dots == 0
                && segments.len() == 1
                && self.model.child(scope, &segments[0].name).is_none()
            {
                // `Name = {...};` where nothing declares Name: AnyBody makes a new folder.
                // Its class is not known: most such folders are built-in sub-objects the catalog
                // lacks (a chart's `Font = {...}`), so its members are checked as a partly known
                // class's are, with warnings rather than errors.
                let mut object = Object::new(
                    &segments[0].name,
                    "AnyBuiltinFolder",
                    ObjectKind::Declared,
                    Some(scope),
                );
                object.name_range = Some(segments[0].range.clone());
                object.statement = Some(lhs.clone());
                object.has_body = true;
                object.frame = Some(frame);
                let id = self.model.add_child(scope, object);
                self.model.findings.push(Finding::ImplicitFolder {
                    range: segments[0].range.clone(),
                    name: segments[0].name.clone(),
                });
                let body_frame = self.model.add_frame(id, Some(frame));
                self.walk_statements(*body, body_frame);
                self.work_queue();
                continue;
            }
            if let Err((index, within)) = self.target(frame, dots, &segments, create_last) {
                let Some(segment) = segments.get(index).or(segments.last()) else {
                    continue;
                };
                // The name is there but is a reference whose target does not resolve: that
                // reference's value is reported, not every use of it.
                if within.is_some_and(|owner| self.model.child(owner, &segment.name).is_some()) {
                    continue;
                }
                self.model.findings.push(Finding::UnresolvedTarget {
                    range: lhs,
                    name: segment.name.clone(),
                    name_range: segment.range.clone(),
                    within,
                });
            }
        }
    }

    /// Applies one queued item; gives it back if its target does not resolve yet.
    fn apply(&mut self, item: Pending<'t>) -> Option<Pending<'t>> {
        match item {
            Pending::Reopen {
                frame,
                dots,
                segments,
                lhs,
                body,
            } => match self.target(frame, dots, &segments, true) {
                Ok((object, body_frame)) => {
                    let entry = self.model.object_mut(object);
                    entry.reopened.push(lhs);
                    entry.reopen_frames.push(frame);
                    self.walk_statements(body, body_frame);
                    None
                }
                Err(_) => Some(Pending::Reopen {
                    frame,
                    dots,
                    segments,
                    lhs,
                    body,
                }),
            },
            Pending::Assign {
                frame,
                dots,
                segments,
                site,
            } => {
                let owner_path = &segments[..segments.len().saturating_sub(1)];
                let last = segments.last()?;
                let owner = if owner_path.is_empty() {
                    let mut frame_now = frame;
                    let mut ok = true;
                    for _ in 0..dots {
                        match self.model.frame(frame_now).parent {
                            Some(parent) => frame_now = parent,
                            None => ok = false,
                        }
                    }
                    if !ok {
                        return Some(Pending::Assign {
                            frame,
                            dots,
                            segments,
                            site,
                        });
                    }
                    self.model.frame(frame_now).object
                } else {
                    match self.target(frame, dots, owner_path, true) {
                        Ok((object, _)) => object,
                        Err(_) => {
                            return Some(Pending::Assign {
                                frame,
                                dots,
                                segments,
                                site,
                            });
                        }
                    }
                };
                let catalog = self.catalog;
                let Some(owner) = self.model.follow(owner, catalog) else {
                    return Some(Pending::Assign {
                        frame,
                        dots,
                        segments,
                        site,
                    });
                };
                let member = match self.model.lookup(owner, &last.name, catalog) {
                    Lookup::Object(found) => found,
                    Lookup::Member { ty } => self.member_object(owner, &last.name, &ty),
                    Lookup::Unverified => self.member_object(owner, &last.name, ""),
                    Lookup::None => {
                        return Some(Pending::Assign {
                            frame,
                            dots,
                            segments,
                            site,
                        });
                    }
                };
                self.model.object_mut(member).values.push(site);
                None
            }
        }
    }
}

/// The member kind of `name` in the class of `object`, if the catalog knows it.
pub fn member_kind(
    model: &Model,
    object: ObjectId,
    name: &str,
    catalog: &Catalog,
) -> Option<MemberKind> {
    let class = model.class_of(object, catalog)?;
    catalog
        .member(&class.name, name)
        .map(|found| found.member.kind)
}

#[cfg(test)]
mod tests;
