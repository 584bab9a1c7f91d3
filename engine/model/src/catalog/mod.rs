//! The class catalog: what AnyBody knows before it reads a model.
//!
//! AnyScript has no declarations for its built-in classes, functions and constants; a resolver
//! and a checker need a table of them. This module holds that table as data:
//! `classes.json` beside this file,
//! embedded with `include_str!` and parsed once on first use ([`catalog`]).
//!
//! For every class the table records its base class (AnyBody's single-inheritance hierarchy,
//! plus `extra_bases` where a class is also usable as another, as muscles are also kinematic
//! measures), a one-line description, whether it is abstract (only a reference type), whether
//! it is a value class (and the value's shape), its members (type, obligatory / optional /
//! output / sub-object, default, deprecated aliases) and the reference members it takes as
//! inputs (`AnyRefFrame &` slots of joints, the points of a muscle, ...).
//!
//! The corpus shows only the members that models happen to assign, so every class says whether
//! its member list is **complete**. [`Catalog::member_list_complete`] is true only when the class
//! and all its bases are: an unknown member of such a class is an error, of any other class a
//! warning that the catalog knows the class only partly.
//!
//! Every class of AnyBody's Reference Manual is in the table (`reference_manual_classes.txt`
//! beside this file is that list, under its MIT licence; a test holds that each one is known).
//! A class known only by that name is marked [`ClassInfo::name_only`]: any member is accepted on
//! it. Classes that no class has as a built-in member are marked [`ClassInfo::never_builtin`].
//! `docs/catalog.md` says how the table is built and what each flag rests on.
//!
//! Old names keep working: deprecated class names ([`Catalog::canonical_class`]) and member
//! names ([`MemberLookup::alias_used`]) resolve to the new ones, and say which old spelling was
//! used so a checker can hint at the new one.
//!
//! Names are case-sensitive, as in AnyScript; [`Catalog::class_case_insensitive`] and
//! [`Catalog::suggest_class`] exist for "did you mean" messages.

use serde::Deserialize;
use std::collections::BTreeMap;

use rustc_hash::FxHashMap as HashMap;
use std::sync::OnceLock;

pub use anyscript_syntax::strsim::{
    closest, levenshtein, levenshtein_within, max_suggestion_distance,
};

/// The catalog data file, embedded at compile time.
pub const CATALOG_JSON: &str = include_str!("classes.json");

/// The process-wide catalog, parsed from [`CATALOG_JSON`] on first use.
///
/// # Panics
///
/// Panics if the embedded data does not parse; the catalog tests make sure it does.
pub fn catalog() -> &'static Catalog {
    static CATALOG: OnceLock<Catalog> = OnceLock::new();
    CATALOG.get_or_init(|| Catalog::from_json(CATALOG_JSON).expect("catalog data is valid"))
}

/// The shape of the value held by a value class such as `AnyVar` or `AnyVec3`.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(try_from = "String")]
pub enum ValueShape {
    /// A float scalar (`AnyVar`).
    Scalar,
    /// A 3-vector (`AnyVec3`, `AnyRGB`).
    Vec3,
    /// A 4-vector (`AnyVec4`).
    Vec4,
    /// A 3x3 matrix (`AnyMat33`).
    Mat33,
    /// A float vector of any length (`AnyVector`).
    Vector,
    /// A float matrix of any size (`AnyMatrix`).
    Matrix,
    /// A float of any dimension (`AnyFloat`), or any value (`AnyValue`).
    Any,
    /// An integer (`AnyInt`, `AnyIntVar`).
    Int,
    /// An integer array (`AnyIntArray`).
    IntArray,
    /// An On/Off switch or an array of them (`AnySwitch`).
    Switch,
    /// A string (`AnyString`, `AnyFileVar`).
    String,
    /// A string array (`AnyStringArray`).
    StringArray,
    /// An object pointer (`AnyObjectPtr`).
    Pointer,
    /// An array of object pointers (`AnyObjectPtrArray`).
    PointerArray,
    /// A value of the named enumeration (`AnyKinEqType` holds a `ConstraintType`).
    Enum(String),
}

