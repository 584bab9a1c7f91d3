//! Navigation over an analysed model: where a name is declared (following `&` chains, or stopping
//! at the reference), where `#include` paths, macros and class templates lead, every use of an
//! object, renaming across files, and the links of include paths.
//!
//! Uses are found in the model, not in the text: every path segment of every value and every
//! left side of an assignment or re-open is resolved as the model resolves it, so a use is a use
//! of the object the name *means* there, not of anything spelled the same. Everything is mapped
//! back to the original files through the unit's source map; a use that a macro or class
//! template produced has no place of its own in a file, which is why rename refuses it.

use std::ops::Range;

use tree_sitter::Node;

use super::{Target, declaration_location, hit_at_unit};
use anyscript_model::analysis::Analysis;
use anyscript_model::catalog::catalog;
use anyscript_model::model::{
    ExprKind, FrameId, ObjectId, ObjectKind, Resolution, Segment, ValueSite, ast,
};
use anyscript_model::preprocess::{NO_EXPANSION, SourceLocation};
use anyscript_syntax::source::{FileId, file_name};

/// How a name is used at an occurrence.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// The declared name of the object.
    Declaration,
    /// A name read in a value (or a step of a longer path).
    Read,
    /// The left side of an assignment (`Mass = 2;`, `a.b = 3;`).
    Write,
    /// The left side of a re-open (`Segs = {...};`).
    Reopen,
}

/// One place in the unit where a name stands for an object or member.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Occurrence {
    /// Unit range of the name.
    pub unit_range: Range<u32>,
    /// What the name means as written (a reference is not followed).
    pub written: Target,
    /// What it stands for, references followed.
    pub target: Target,
    /// How it is used.
    pub role: Role,
}

fn to_target(resolution: Resolution) -> Option<Target> {
    match resolution {
        Resolution::Object(id) => Some(Target::Object(id)),
        Resolution::Member { owner, name, .. } => Some(Target::Member(owner, name)),
        _ => None,
    }
}

fn followed(analysis: &Analysis, written: &Target) -> Target {
    match written {
        Target::Object(id) => Target::Object(analysis.model.follow(*id, catalog()).unwrap_or(*id)),
        other => other.clone(),
    }
}

/// The occurrences of the segments of one path read in `frame`: each segment stands for the
/// object its prefix resolves to. `last` overrides what the last segment means (the object an
/// assignment was given to, as the model placed it).
fn push_path(
    analysis: &Analysis,
    frame: FrameId,
    dots: u32,
    segments: &[Segment],
    role: Role,
    last: Option<ObjectId>,
    out: &mut Vec<Occurrence>,
) {
    let model = &analysis.model;
    for index in 0..segments.len() {
        let is_last = index + 1 == segments.len();
        let written = match last.filter(|_| is_last) {
            Some(id) => Target::Object(id),
            None => {
                let prefix = &segments[..=index];
                match to_target(model.resolve_path_inner(frame, dots, prefix, catalog(), false)) {
                    Some(target) => target,
                    // Nothing after a name that does not resolve resolves either.
                    None => return,
                }
            }
        };
        let target = followed(analysis, &written);
        out.push(Occurrence {
            unit_range: segments[index].range.clone(),
            written,
            target,
            role: if is_last { role } else { Role::Read },
        });
    }
}

/// The segments of a left side, read from the unit text.
fn lhs_segments(analysis: &Analysis, range: &Range<u32>) -> (u32, Vec<Segment>) {
    let text = analysis
        .unit
        .text
        .get(range.start as usize..range.end as usize)
        .unwrap_or("");
    ast::split_path(text, range.start)
}

/// The occurrences of one value site of object `id`: its left side (unless it is a
/// declaration's initialiser) and every path in its value.
fn site_occurrences(
    analysis: &Analysis,
    id: ObjectId,
    site: &ValueSite,
    out: &mut Vec<Occurrence>,
) {
    if !site.declaration {
        let (dots, segments) = lhs_segments(analysis, &site.target);
        push_path(
            analysis,
            site.frame,
            dots,
            &segments,
            Role::Write,
            Some(id),
            out,
        );
    }
    site.expr().walk(&mut |expr| {
        if let ExprKind::Path { dots, segments } = &expr.kind {
            push_path(analysis, site.frame, *dots, segments, Role::Read, None, out);
        }
    });
}

