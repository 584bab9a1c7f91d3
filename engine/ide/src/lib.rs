//! Queries an editor asks of an analysed model: what object stands at a position (declared
//! there, or named by a reference), its absolute name, and where it is declared. Positions are
//! (file, byte offset) in original files; the unit's source map does the translation.
//!
//! These are plain functions over an [`Analysis`]; the server adapts them to LSP. The editor
//! features live in the submodules: [`navigation`] (definition, references, rename, include
//! links), [`hover`], [`symbols`] (outline, workspace symbols, model tree), and the ones that
//! need only a file's text and parse: [`folding`] (folding and selection ranges) and
//! [`semantic`] (semantic tokens, refined with the model when there is one), and
//! [`completion`] (from the buffer's text and the latest analysis), and [`colors`] (the values of
//! `RGB` members, for a colour picker).

pub mod colors;
pub mod completion;
pub mod folding;
pub mod hover;
pub mod navigation;
pub mod semantic;
pub mod symbols;

use std::ops::Range;

use anyscript_model::analysis::Analysis;
use anyscript_model::catalog::catalog;
use anyscript_model::model::{Expr, ExprKind, FrameId, ObjectId, Resolution};
use anyscript_syntax::source::FileId;

/// What a position refers to.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Target {
    /// An object of the model.
    Object(ObjectId),
    /// A built-in member that the model does not set: the owner and the member's name.
    Member(ObjectId, String),
}

/// What is at a position: the name under it, its unit range, and what it refers to.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Hit {
    /// Unit range of the name under the position.
    pub unit_range: Range<u32>,
    /// The object as written at the position (a reference, not followed).
    pub written: Target,
    /// The object it stands for, references followed.
    pub target: Target,
}

/// The object declared or referred to at `offset` in `file`, trying every place the file's text
/// appears in the unit (a file included twice appears twice).
pub fn hit_at(analysis: &Analysis, file: FileId, offset: usize) -> Option<Hit> {
    let unit_offsets = analysis.unit.unit_offsets(file, offset);
    unit_offsets
        .into_iter()
        .find_map(|unit_offset| hit_at_unit(analysis, unit_offset as u32))
}

fn contains(range: &Range<u32>, offset: u32) -> bool {
    range.start <= offset && offset <= range.end
}

/// The object at a unit offset.
pub fn hit_at_unit(analysis: &Analysis, offset: u32) -> Option<Hit> {
    let model = &analysis.model;
    // A declared name.
    for (index, object) in model.objects().iter().enumerate() {
        if let Some(range) = &object.name_range
            && contains(range, offset)
        {
            let id = ObjectId(index as u32);
            let target = model.follow(id, catalog()).unwrap_or(id);
            return Some(Hit {
                unit_range: range.clone(),
                written: Target::Object(id),
                target: Target::Object(target),
            });
        }
    }
    // A name in a value.
    for object in model.objects() {
        for site in &object.values {
            if !contains(&site.expr_range(), offset) {
                continue;
            }
            if let Some(hit) = path_hit(analysis, &site.expr(), site.frame, offset) {
                return Some(hit);
            }
        }
    }
    None
}

fn path_hit(analysis: &Analysis, expr: &Expr, frame: FrameId, offset: u32) -> Option<Hit> {
    let mut found = None;
    expr.walk(&mut |inner| {
        if found.is_some() {
            return;
        }
        let ExprKind::Path { dots, segments } = &inner.kind else {
            return;
        };
        let Some(index) = segments.iter().position(|s| contains(&s.range, offset)) else {
            return;
        };
        let prefix = &segments[..=index];
        let model = &analysis.model;
        let written = model.resolve_path_inner(frame, *dots, prefix, catalog(), false);
        let target = model.resolve(frame, *dots, prefix, catalog());
        let convert = |resolution: Resolution| match resolution {
            Resolution::Object(id) => Some(Target::Object(id)),
            Resolution::Member { owner, name, .. } => Some(Target::Member(owner, name)),
            _ => None,
        };
        if let (Some(written), Some(target)) = (convert(written), convert(target)) {
            found = Some(Hit {
                unit_range: segments[index].range.clone(),
                written,
                target,
            });
        }
    });
    found
}

/// The absolute name of the object declared or referenced at a position
/// (`Main.ArmModel.Segs.UpperArm.ElbowNode`): references are followed to the real object.
pub fn absolute_name_at(analysis: &Analysis, file: FileId, offset: usize) -> Option<String> {
    let hit = hit_at(analysis, file, offset)?;
    Some(target_name(analysis, &hit.target))
}

/// The absolute name of a target.
pub fn target_name(analysis: &Analysis, target: &Target) -> String {
    match target {
        Target::Object(id) => analysis.model.absolute_name(*id),
        Target::Member(owner, name) => format!("{}.{name}", analysis.model.absolute_name(*owner)),
    }
}

/// Where the object at a position is declared: (file, byte range of the declared name). With
/// `follow` the reference chain is followed to the real object, else the reference itself.
pub fn definition_at(
    analysis: &Analysis,
    file: FileId,
    offset: usize,
    follow: bool,
) -> Option<(FileId, Range<usize>)> {
    let hit = hit_at(analysis, file, offset)?;
    let target = if follow { hit.target } else { hit.written };
    let Target::Object(id) = target else {
        return None;
    };
    declaration_location(analysis, id)
}

/// The file and range of an object's declared name.
pub fn declaration_location(analysis: &Analysis, id: ObjectId) -> Option<(FileId, Range<usize>)> {
    let object = analysis.model.object(id);
    let range = object
        .name_range
        .clone()
        .or_else(|| object.reopened.first().cloned())
        .or_else(|| object.values.first().map(|site| site.target.clone()))?;
    let location = analysis
        .unit
        .source_location(range.start as usize..range.end as usize)?;
    Some((location.file, location.range))
}