impl std::fmt::Display for ValueShape {
    /// Writes the shape as the data file spells it (`scalar`, `enum:ConstraintType`, ...).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let text = match self {
            Self::Scalar => "scalar",
            Self::Vec3 => "vec3",
            Self::Vec4 => "vec4",
            Self::Mat33 => "mat33",
            Self::Vector => "vector",
            Self::Matrix => "matrix",
            Self::Any => "any",
            Self::Int => "int",
            Self::IntArray => "int_array",
            Self::Switch => "switch",
            Self::String => "string",
            Self::StringArray => "string_array",
            Self::Pointer => "pointer",
            Self::PointerArray => "pointer_array",
            Self::Enum(name) => return write!(f, "enum:{name}"),
        };
        f.write_str(text)
    }
}

impl TryFrom<String> for ValueShape {
    type Error = String;

    fn try_from(text: String) -> Result<Self, Self::Error> {
        Ok(match text.as_str() {
            "scalar" => Self::Scalar,
            "vec3" => Self::Vec3,
            "vec4" => Self::Vec4,
            "mat33" => Self::Mat33,
            "vector" => Self::Vector,
            "matrix" => Self::Matrix,
            "any" => Self::Any,
            "int" => Self::Int,
            "int_array" => Self::IntArray,
            "switch" => Self::Switch,
            "string" => Self::String,
            "string_array" => Self::StringArray,
            "pointer" => Self::Pointer,
            "pointer_array" => Self::PointerArray,
            other => match other.strip_prefix("enum:") {
                Some(name) if !name.is_empty() => Self::Enum(name.to_owned()),
                _ => return Err(format!("unknown value shape `{other}`")),
            },
        })
    }
}

/// How a member gets its value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MemberKind {
    /// Must be assigned: AnyBody reports "Obligatory initialization of member : AnyVec3 Jii is
    /// missing." otherwise.
    Obligatory,
    /// May be assigned; otherwise the default applies.
    Optional,
    /// Computed by AnyBody and read-only: assigning it gives "t : Initialization denied.".
    Output,
    /// A built-in child object (an operation of a study, `viewRefFrame`, `SPLine`, a driver's
    /// `Reaction`) whose own members may be assigned, or which may be re-opened with `= {...}`.
    Subobject,
}

impl MemberKind {
    /// The kind as written in the data file.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Obligatory => "obligatory",
            Self::Optional => "optional",
            Self::Output => "output",
            Self::Subobject => "subobject",
        }
    }
}

/// A spelling under which a member is also known.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MemberAlias {
    /// The other spelling, for example `Lfbar` for `Lf0`.
    pub name: String,
    /// Whether the spelling is deprecated (an old name that still works).
    #[serde(default)]
    pub deprecated: bool,
}

/// A built-in member of a class.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MemberInfo {
    /// The member's name.
    pub name: String,
    /// The member's type: a class name (`AnyVec3`, `AnyDrawRefFrame`, ...) or `enum:NAME` for
    /// a value of an enumeration. Use [`MemberInfo::enumeration`] and
    /// [`MemberInfo::class_name`] to tell them apart.
    #[serde(rename = "type")]
    pub ty: String,
    /// Obligatory, optional, output or sub-object.
    pub kind: MemberKind,
    /// The default value as AnyScript text, where known.
    #[serde(default)]
    pub default: Option<String>,
    /// One line on what the member means.
    pub description: String,
    /// Other spellings, such as deprecated old names.
    #[serde(default)]
    pub aliases: Vec<MemberAlias>,
    /// If the member itself is deprecated, a hint at what replaces it.
    #[serde(default)]
    pub deprecated: Option<String>,
    /// For an obligatory member, the members that can stand in for it: an interpolation
    /// driver reads its `Data` from `FileName` when that is given.
    #[serde(default)]
    pub unless: Vec<String>,
    /// Whether the member holds one number, never a vector: a study's times, a segment's
    /// mass, a muscle model's parameters. Other members typed `AnyVar` take a vector in some
    /// models, so only these are checked for one.
    #[serde(default)]
    pub scalar: bool,
}

