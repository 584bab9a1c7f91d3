//! The model after an edit that changed one value and nothing else.
//!
//! Values do not shape the model: objects, frames and the queue of re-opens and assignments
//! depend on names, classes and bodies, and on the values of references only (a re-open
//! through a reference follows it). So when an edit stays inside the value of one statement
//! that is not a reference's, the model is the previous one with that value replaced and every
//! unit range after the edit moved. [`crate::analysis`] decides from the syntax trees that the
//! edit is such an edit; this module does the patching.

use std::ops::Range;
use std::sync::Arc;

use rayon::prelude::*;

use super::{Expr, ExprKind, Finding, Model, Object, ObjectId, ObjectKind, Segment, ValueSite};
use anyscript_syntax::edit::TextEdit;

impl Model {
    /// The model after the values of the statements at unit ranges `replaced` (in the old
    /// unit) became the expressions given (in the new unit), with every range moved by
    /// `edits` (applied one after the other); and the objects whose values they are. `None`
    /// when a statement gives no value to exactly one object, or gives one to a reference
    /// (whose value shapes the model).
    pub fn with_values_replaced(
        &self,
        replaced: Vec<(Range<u32>, Expr)>,
        edits: &[TextEdit],
    ) -> Option<(Model, Vec<ObjectId>)> {
        let mut sites = Vec::with_capacity(replaced.len());
        for (statement, expr) in replaced {
            let mut found = None;
            for (index, object) in self.objects.iter().enumerate() {
                for (site_index, site) in object.values.iter().enumerate() {
                    if site.statement == statement {
                        if found.is_some() {
                            return None;
                        }
                        found = Some((index, site_index));
                    }
                }
            }
            let (index, site_index) = found?;
            if self.objects[index].kind == ObjectKind::Reference {
                return None;
            }
            sites.push((index, site_index, expr));
        }
        // An edit that keeps the text's length (a digit typed over another) moves no offset.
        let moving: Vec<TextEdit> = edits
            .iter()
            .copied()
            .filter(|edit| edit.delta() != 0)
            .collect();
        let mut model = Model {
            objects: shifted_objects(&self.objects, &moving),
            frames: Arc::clone(&self.frames),
            children: Arc::clone(&self.children),
            global: self.global,
            root: self.root,
            findings: self.findings.clone(),
        };
        for edit in &moving {
            model.shift_findings(edit);
        }
        let mut changed = Vec::with_capacity(sites.len());
        for (index, site_index, expr) in sites {
            let id = ObjectId(index as u32);
            model.object_mut(id).values[site_index].set_expr(expr);
            changed.push(id);
        }
        Some((model, changed))
    }

    /// Moves every unit range by `edit`.
    pub fn shift(&mut self, edit: &TextEdit) {
        for object in &mut self.objects {
            if reaches(object, edit.start) {
                shift_object(Arc::make_mut(object), edit);
            }
        }
        self.shift_findings(edit);
    }

    fn shift_findings(&mut self, edit: &TextEdit) {
        let range = |range: &mut Range<u32>| *range = edit.shift_range32(range.clone());
        for finding in &mut self.findings {
            match finding {
                Finding::Duplicate { second, .. } => range(second),
                Finding::UnresolvedTarget {
                    range: whole,
                    name_range,
                    ..
                } => {
                    range(whole);
                    range(name_range);
                }
                Finding::UnknownMacro { range: at, .. }
                | Finding::ImplicitFolder { range: at, .. }
                | Finding::Placeholder { range: at, .. } => range(at),
            }
        }
    }
}

/// `objects` with their ranges moved by `edits`: an object the edits do not reach (every range
/// of it ends before the first edit) is shared, not copied; so a re-analysis copies about the
/// objects after the edit only, on every core (an edit early in the unit moves most of them).
fn shifted_objects(objects: &[Arc<Object>], edits: &[TextEdit]) -> Vec<Arc<Object>> {
    let Some(first) = edits.iter().map(|edit| edit.start).min() else {
        return objects.to_vec();
    };
    objects
        .par_iter()
        .with_min_len(1024)
        .map(|object| {
            if !reaches(object, first) {
                return Arc::clone(object);
            }
            let mut object = Object::clone(object);
            for edit in edits {
                shift_object(&mut object, edit);
            }
            Arc::new(object)
        })
        .collect()
}