/// The occurrences of one re-open's left side.
fn reopen_occurrences(
    analysis: &Analysis,
    id: ObjectId,
    lhs: &Range<u32>,
    frame: FrameId,
    out: &mut Vec<Occurrence>,
) {
    let (dots, segments) = lhs_segments(analysis, lhs);
    let before = out.len();
    push_path(analysis, frame, dots, &segments, Role::Reopen, None, out);
    // The last name must stand for the re-opened object; if resolution disagrees with the
    // model (it placed the body), the model wins.
    let complete = out.len() - before == segments.len();
    if !complete && let Some(segment) = segments.last() {
        out.truncate(before);
        push_path(
            analysis,
            frame,
            dots,
            &segments[..segments.len() - 1],
            Role::Read,
            None,
            out,
        );
        out.push(Occurrence {
            unit_range: segment.range.clone(),
            written: Target::Object(id),
            target: followed(analysis, &Target::Object(id)),
            role: Role::Reopen,
        });
    }
}

fn declaration_occurrence(analysis: &Analysis, id: ObjectId) -> Option<Occurrence> {
    let object = analysis.model.object(id);
    if !matches!(object.kind, ObjectKind::Declared | ObjectKind::Reference) {
        return None;
    }
    let range = object.name_range.clone()?;
    let written = Target::Object(id);
    Some(Occurrence {
        unit_range: range,
        target: followed(analysis, &written),
        written,
        role: Role::Declaration,
    })
}

/// Every occurrence of a name in the unit that stands for an object or a member: declarations,
/// names in values, left sides of assignments and re-opens; sorted by unit position.
pub fn occurrences(analysis: &Analysis) -> Vec<Occurrence> {
    occurrences_of(analysis, |_| true)
}

/// The occurrences in the declarations, values and re-opens of the objects `wanted` accepts.
pub fn occurrences_of(analysis: &Analysis, wanted: impl Fn(ObjectId) -> bool) -> Vec<Occurrence> {
    let mut out = Vec::new();
    for (index, object) in analysis.model.objects().iter().enumerate() {
        let id = ObjectId(index as u32);
        if !wanted(id) {
            continue;
        }
        out.extend(declaration_occurrence(analysis, id));
        for site in &object.values {
            site_occurrences(analysis, id, site, &mut out);
        }
        for (lhs, frame) in object.reopened.iter().zip(&object.reopen_frames) {
            reopen_occurrences(analysis, id, lhs, *frame, &mut out);
        }
    }
    out.sort_by_key(|occurrence| (occurrence.unit_range.start, occurrence.unit_range.end));
    out.dedup();
    out
}

fn contains(range: &Range<u32>, offset: u32) -> bool {
    range.start <= offset && offset <= range.end
}

/// The occurrence at a unit offset: a declared name or a name in a value (as
/// [`super::hit_at_unit`] finds them), else a name on the left side of an assignment or re-open.
pub fn occurrence_at_unit(analysis: &Analysis, offset: u32) -> Option<Occurrence> {
    if let Some(hit) = hit_at_unit(analysis, offset) {
        let role = match &hit.written {
            Target::Object(id)
                if analysis.model.object(*id).name_range == Some(hit.unit_range.clone()) =>
            {
                Role::Declaration
            }
            _ => Role::Read,
        };
        return Some(Occurrence {
            unit_range: hit.unit_range,
            written: hit.written,
            target: hit.target,
            role,
        });
    }
    let mut found = Vec::new();
    for (index, object) in analysis.model.objects().iter().enumerate() {
        let id = ObjectId(index as u32);
        for site in object.values.iter().filter(|site| !site.declaration) {
            if contains(&site.target, offset) {
                site_occurrences(analysis, id, site, &mut found);
            }
        }
        for (lhs, frame) in object.reopened.iter().zip(&object.reopen_frames) {
            if contains(lhs, offset) {
                reopen_occurrences(analysis, id, lhs, *frame, &mut found);
            }
        }
    }
    found
        .into_iter()
        .find(|occurrence| contains(&occurrence.unit_range, offset))
}