impl MemberInfo {
    /// The enumeration of an `enum:NAME` member, or `None` for a class-typed member.
    pub fn enumeration(&self) -> Option<&str> {
        self.ty.strip_prefix("enum:")
    }

    /// The class of a class-typed member, or `None` for an `enum:` member.
    pub fn class_name(&self) -> Option<&str> {
        if self.enumeration().is_some() {
            None
        } else {
            Some(&self.ty)
        }
    }
}

/// An input a class takes as reference members: `AnyRefFrame &Name = ...;` inside a joint, the
/// points of a muscle, the measures of a driver. Any member name may be used, and an object of
/// the slot's class declared in the body (an inline `AnyKinLinear` in a driver, an inline
/// `AnyMuscleModel` in a muscle) fills the slot as a reference does. `min` and `max` count both.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceSlot {
    /// A label for the slot (`frames`, `points`, `measures`, ...), not a member name.
    pub name: String,
    /// The class the referenced objects must have (or derive from).
    pub class: String,
    /// The least number of references.
    pub min: u32,
    /// The largest number of references; `None` for no limit.
    pub max: Option<u32>,
    /// What the references mean.
    pub description: String,
}

/// A built-in class.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClassInfo {
    /// The class name, for example `AnySeg`.
    pub name: String,
    /// The parent class, or `None` at the root of the hierarchy.
    pub base: Option<String>,
    /// Further classes this one may be used as (muscles are also `AnyKinMeasure`s).
    #[serde(default)]
    pub extra_bases: Vec<String>,
    /// One line on what the class is.
    pub description: String,
    /// Whether the class is used only as a reference type (`AnyRefFrame &r = ...;`).
    #[serde(default)]
    pub r#abstract: bool,
    /// For a value class (`AnyVar`, `AnyVec3`, ...), the shape of its value.
    #[serde(default)]
    pub value_class: Option<ValueShape>,
    /// Whether declarations may be nested in the class's body.
    pub folder_like: bool,
    /// Whether [`ClassInfo::members`] is the class's full set of own members.
    #[serde(default)]
    pub complete: bool,
    /// Whether the name is the catalog's own label for the type of a built-in sub-object that
    /// AnyBody does not let models declare.
    #[serde(default)]
    pub synthetic: bool,
    /// For an old class name, the current name it stands for.
    #[serde(default)]
    pub deprecated_alias_of: Option<String>,
    /// For a class that AnyBody's Reference Manual no longer lists but public models still
    /// use, what is known of it (the class is kept so that those models stay clean).
    #[serde(default)]
    pub deprecated: Option<String>,
    /// Whether the catalog knows the class only by its name (from AnyBody's list of classes):
    /// its members are not known, so any member is accepted without a diagnostic, while
    /// completion and hover still offer the class.
    #[serde(default)]
    pub name_only: bool,
    /// Whether no class of AnyBody has a built-in member of this class or of a class derived
    /// from it: segments, nodes, joints, muscles and the other objects a model declares are
    /// never built in. A reference of such a class whose target is not declared cannot be
    /// reaching a built-in member, so the name is unresolved for certain.
    #[serde(default)]
    pub never_builtin: bool,
    /// For a class marked [`ClassInfo::complete`], how its member list is known to be complete
    /// (the sources it was established from).
    #[serde(default)]
    pub evidence: Option<String>,
    /// The class's own members (inherited ones are declared on the bases).
    #[serde(default)]
    pub members: Vec<MemberInfo>,
    /// The reference members the class takes as inputs.
    #[serde(default)]
    pub reference_slots: Vec<ReferenceSlot>,
}

/// A built-in function such as `RotMat` or `iffun`.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FunctionInfo {
    /// The function's name.
    pub name: String,
    /// The least number of arguments.
    pub min_args: u32,
    /// The largest number of arguments; `None` for a variadic function.
    pub max_args: Option<u32>,
    /// A call signature for hovers, such as `RotMat(angle, axis)`.
    pub signature: String,
    /// One line on what the function computes.
    pub description: String,
    /// Whether the function can be evaluated at load time when its arguments are constants
    /// (`transf3D` cannot: it needs the positions of a running study).
    pub load_time: bool,
}