/// Whether a range of `object` ends at or after `offset` (an edit there may move it). The
/// ranges of a value lie inside its statement.
fn reaches(object: &Object, offset: usize) -> bool {
    let at_or_after = |range: &Range<u32>| range.end as usize >= offset;
    object.name_range.as_ref().is_some_and(at_or_after)
        || object.statement.as_ref().is_some_and(at_or_after)
        || object.reopened.iter().any(at_or_after)
        || object
            .values
            .iter()
            .any(|site| at_or_after(&site.statement) || at_or_after(&site.target))
}

fn shift_object(object: &mut Object, edit: &TextEdit) {
    if edit.is_empty() {
        return;
    }
    let range = |range: &mut Range<u32>| *range = edit.shift_range32(range.clone());
    if let Some(name_range) = &mut object.name_range {
        range(name_range);
    }
    if let Some(statement) = &mut object.statement {
        range(statement);
    }
    object.reopened.iter_mut().for_each(range);
    for site in &mut object.values {
        shift_site(site, edit);
    }
}

/// Moves a value site by `edit`. A value wholly after the edit moves as a whole: its
/// expression is shared with the previous model and the move recorded beside it, so that a
/// digit typed early in the unit copies no expression after it. A value the edit does not
/// reach stays as it is; only one that the edit overlaps is copied and moved range by range.
fn shift_site(site: &mut ValueSite, edit: &TextEdit) {
    let statement = &site.statement;
    let start = statement.start as usize;
    if start > edit.start && start >= edit.old_end {
        // Every range of the value starts at or after the statement, so past the replaced
        // text: each moves by the edit's delta (see `TextEdit::shift_range`).
        if let Ok(delta) = i32::try_from(edit.delta())
            && let Some(moved) = site.expr_moved.checked_add(delta)
        {
            site.statement = edit.shift_range32(site.statement.clone());
            site.target = edit.shift_range32(site.target.clone());
            site.expr_moved = moved;
            return;
        }
    } else if statement.end as usize <= edit.start && site.target.end as usize <= edit.start {
        return;
    }
    let mut expr = Expr::clone(&site.expr);
    expr.offset(site.expr_moved);
    expr.shift(edit);
    site.expr = Arc::new(expr);
    site.expr_moved = 0;
    site.statement = edit.shift_range32(site.statement.clone());
    site.target = edit.shift_range32(site.target.clone());
}

impl Expr {
    /// Adds `delta` to every range of the expression and everything in it.
    pub(crate) fn offset(&mut self, delta: i32) {
        self.map_ranges(&|range| {
            range.start.wrapping_add_signed(delta)..range.end.wrapping_add_signed(delta)
        });
    }

    /// Moves the ranges of the expression and everything in it by `edit`.
    pub fn shift(&mut self, edit: &TextEdit) {
        if edit.is_empty() {
            return;
        }
        self.map_ranges(&|range| edit.shift_range32(range));
    }

    /// Replaces every range of the expression and of everything in it by `map` of it.
    fn map_ranges(&mut self, map: &dyn Fn(Range<u32>) -> Range<u32>) {
        self.range = map(self.range.clone());
        let segments = |segments: &mut Vec<Segment>| {
            for segment in segments {
                segment.range = map(segment.range.clone());
            }
        };
        match &mut self.kind {
            ExprKind::Path { segments: path, .. } => segments(path),
            ExprKind::Array(items) => items.iter_mut().for_each(|item| item.map_ranges(map)),
            ExprKind::Unary(_, inner) | ExprKind::Transpose(inner) | ExprKind::Pointer(inner) => {
                inner.map_ranges(map)
            }
            ExprKind::Member(inner, path) => {
                inner.map_ranges(map);
                segments(path);
            }
            ExprKind::Binary(_, left, right) | ExprKind::Index(left, right) => {
                left.map_ranges(map);
                right.map_ranges(map);
            }
            ExprKind::Call(callee, args) => {
                callee.map_ranges(map);
                args.iter_mut().for_each(|arg| arg.map_ranges(map));
            }
            ExprKind::Number(_)
            | ExprKind::Str(_)
            | ExprKind::Placeholder(_)
            | ExprKind::Invalid => {}
        }
    }
}