/// The occurrence at `offset` in `file`, trying every place the file's text appears in the unit.
pub fn occurrence_at(analysis: &Analysis, file: FileId, offset: usize) -> Option<Occurrence> {
    analysis
        .unit
        .unit_offsets(file, offset)
        .into_iter()
        .find_map(|unit_offset| occurrence_at_unit(analysis, unit_offset as u32))
}

/// The file range an occurrence stands at, if it was written there (not produced by a macro or
/// class template).
pub fn written_location(analysis: &Analysis, unit_range: &Range<u32>) -> Option<SourceLocation> {
    let range = unit_range.start as usize..unit_range.end as usize;
    if expansion_in(analysis, &range).is_some() {
        return None;
    }
    analysis.unit.source_location(range)
}

/// The index of the expansion that produced a token of `range` (unit), if any.
fn expansion_in(analysis: &Analysis, range: &Range<usize>) -> Option<u32> {
    analysis
        .unit
        .map
        .entries_in(range.clone())
        .find(|entry| entry.expansion != NO_EXPANSION)
        .map(|entry| entry.expansion)
}

// ------------------------------------------------------------------------------- definitions

/// The `#include` or `#import` whose directive covers `offset` in `file`.
fn include_at(
    analysis: &Analysis,
    file: FileId,
    offset: usize,
) -> Option<&anyscript_model::preprocess::Include> {
    analysis.unit.includes.iter().find(|include| {
        include.from == file && include.range.start <= offset && offset <= include.range.end
    })
}

/// The file an include leads to, when it was loaded.
fn include_target(
    analysis: &Analysis,
    include: &anyscript_model::preprocess::Include,
) -> Option<FileId> {
    include
        .to
        .or_else(|| analysis.unit.file_by_path(&include.resolved))
}

/// The innermost macro or template expansion whose use covers `offset` in `file`.
fn expansion_at(
    analysis: &Analysis,
    file: FileId,
    offset: usize,
) -> Option<&anyscript_model::preprocess::Expansion> {
    analysis
        .unit
        .expansions
        .iter()
        .filter(|e| e.file == file && e.range.start <= offset && offset <= e.range.end)
        .min_by_key(|e| e.range.len())
}

/// What a preprocessor name is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PreprocessorName {
    /// A `#define` macro.
    Macro(String),
    /// A `#path` name.
    Path(String),
    /// A `#class_template`.
    Template(String),
}

impl PreprocessorName {
    /// The name.
    pub fn name(&self) -> &str {
        match self {
            PreprocessorName::Macro(name)
            | PreprocessorName::Path(name)
            | PreprocessorName::Template(name) => name,
        }
    }
}

/// The smallest named node of `tree` that covers `offset`.
pub(crate) fn node_at(tree: &tree_sitter::Tree, offset: usize) -> Option<Node<'_>> {
    tree.root_node()
        .named_descendant_for_byte_range(offset, offset)
}