impl FunctionInfo {
    /// Whether `count` arguments are allowed.
    pub fn accepts(&self, count: u32) -> bool {
        count >= self.min_args && self.max_args.is_none_or(|max| count <= max)
    }
}

/// A built-in constant: `On`, `pi`, `x`, or an enumeration value such as `RotAxesAngles`.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstantInfo {
    /// The constant's name.
    pub name: String,
    /// Its value as AnyScript text, where known (`On` is `1`, `x` is `0`).
    #[serde(default)]
    pub value: Option<String>,
    /// The first enumeration that lists it, if any (`On` is in `OnOff` and `ReactionType`).
    #[serde(default)]
    pub enumeration: Option<String>,
    /// One line on what the constant means.
    pub description: String,
}

/// The result of [`Catalog::member`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MemberLookup<'a> {
    /// The class that declares the member: the class asked about or one of its bases.
    pub declared_in: &'a ClassInfo,
    /// The member.
    pub member: &'a MemberInfo,
    /// If the name asked for was an alias, that alias.
    pub alias_used: Option<&'a MemberAlias>,
}

impl MemberLookup<'_> {
    /// Whether the name asked for is a deprecated spelling (an old alias, or a deprecated member).
    pub fn is_deprecated(&self) -> bool {
        self.alias_used.is_some_and(|alias| alias.deprecated) || self.member.deprecated.is_some()
    }
}

/// Why the catalog data could not be loaded.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CatalogError(pub String);

impl std::fmt::Display for CatalogError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "invalid catalog data: {}", self.0)
    }
}

impl std::error::Error for CatalogError {}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CatalogData {
    classes: Vec<ClassInfo>,
    enumerations: BTreeMap<String, Vec<String>>,
    functions: Vec<FunctionInfo>,
    constants: Vec<ConstantInfo>,
}

/// The classes, functions, constants and enumerations AnyBody provides.
#[derive(Debug)]
pub struct Catalog {
    classes: Vec<ClassInfo>,
    class_index: HashMap<String, usize>,
    lowercase_index: HashMap<String, usize>,
    enumerations: BTreeMap<String, Vec<String>>,
    functions: Vec<FunctionInfo>,
    function_index: HashMap<String, usize>,
    constants: Vec<ConstantInfo>,
    constant_index: HashMap<String, usize>,
    /// Per class, the indices of the class (after a deprecated alias) and all its bases: asked
    /// of every object of a model on each check, so made once.
    ancestor_sets: Vec<Vec<usize>>,
    /// The names of the members that have a default on some class: the evaluator asks for a
    /// default on every read of an unset member, and most have none.
    defaulted_members: std::collections::HashSet<String>,
}

impl Catalog {
    /// Parses catalog data in the format of `classes.json`. Only the syntax and the uniqueness
    /// of names are checked here; the catalog tests check the rest (bases exist, no cycles,
    /// member types are known).
    pub fn from_json(text: &str) -> Result<Catalog, CatalogError> {
        let data: CatalogData =
            serde_json::from_str(text).map_err(|error| CatalogError(error.to_string()))?;
        let mut class_index = HashMap::default();
        let mut lowercase_index = HashMap::default();
        for (i, class) in data.classes.iter().enumerate() {
            if class_index.insert(class.name.clone(), i).is_some() {
                return Err(CatalogError(format!(
                    "class `{}` is listed twice",
                    class.name
                )));
            }
            lowercase_index
                .entry(class.name.to_lowercase())
                .or_insert(i);
        }
        let function_index = unique_index(&data.functions, |f| &f.name, "function")?;
        let constant_index = unique_index(&data.constants, |c| &c.name, "constant")?;
        let mut catalog = Catalog {
            classes: data.classes,
            class_index,
            lowercase_index,
            enumerations: data.enumerations,
            functions: data.functions,
            function_index,
            constants: data.constants,
            constant_index,
            ancestor_sets: Vec::new(),
            defaulted_members: Default::default(),
        };
        catalog.defaulted_members = catalog
            .classes
            .iter()
            .flat_map(|class| &class.members)
            .filter(|member| member.default.is_some())
            .map(|member| member.name.clone())
            .collect();
        catalog.ancestor_sets = catalog
            .classes
            .iter()
            .map(|class| {
                catalog
                    .ancestors(&class.name)
                    .filter_map(|ancestor| catalog.class_index.get(&ancestor.name).copied())
                    .collect()
            })
            .collect();
        Ok(catalog)
    }

