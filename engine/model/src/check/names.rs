//! The names in values: every path an expression reads must resolve, and when it does not,
//! the evidence decides between an error and a warning (docs/diagnostics.md, "When an
//! unresolved name is an error").

use std::collections::HashSet;
use std::ops::Range;

use super::Checker;
use crate::catalog::{closest, levenshtein_within};
use crate::model::{ExprKind, ObjectId, ObjectKind, Resolution};
use anyscript_syntax::diagnostics::Severity;

impl<'a> Checker<'a> {
    /// Every name an object of the model has, and every member name of the catalog.
    fn known_names(&self) -> &HashSet<&'a str> {
        self.known_names.get_or_init(|| {
            let mut known_names: HashSet<&str> = self
                .model
                .objects()
                .iter()
                .map(|object| &*object.name)
                .collect();
            for class in self.catalog.classes() {
                for (_, member) in self.catalog.members(&class.name) {
                    known_names.insert(member.name.as_str());
                    known_names.extend(member.aliases.iter().map(|alias| alias.name.as_str()));
                }
            }
            known_names
        })
    }

    /// Names used in the values of one object: every path must resolve.
    pub(super) fn expressions_of(&mut self, id: ObjectId) {
        let mut problems: Vec<Problem> = Vec::new();
        let object = self.model.object(id);
        {
            for site in &object.values {
                let frame = site.frame;
                let root = site.expr();
                root.walk(&mut |expr| {
                    match &expr.kind {
                        ExprKind::Path { dots, segments } => {
                            match self.model.resolve(frame, *dots, segments, self.catalog) {
                                Resolution::NotFound { segment, within } => {
                                    let Some(failed) = segments.get(segment) else {
                                        return;
                                    };
                                    // `deg2rad(30)` for the macro `DEG2RAD`: say which was meant.
                                    if segment == 0
                                        && let Some(owner) = within
                                        && let Some(problem) = self.misspelled_macro(frame, *dots, segments, owner, self.known_names())
                                    {
                                        problems.push(problem);
                                        return;
                                    }
                                    // A plain name declared in an enclosing object: AnyScript
                                    // does not look there, the dots are likely forgotten.
                                    if segment == 0
                                        && let Some(owner) = within
                                        && let Some((range, _, _, why)) = self.enclosing_scope_name(frame, *dots, segments, owner)
                                    {
                                        problems.push((range, Severity::Error, "unresolved-object", format!("{} : Unresolved object. {why}", failed.name)));
                                        return;
                                    }
                                    let suggestion = within.and_then(|owner| self.suggest(owner, &failed.name));
                                    let hint = suggestion
                                        .map(|s| format!(" Did you mean '{s}'?"))
                                        .unwrap_or_default();
                                    let written: String = segments[..=segment]
                                        .iter()
                                        .map(|s| s.name.as_str())
                                        .collect::<Vec<_>>()
                                        .join(".");
                                    let prefix = ".".repeat(*dots as usize);
                                    let place = within
                                        .filter(|&owner| self.model.object(owner).kind != ObjectKind::Global)
                                        .map(|owner| {
                                            let class = &self.model.object(owner).class;
                                            format!(" (looked in {}, {class})", self.model.absolute_name(owner))
                                        })
                                        .unwrap_or_default();
                                    problems.push((
                                        failed.range.clone(),
                                        Severity::Error,
                                        "unresolved-object",
                                        format!("{prefix}{written} : Unresolved object.{hint}{place}"),
                                    ));
                                }
                                Resolution::Unverified { owner, segment } => {
                                    // `Type = BSpline;`: the whole value of a member that takes
                                    // an enumeration value, and a slip of one.
                                    if std::ptr::eq(expr, &*root)
                                        && let Some(problem) = self.misspelled_enumeration_value(id, *dots, segments)
                                    {
                                        problems.push(problem);
                                        return;
                                    }
                                    // The path's own value of a reference: its declared class
                                    // says what the last name must be.
                                    let reference = (object.kind == ObjectKind::Reference
                                        && std::ptr::eq(expr, &*root))
                                    .then_some(&*object.class);
                                    let unverified = Unverified { frame, dots: *dots, segments, owner, segment, reference };
                                    problems.extend(self.unverified_path(&unverified));
                                }
                                _ => {}
                            }
                        }
                        ExprKind::Placeholder(text) => problems.push((
                            expr.range.clone(),
                            Severity::Error,
                            "placeholder",
                            format!(
                                "'{text}' is a placeholder left by the class inserter: replace it with a name or value"
                            ),
                        )),
                        _ => {}
                    }
                });
            }
        }
        for (range, severity, code, message) in problems {
            self.emit(range, severity, code, message);
        }
    }

    /// A plain name that is not declared in the object it is read in, whose class the catalog
    /// knows only in part, but is declared in an object the text encloses it in: AnyScript
    /// does not look there (docs/language.md §5.2), so the dots are likely forgotten.
    fn enclosing_scope_name(
        &self,
        frame: crate::model::FrameId,
        dots: u32,
        segments: &[crate::model::Segment],
        owner: ObjectId,
    ) -> Option<Problem> {
        let first = segments.first()?;
        if dots != 0 || self.model.frame(frame).object != owner {
            return None;
        }
        if self.model.child(owner, &first.name).is_some() {
            return None;
        }
        let known_member = self
            .model
            .class_of(owner, self.catalog)
            .is_some_and(|class| self.catalog.member(&class.name, &first.name).is_some());
        if known_member {
            return None;
        }
        let mut up = self.model.frame(frame).parent;
        let mut levels = 1;
        while let Some(outer) = up {
            let object = self.model.frame(outer).object;
            if self.model.object(object).kind == ObjectKind::Global {
                return None;
            }
            if let Some(found) = self.model.child(object, &first.name) {
                let object = self.model.object(owner);
                let message = format!(
                    "'{}' is neither declared in {} nor a known member of {}; AnyScript does not look it up in enclosing objects. {} is {levels} level{} up: write '{}{}'",
                    first.name,
                    self.model.absolute_name(owner),
                    object.class,
                    self.model.absolute_name(found),
                    if levels == 1 { "" } else { "s" },
                    ".".repeat(levels),
                    first.name,
                );
                return Some((
                    first.range.clone(),
                    Severity::Warning,
                    "possible-typo",
                    message,
                ));
            }
            up = self.model.frame(outer).parent;
            levels += 1;
        }
        None
    }

    /// A plain name read in an object whose class the catalog knows only in part, that no
    /// object of the model is called and no class of the catalog has as a member, and that is
    /// a defined macro's name in another case or with a slip (`deg2rad(30)` for `DEG2RAD`):
    /// macros are expanded before this, so the macro was meant. (Without such a macro the name
    /// may still be a built-in member the catalog lacks: measures' `nDim` is one.)
    fn misspelled_macro(
        &self,
        frame: crate::model::FrameId,
        dots: u32,
        segments: &[crate::model::Segment],
        owner: ObjectId,
        known_names: &HashSet<&str>,
    ) -> Option<Problem> {
        let first = segments.first()?;
        if dots != 0
            || self.model.frame(frame).object != owner
            || known_names.contains(first.name.as_str())
        {
            return None;
        }
        let names = self.unit.macros.iter().map(|info| info.name.as_str());
        let macro_name = closest(&first.name, names).filter(|name| name.len() >= 4)?;
        let case = if macro_name.eq_ignore_ascii_case(&first.name) {
            " Macro names are case-sensitive."
        } else {
            ""
        };
        let message = format!(
            "{} : Unresolved object. Did you mean the macro '{macro_name}'?{case}",
            first.name
        );
        Some((
            first.range.clone(),
            Severity::Error,
            "unresolved-object",
            message,
        ))
    }

    /// The whole value of a member whose type is an enumeration (`Type = BSpline;`), when it
    /// is a plain name that no object of the model is called, that no class has as a member,
    /// and that is an enumeration value of that type in another case or with a slip: the
    /// value was meant, and AnyBody finds no object of the written name.
    fn misspelled_enumeration_value(
        &self,
        id: ObjectId,
        dots: u32,
        segments: &[crate::model::Segment],
    ) -> Option<Problem> {
        let [written] = segments else {
            return None;
        };
        if dots != 0 {
            return None;
        }
        let object = self.model.object(id);
        let owner = object.parent?;
        let owner_class = self.model.class_of(owner, self.catalog)?;
        let member = self.catalog.member(&owner_class.name, &object.name)?;
        let enumeration = member.member.enumeration()?;
        let values = self.catalog.enumeration(enumeration)?;
        if values.contains(&written.name) || self.known_names().contains(written.name.as_str()) {
            return None;
        }
        let meant = closest(&written.name, values.iter().map(String::as_str))?;
        let case = if meant.eq_ignore_ascii_case(&written.name) {
            " Names are case-sensitive."
        } else {
            ""
        };
        let message = format!(
            "{} : Unresolved object. Did you mean '{meant}'?{case} ({} takes a value of {enumeration}: {})",
            written.name,
            object.name,
            values.join(", ")
        );
        Some((
            written.range.clone(),
            Severity::Error,
            "unresolved-object",
            message,
        ))
    }

    /// What to report about a path that resolved to [`Resolution::Unverified`]: nothing when
    /// the class is known only by name or the name is a known member; an `unresolved-object`
    /// error when no built-in member can carry the name (the rule of docs/diagnostics.md);
    /// otherwise a `possible-typo` warning for a near miss of a declared name, which says why
    /// it is not an error.
    fn unverified_path(&self, path: &Unverified<'_>) -> Option<Problem> {
        let owner_class = self.model.class_of(path.owner, self.catalog);
        if owner_class.is_some_and(|class| self.catalog.is_name_only(&class.name)) {
            return None;
        }
        if let Some(problem) =
            self.enclosing_scope_name(path.frame, path.dots, path.segments, path.owner)
        {
            return Some(problem);
        }
        if let Some(problem) = self.misspelled_macro(
            path.frame,
            path.dots,
            path.segments,
            path.owner,
            self.known_names(),
        ) {
            return Some(problem);
        }
        if let (Some(index), Some(reference)) = (path.segment, path.reference)
            && owner_class.is_some()
            && !self.catalog.can_be_builtin_member(reference)
        {
            return Some(self.unresolved_for_reference(path, index, reference));
        }
        let segment = match path.segment {
            Some(index) => path.segments.get(index)?,
            None => path
                .segments
                .iter()
                .rev()
                .find(|segment| self.model.child(path.owner, &segment.name).is_none())?,
        };
        let known_member = owner_class
            .is_some_and(|class| self.catalog.member(&class.name, &segment.name).is_some());
        if known_member {
            return None;
        }
        let object = self.model.object(path.owner);
        let near = object
            .children
            .iter()
            .map(|&child| &self.model.object(child).name)
            .find(|child_name| {
                child_name.len() >= 4
                    && ***child_name != *segment.name
                    && (child_name.eq_ignore_ascii_case(&segment.name)
                        || levenshtein_within(child_name, &segment.name, 2).is_some())
            });
        let class = &object.class;
        let Some(near) = near else {
            // Nothing declared is close: the name may be a built-in member the catalog lacks
            // (an output of the class), or a name that exists nowhere. AnyBody refuses the
            // second, so say so, as for an assignment to an unknown member.
            return (owner_class.is_some() && path.segment.is_some()).then(|| {
                (
                    segment.range.clone(),
                    Severity::Warning,
                    "unknown-name-unverified",
                    format!(
                        "'{}' is neither declared in {} nor a known member of {class}, which the catalog knows only in part; nothing known is close to it, so it may be a built-in member.",
                        segment.name,
                        self.model.absolute_name(path.owner)
                    ),
                )
            });
        };
        let why = if owner_class.is_some() {
            format!(
                " Not an error: the catalog knows the members of {class} only in part, so it may be a built-in member."
            )
        } else {
            format!(" Not an error: the catalog does not know the class {class}.")
        };
        Some((
            segment.range.clone(),
            Severity::Warning,
            "possible-typo",
            format!(
                "'{}' is neither declared in {} nor a known member of {class}. Did you mean '{near}'?{why}",
                segment.name,
                self.model.absolute_name(path.owner)
            ),
        ))
    }

    /// The error for the name at `index` of a reference's path that its owner neither declares
    /// nor has as a known member, when the reference's class `reference` is one that no class
    /// has as a built-in member: the target, and every object on the way to it, must be
    /// declared in the model, and this one is not.
    fn unresolved_for_reference(
        &self,
        path: &Unverified<'_>,
        index: usize,
        reference: &str,
    ) -> Problem {
        let failed = &path.segments[index];
        let written = path.segments[..=index]
            .iter()
            .map(|segment| segment.name.as_str())
            .collect::<Vec<_>>()
            .join(".");
        let prefix = ".".repeat(path.dots as usize);
        let hint = self
            .suggest(path.owner, &failed.name)
            .map(|s| format!(" Did you mean '{s}'?"))
            .unwrap_or_default();
        let owner = self.model.object(path.owner);
        let message = format!(
            "{prefix}{written} : Unresolved object.{hint} (looked in {}, {}; a '{reference}' is never a built-in member, so it must be declared)",
            self.model.absolute_name(path.owner),
            owner.class,
        );
        (
            failed.range.clone(),
            Severity::Error,
            "unresolved-object",
            message,
        )
    }
}

/// One diagnostic before it is placed: the unit range, severity, code and message.
type Problem = (Range<u32>, Severity, &'static str, String);

/// A path that resolved to [`Resolution::Unverified`], with where it is read.
struct Unverified<'p> {
    frame: crate::model::FrameId,
    dots: u32,
    segments: &'p [crate::model::Segment],
    owner: ObjectId,
    /// The index of the name the owner neither declares nor has as a known member.
    segment: Option<usize>,
    /// The declared class of the reference when the path is a reference's own value.
    reference: Option<&'p str>,
}