/// The macro, path name or class template named at `offset` in `file`: a use the preprocessor
/// expanded, a `<NAME>` in a string, or a name in a directive (`#ifdef NAME`, `#undef NAME`).
pub fn preprocessor_name_at(
    analysis: &Analysis,
    file: FileId,
    offset: usize,
) -> Option<(PreprocessorName, Range<usize>)> {
    let text = &analysis.file(file).text;
    let tree = anyscript_syntax::parse::parse(text);
    let node = node_at(&tree, offset);
    // `<NAME>` in a string: the path macro.
    if let Some(node) = node.filter(|node| node.kind() == "path_macro") {
        let name = text[node.byte_range()].trim_matches(['<', '>']).to_owned();
        return Some((PreprocessorName::Path(name), node.byte_range()));
    }
    if let Some(expansion) = expansion_at(analysis, file, offset) {
        let name = expansion.name.clone();
        let kind = if expansion.template {
            PreprocessorName::Template(name)
        } else if analysis.unit.macros.iter().any(|m| m.name == name) {
            PreprocessorName::Macro(name)
        } else if analysis.unit.paths.iter().any(|p| p.name == name) {
            PreprocessorName::Path(name)
        } else {
            // A template parameter: it has no definition of its own.
            return None;
        };
        return Some((kind, expansion.range.clone()));
    }
    let node = node?;
    if node.kind() != "identifier" {
        return None;
    }
    let name = text[node.byte_range()].to_owned();
    let mut ancestor = node.parent();
    while let Some(current) = ancestor {
        match current.kind() {
            "preproc_def"
            | "preproc_function_def"
            | "preproc_undef"
            | "preproc_ifdef"
            | "preproc_if" => return Some((PreprocessorName::Macro(name), node.byte_range())),
            "preproc_path" => return Some((PreprocessorName::Path(name), node.byte_range())),
            "class_template_definition" => {
                let is_name = current
                    .child_by_field_name("name")
                    .is_some_and(|n| n.byte_range() == node.byte_range());
                return is_name.then(|| (PreprocessorName::Template(name), node.byte_range()));
            }
            "declaration" => {
                // The type of a declaration that names a class template (`Tpl I(...) = {};`),
                // also where the unit did not expand it.
                let is_type = current
                    .child_by_field_name("type")
                    .is_some_and(|n| n.byte_range() == node.byte_range());
                return (is_type && analysis.unit.templates.iter().any(|t| t.name == name))
                    .then(|| (PreprocessorName::Template(name), node.byte_range()));
            }
            _ => ancestor = current.parent(),
        }
    }
    None
}

/// Where a macro, path name or class template is defined (the last active definition).
pub fn preprocessor_definition(
    analysis: &Analysis,
    name: &PreprocessorName,
) -> Option<SourceLocation> {
    let unit = &analysis.unit;
    let (file, range) = match name {
        PreprocessorName::Macro(name) => unit
            .macros
            .iter()
            .rev()
            .find(|m| &m.name == name)
            .and_then(|m| Some((m.file?, m.range.clone())))?,
        PreprocessorName::Path(name) => unit
            .paths
            .iter()
            .rev()
            .find(|p| &p.name == name)
            .and_then(|p| Some((p.file?, p.range.clone())))?,
        PreprocessorName::Template(name) => unit
            .templates
            .iter()
            .rev()
            .find(|t| &t.name == name)
            .map(|t| (t.file, t.range.clone()))?,
    };
    Some(SourceLocation { file, range })
}

/// Where the name at `offset` in `file` leads: the declaration of the object (with `follow`,
/// through every `&` reference to the real object; without, to the reference itself), the file
/// of an `#include` path, the `#define` or `#path` of a macro, the `#class_template` of an
/// instance.
pub fn definition(
    analysis: &Analysis,
    file: FileId,
    offset: usize,
    follow: bool,
) -> Option<SourceLocation> {
    if let Some(include) = include_at(analysis, file, offset) {
        // `<NAME>` inside the path leads to the `#path`; the rest to the file.
        if let Some((name, _)) = preprocessor_name_at(analysis, file, offset)
            && let Some(location) = preprocessor_definition(analysis, &name)
        {
            return Some(location);
        }
        let target = include_target(analysis, include)?;
        return Some(SourceLocation {
            file: target,
            range: 0..0,
        });
    }
    if let Some(occurrence) = occurrence_at(analysis, file, offset) {
        let target = if follow {
            occurrence.target
        } else {
            occurrence.written
        };
        return match target {
            Target::Object(id) => declaration_location(analysis, id)
                .map(|(file, range)| SourceLocation { file, range }),
            Target::Member(..) => None,
        };
    }
    let (name, _) = preprocessor_name_at(analysis, file, offset)?;
    preprocessor_definition(analysis, &name)
}

// -------------------------------------------------------------------------------- references