    /// The class named exactly `name` (case-sensitive). A deprecated alias is returned as its
    /// own entry; use [`Catalog::canonical_class`] to follow it.
    pub fn class(&self, name: &str) -> Option<&ClassInfo> {
        self.class_index.get(name).map(|&i| &self.classes[i])
    }

    /// The class `name` stands for, following a deprecated alias, with the old name if one was
    /// used: `canonical_class("AnyViaPointMuscle")` is `AnyMuscleViaPoint` and
    /// `Some("AnyViaPointMuscle")`.
    pub fn canonical_class(&self, name: &str) -> Option<(&ClassInfo, Option<&str>)> {
        let class = self.class(name)?;
        match &class.deprecated_alias_of {
            Some(target) => self
                .class(target)
                .map(|new| (new, Some(class.name.as_str()))),
            None => Some((class, None)),
        }
    }

    /// The class whose name equals `name` ignoring case, for "did you mean" on a wrongly cased
    /// name. An exact match is preferred.
    pub fn class_case_insensitive(&self, name: &str) -> Option<&ClassInfo> {
        self.class(name).or_else(|| {
            self.lowercase_index
                .get(&name.to_lowercase())
                .map(|&i| &self.classes[i])
        })
    }

    /// Every class, deprecated aliases and synthetic sub-object types included, in file order.
    pub fn classes(&self) -> impl Iterator<Item = &ClassInfo> {
        self.classes.iter()
    }

    /// Whether `class` is `ancestor` or derives from it through its bases (and extra bases).
    /// Deprecated aliases are followed on both sides; unknown names are never subclasses.
    pub fn is_subclass_of(&self, class: &str, ancestor: &str) -> bool {
        let (Some((target, _)), Some(&start)) =
            (self.canonical_class(ancestor), self.class_index.get(class))
        else {
            return false;
        };
        let target = self.class_index.get(&target.name).copied();
        target.is_some_and(|target| self.ancestor_sets[start].contains(&target))
    }