fn sort_locations(locations: &mut Vec<SourceLocation>) {
    locations.sort_by_key(|l| (l.file, l.range.start, l.range.end));
    locations.dedup();
}

/// Every place in the files where the object or preprocessor name at `offset` in `file` is used:
/// names that resolve to the object as written (a use through a reference is a use of the
/// reference), plus the declaration when `include_declaration`. Uses produced by macros are
/// reported at the macro's use.
pub fn references(
    analysis: &Analysis,
    file: FileId,
    offset: usize,
    include_declaration: bool,
) -> Vec<SourceLocation> {
    let mut locations = Vec::new();
    if let Some(occurrence) = occurrence_at(analysis, file, offset) {
        for other in occurrences(analysis) {
            if other.written != occurrence.written
                || (!include_declaration && other.role == Role::Declaration)
            {
                continue;
            }
            let range = other.unit_range.start as usize..other.unit_range.end as usize;
            locations.extend(analysis.unit.source_location(range));
        }
    } else if let Some((name, _)) = preprocessor_name_at(analysis, file, offset) {
        for expansion in analysis.unit.expansions.iter() {
            if expansion.name == name.name()
                && expansion.template == matches!(name, PreprocessorName::Template(_))
            {
                locations.push(SourceLocation {
                    file: expansion.file,
                    range: expansion.range.clone(),
                });
            }
        }
        if include_declaration {
            locations.extend(preprocessor_definition(analysis, &name));
        }
    }
    sort_locations(&mut locations);
    locations
}

// ------------------------------------------------------------------------------------ rename

/// Whether `name` is a valid AnyScript name: a letter or `_`, then letters, digits and `_`.
pub fn is_identifier(name: &str) -> bool {
    let mut chars = name.chars();
    chars
        .next()
        .is_some_and(|first| first.is_ascii_alphabetic() || first == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// What a rename would change: the object, its current name and every place its name is written.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RenamePlan {
    /// The object renamed.
    pub object: ObjectId,
    /// Its current name.
    pub name: String,
    /// The name under the cursor.
    pub at: SourceLocation,
    /// Every range to replace, the declaration included, sorted.
    pub edits: Vec<SourceLocation>,
}

fn line_of(analysis: &Analysis, file: FileId, offset: usize) -> String {
    let source = analysis.file(file);
    format!(
        "{}:{}",
        file_name(&source.path),
        source.lines.line_col(offset).line
    )
}

/// Why a name produced by expansion `index` cannot be edited.
fn expansion_reason(analysis: &Analysis, name: &str, index: u32, declared: bool) -> String {
    let expansions = &analysis.unit.expansions;
    let Some(inner) = expansions.get(index as usize) else {
        return format!("`{name}` is used where a macro expands: rename it by hand");
    };
    let mut outer = inner;
    while let Some(parent) = outer.parent.and_then(|p| expansions.get(p as usize)) {
        outer = parent;
    }
    let what = if inner.template {
        "class template"
    } else {
        "macro"
    };
    let how = if declared {
        "declared by"
    } else {
        "used in the expansion of"
    };
    format!(
        "`{name}` is {how} {what} `{}` ({}): a rename cannot edit what a {what} produces; rename it by hand",
        inner.name,
        line_of(analysis, outer.file, outer.range.start)
    )
}

/// Checks that the object at `offset` in `file` can be renamed and collects every place its
/// name is written. Refuses, with the reason, built-in members, `Main`, and objects a use or the
/// declaration of which a macro or class template produces.
pub fn prepare_rename(
    analysis: &Analysis,
    file: FileId,
    offset: usize,
) -> Result<RenamePlan, String> {
    let occurrence =
        occurrence_at(analysis, file, offset).ok_or("There is no object to rename here")?;
    let model = &analysis.model;
    let id = match &occurrence.written {
        Target::Object(id) => *id,
        Target::Member(owner, name) => {
            return Err(format!(
                "`{name}` is a built-in member of `{}`: its name is fixed",
                model.object(*owner).class
            ));
        }
    };
    let object = model.object(id);
    match object.kind {
        ObjectKind::Declared | ObjectKind::Reference => {}
        ObjectKind::Member => {
            let owner = object
                .parent
                .map(|p| model.object(p).class.clone())
                .unwrap_or_default();
            return Err(format!(
                "`{}` is a built-in member of `{owner}`: its name is fixed",
                object.name
            ));
        }
        ObjectKind::Root | ObjectKind::Global => {
            return Err("`Main` is the root of every model: it cannot be renamed".to_owned());
        }
        ObjectKind::Generated => {
            return Err(format!(
                "`{}` is made from a data file the model reads: its name comes from the file",
                object.name
            ));
        }
    }
    let at_range = occurrence.unit_range.start as usize..occurrence.unit_range.end as usize;
    let at = analysis
        .unit
        .source_location(at_range)
        .ok_or("There is no object to rename here")?;
    let mut edits = Vec::new();
    for other in occurrences(analysis) {
        if other.written != occurrence.written {
            continue;
        }
        let range = other.unit_range.start as usize..other.unit_range.end as usize;
        if let Some(index) = expansion_in(analysis, &range) {
            let declared = other.role == Role::Declaration;
            return Err(expansion_reason(analysis, &object.name, index, declared));
        }
        let Some(location) = analysis.unit.source_location(range) else {
            continue;
        };
        let written = analysis
            .file(location.file)
            .text
            .get(location.range.clone())
            .unwrap_or("");
        if *written != *object.name {
            return Err(format!(
                "`{}` is written as `{written}` at {}: rename it by hand",
                object.name,
                line_of(analysis, location.file, location.range.start)
            ));
        }
        edits.push(location);
    }
    sort_locations(&mut edits);
    Ok(RenamePlan {
        object: id,
        name: object.name.to_string(),
        at,
        edits,
    })
}

/// Renames the object at `offset` in `file` to `new_name`: the ranges to replace with the new
/// name, in every file of the model. Refuses, with the reason, what [`prepare_rename`] refuses,
/// a name that is not an identifier, and a name the object's owner already has.
pub fn rename(
    analysis: &Analysis,
    file: FileId,
    offset: usize,
    new_name: &str,
) -> Result<Vec<SourceLocation>, String> {
    if !is_identifier(new_name) {
        return Err(format!("`{new_name}` is not a valid AnyScript name"));
    }
    let plan = prepare_rename(analysis, file, offset)?;
    if plan.name == new_name {
        return Ok(Vec::new());
    }
    let model = &analysis.model;
    if let Some(parent) = model.object(plan.object).parent {
        if model.child(parent, new_name).is_some() {
            return Err(format!(
                "`{}` already has a member named `{new_name}`",
                model.absolute_name(parent)
            ));
        }
        if let Some(class) = model.class_of(parent, catalog())
            && catalog().member(&class.name, new_name).is_some()
        {
            return Err(format!(
                "`{new_name}` is a built-in member of `{}`",
                class.name
            ));
        }
    }
    Ok(plan.edits)
}

// ----------------------------------------------------------------------------- include links

/// A link from an include path to the file it includes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct IncludeLink {
    /// Byte range of the path in the including file, without the quotes.
    pub range: Range<usize>,
    /// The included file.
    pub target: FileId,
}

/// The include paths of `file` that lead to a loaded file.
pub fn document_links(analysis: &Analysis, file: FileId) -> Vec<IncludeLink> {
    let text = &analysis.file(file).text;
    let mut links: Vec<IncludeLink> = analysis
        .unit
        .includes
        .iter()
        .filter(|include| include.from == file)
        .filter_map(|include| {
            let target = include_target(analysis, include)?;
            let directive = text.get(include.range.clone())?;
            let open = directive.find('"')?;
            let close = directive.rfind('"').filter(|close| *close > open)?;
            let start = include.range.start + open + 1;
            Some(IncludeLink {
                range: start..include.range.start + close,
                target,
            })
        })
        .collect();
    links.sort_by_key(|link| link.range.start);
    links.dedup();
    links
}

#[cfg(test)]
pub(crate) mod fixture;
#[cfg(test)]
mod tests;