    /// The class itself (after following a deprecated alias), then its bases, nearest first
    /// (breadth first over `base` and `extra_bases`, each class once). Empty for an unknown
    /// name.
    pub fn ancestors<'a>(&'a self, class: &str) -> impl Iterator<Item = &'a ClassInfo> + use<'a> {
        let mut order: Vec<&ClassInfo> = Vec::new();
        if let Some((start, _)) = self.canonical_class(class) {
            let mut queue = std::collections::VecDeque::from([start]);
            while let Some(current) = queue.pop_front() {
                if order.iter().any(|seen| seen.name == current.name) {
                    continue;
                }
                order.push(current);
                let parents = current.base.iter().chain(&current.extra_bases);
                queue.extend(parents.filter_map(|name| self.class(name)));
            }
        }
        order.into_iter()
    }

    /// Whether some class gives member `name` a default (a quick test before
    /// [`Catalog::member`]).
    pub fn may_have_default(&self, name: &str) -> bool {
        self.defaulted_members.contains(name)
    }

    /// The member `member` of `class`, declared on the class or a base, also under a
    /// deprecated alias (`Lfbar` finds `Lf0`). Exact names win over aliases.
    pub fn member(&self, class: &str, member: &str) -> Option<MemberLookup<'_>> {
        let chain: Vec<&ClassInfo> = self.ancestors(class).collect();
        for declared_in in &chain {
            if let Some(found) = declared_in.members.iter().find(|m| m.name == member) {
                return Some(MemberLookup {
                    declared_in,
                    member: found,
                    alias_used: None,
                });
            }
        }
        for declared_in in &chain {
            for found in &declared_in.members {
                if let Some(alias) = found.aliases.iter().find(|a| a.name == member) {
                    return Some(MemberLookup {
                        declared_in,
                        member: found,
                        alias_used: Some(alias),
                    });
                }
            }
        }
        None
    }

    /// Resolves a dotted member path such as `InverseDynamics.Criterion.Type` on `class`,
    /// walking through the classes of class-typed members (sub-objects such as `Criterion`).
    /// Returns one lookup per segment, or `Err(i)` with the index of the first segment that
    /// does not resolve (after an `enum:` member nothing does).
    pub fn member_path(&self, class: &str, path: &str) -> Result<Vec<MemberLookup<'_>>, usize> {
        let mut found: Vec<MemberLookup<'_>> = Vec::new();
        for (i, segment) in path.split('.').enumerate() {
            let owner = match found.last() {
                None => class,
                Some(previous) => previous.member.class_name().ok_or(i)?,
            };
            found.push(self.member(owner, segment).ok_or(i)?);
        }
        Ok(found)
    }

    /// Every member of `class`, own first, then inherited ones nearest base first; a member
    /// that a nearer class redeclares is listed once, from the nearer class.
    pub fn members(&self, class: &str) -> Vec<(&ClassInfo, &MemberInfo)> {
        let mut all: Vec<(&ClassInfo, &MemberInfo)> = Vec::new();
        for declared_in in self.ancestors(class) {
            for member in &declared_in.members {
                if !all.iter().any(|(_, seen)| seen.name == member.name) {
                    all.push((declared_in, member));
                }
            }
        }
        all
    }

    /// The reference slots of `class`: its own and its bases', nearest first, each label once,
    /// except that a class with slots of its own takes no measures from a base (a joint connects
    /// frames, though its base `AnyKinMeasureOrg` is made of measures).
    pub fn reference_slots(&self, class: &str) -> Vec<(&ClassInfo, &ReferenceSlot)> {
        let mut slots: Vec<(&ClassInfo, &ReferenceSlot)> = Vec::new();
        for declared_in in self.ancestors(class) {
            let nearer_has_slots = !slots.is_empty();
            for slot in &declared_in.reference_slots {
                if nearer_has_slots && slot.class == "AnyKinMeasure" {
                    continue;
                }
                if slots.iter().any(|(_, seen)| seen.name == slot.name) {
                    continue;
                }
                slots.push((declared_in, slot));
            }
        }
        slots
    }

    /// Whether the catalog knows every member of `class`: true only if the class and all its
    /// bases are marked complete. False for an unknown class.
    pub fn member_list_complete(&self, class: &str) -> bool {
        let mut any = false;
        for c in self.ancestors(class) {
            if !c.complete {
                return false;
            }
            any = true;
        }
        any
    }

    /// Whether the catalog knows `class` only by name (see [`ClassInfo::name_only`]): any
    /// member of it is accepted. False for an unknown class.
    pub fn is_name_only(&self, class: &str) -> bool {
        self.canonical_class(class)
            .is_some_and(|(info, _)| info.name_only)
    }

    /// Whether an object of `class` may be a built-in member of some class: false only when
    /// the class is marked [`ClassInfo::never_builtin`]. True for an unknown class, since
    /// nothing is known of it.
    pub fn can_be_builtin_member(&self, class: &str) -> bool {
        !self
            .canonical_class(class)
            .is_some_and(|(info, _)| info.never_builtin)
    }

    /// The built-in function `name`.
    pub fn function(&self, name: &str) -> Option<&FunctionInfo> {
        self.function_index.get(name).map(|&i| &self.functions[i])
    }

    /// Every built-in function, in file order.
    pub fn functions(&self) -> impl Iterator<Item = &FunctionInfo> {
        self.functions.iter()
    }

    /// The built-in constant `name` (enumeration values included).
    pub fn constant(&self, name: &str) -> Option<&ConstantInfo> {
        self.constant_index.get(name).map(|&i| &self.constants[i])
    }

    /// Every built-in constant, in file order.
    pub fn constants(&self) -> impl Iterator<Item = &ConstantInfo> {
        self.constants.iter()
    }

    /// The values of the enumeration `name`, such as `RotationType`.
    pub fn enumeration(&self, name: &str) -> Option<&[String]> {
        self.enumerations.get(name).map(Vec::as_slice)
    }

    /// Every enumeration with its values, by name.
    pub fn enumerations(&self) -> impl Iterator<Item = (&str, &[String])> {
        self.enumerations
            .iter()
            .map(|(name, values)| (name.as_str(), values.as_slice()))
    }

    /// A declarable class whose name is close to `name` (by case, then by edit distance), for
    /// "did you mean" messages. Deprecated aliases suggest their current name; synthetic
    /// sub-object types are never suggested. `None` if `name` is itself a class or nothing is
    /// close.
    pub fn suggest_class(&self, name: &str) -> Option<&str> {
        if self.class(name).is_some() {
            return None;
        }
        let candidates = self
            .classes
            .iter()
            .filter(|c| !c.synthetic)
            .map(|c| c.name.as_str());
        let found = closest(name, candidates)?;
        let (class, _) = self.canonical_class(found)?;
        Some(class.name.as_str())
    }

    /// A member of `class` (own or inherited) whose name is close to `member`, for "did you
    /// mean" messages. `None` if `member` resolves or nothing is close.
    pub fn suggest_member(&self, class: &str, member: &str) -> Option<&str> {
        if self.member(class, member).is_some() {
            return None;
        }
        let members = self.members(class);
        closest(member, members.iter().map(|(_, m)| m.name.as_str()))
    }

    /// A few lines describing `class` for hovers and reviews: the base chain, the description,
    /// the reference inputs and every member with its kind, type and default. `None` for an
    /// unknown class.
    pub fn describe_class(&self, class: &str) -> Option<String> {
        use std::fmt::Write as _;
        let (info, old) = self.canonical_class(class)?;
        let chain: Vec<&str> = self
            .ancestors(&info.name)
            .map(|c| c.name.as_str())
            .collect();
        let mut out = String::new();
        let _ = writeln!(out, "{}", chain.join(" : "));
        if let Some(old) = old {
            let _ = writeln!(out, "(`{old}` is a deprecated name of `{}`)", info.name);
        }
        let _ = writeln!(out, "{}", info.description);
        let mut flags = Vec::new();
        if info.r#abstract {
            flags.push("abstract".to_owned());
        }
        if let Some(shape) = &info.value_class {
            flags.push(format!("value {shape}"));
        }
        if info.folder_like {
            flags.push("folder".to_owned());
        }
        flags.push(if self.member_list_complete(&info.name) {
            "members complete".to_owned()
        } else if info.name_only {
            "known by name only".to_owned()
        } else {
            "members partly known".to_owned()
        });
        let _ = writeln!(out, "[{}]", flags.join(", "));
        for declared_in in self.ancestors(&info.name) {
            for slot in &declared_in.reference_slots {
                let max = slot.max.map_or("n".to_owned(), |m| m.to_string());
                let _ = writeln!(
                    out,
                    "  &{} {}..{} {}: {}",
                    slot.class, slot.min, max, slot.name, slot.description
                );
            }
        }
        for (declared_in, member) in self.members(&info.name) {
            let _ = write!(
                out,
                "  {} {}: {}",
                member.kind.as_str(),
                member.name,
                member.ty
            );
            if let Some(default) = &member.default {
                let _ = write!(out, " = {default}");
            }
            for alias in &member.aliases {
                let _ = write!(
                    out,
                    " (alias {}{})",
                    alias.name,
                    if alias.deprecated { ", deprecated" } else { "" }
                );
            }
            if declared_in.name != info.name {
                let _ = write!(out, " [from {}]", declared_in.name);
            }
            out.push('\n');
        }
        Some(out)
    }
}

fn unique_index<T>(
    items: &[T],
    name: impl Fn(&T) -> &String,
    what: &str,
) -> Result<HashMap<String, usize>, CatalogError> {
    let mut index = HashMap::default();
    for (i, item) in items.iter().enumerate() {
        if index.insert(name(item).clone(), i).is_some() {
            return Err(CatalogError(format!(
                "{what} `{}` is listed twice",
                name(item)
            )));
        }
    }
    Ok(index)
}

mod operations;
mod summary;

pub use summary::{ClassSummary, MemberSummary, ReferenceSummary};

#[cfg(test)]
mod reference_tests;
#[cfg(test)]
mod tests;
