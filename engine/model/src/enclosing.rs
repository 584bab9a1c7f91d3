//! The object a diagnostic belongs to: the innermost model object whose declaration holds the
//! diagnostic's place, as AnyBody names it in its `ERROR(code) : file(line) : object : message`
//! lines (and as the patterns of an AnyPyTools test header match them).
//!
//! Diagnostics point into files and declarations into the unit, so each diagnostic is first
//! placed in the unit through the source map (the first time its file's text appears there,
//! outside any macro or template expansion), then the declarations are swept in unit order with
//! a stack of the ones that are open.

use std::collections::{HashMap, HashSet};

use anyscript_syntax::diagnostics::Diagnostic;
use anyscript_syntax::source::FileId;

use crate::model::{Model, ObjectId, ObjectKind};
use crate::preprocess::{NO_EXPANSION, Unit};

/// For each of `diagnostics` (by index), the innermost object of `model` whose declaring
/// statement holds the diagnostic's start; `None` where no declaration does (the place lies
/// outside `Main`, or its file's text never reaches the unit).
pub fn innermost_objects(
    model: &Model,
    unit: &Unit,
    diagnostics: &[Diagnostic],
) -> Vec<Option<ObjectId>> {
    if diagnostics.is_empty() {
        return Vec::new();
    }
    let mut queries = unit_offsets(unit, diagnostics);
    queries.sort_unstable();

    let mut declarations: Vec<(usize, usize, ObjectId)> = model
        .objects()
        .iter()
        .enumerate()
        .filter(|(_, object)| object.kind != ObjectKind::Global)
        .filter_map(|(index, object)| {
            let statement = object.statement.as_ref()?;
            let id = ObjectId(u32::try_from(index).ok()?);
            Some((statement.start as usize, statement.end as usize, id))
        })
        .collect();
    // Outer declarations first where two start together.
    declarations.sort_unstable_by(|a, b| a.0.cmp(&b.0).then(b.1.cmp(&a.1)));

    let mut objects: Vec<Option<ObjectId>> = vec![None; diagnostics.len()];
    let mut open: Vec<(usize, ObjectId)> = Vec::new();
    let mut next = 0;
    for (offset, index) in queries {
        while next < declarations.len() && declarations[next].0 <= offset {
            let (start, end, object) = declarations[next];
            while open.last().is_some_and(|&(open_end, _)| open_end <= start) {
                open.pop();
            }
            open.push((end, object));
            next += 1;
        }
        while open.last().is_some_and(|&(end, _)| end <= offset) {
            open.pop();
        }
        objects[index] = open.last().map(|&(_, object)| object);
    }
    objects
}

/// Each diagnostic's start as a unit offset, with the diagnostic's index; diagnostics whose
/// place is not in the unit are left out.
fn unit_offsets(unit: &Unit, diagnostics: &[Diagnostic]) -> Vec<(usize, usize)> {
    // Tokens written in the files that have diagnostics: (source start, source length, unit start).
    let files: HashSet<FileId> = diagnostics.iter().map(|d| d.file).collect();
    let mut tokens: HashMap<FileId, Vec<(usize, usize, usize)>> = HashMap::new();
    for entry in unit.map.iter() {
        if entry.expansion == NO_EXPANSION && files.contains(&entry.file) {
            tokens.entry(entry.file).or_default().push((
                entry.source_start as usize,
                entry.source_len as usize,
                entry.unit_start as usize,
            ));
        }
    }
    for list in tokens.values_mut() {
        list.sort_unstable();
    }
    diagnostics
        .iter()
        .enumerate()
        .filter_map(|(index, diagnostic)| {
            let list = tokens.get(&diagnostic.file)?;
            let offset = diagnostic.range.start;
            let at = list.partition_point(|&(start, _, _)| start <= offset);
            let &(start, len, unit_start) = list.get(at.checked_sub(1)?)?;
            Some((unit_start + (offset - start).min(len), index))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use anyscript_syntax::source::MemoryFiles;

    use super::*;
    use crate::analysis::{AnalysisOptions, analyze};

    #[test]
    fn each_diagnostic_names_the_innermost_declaration_around_it() {
        let files = MemoryFiles::from_fixture(
            "//- /m/main.any\nMain = {\n  AnyFolder Outer = {\n    AnyVar x = nowhere;\n  };\n  #include \"lib.any\"\n};\n\
             //- /m/lib.any\nAnyFolder Lib = {\n  AnyVar y = missing;\n};\n",
        );
        let analysis = analyze(&files, "/m/main.any", &AnalysisOptions::default());
        assert!(
            analysis.diagnostics.len() >= 2,
            "{:?}",
            analysis.diagnostics
        );
        let names: Vec<Option<String>> =
            innermost_objects(&analysis.model, &analysis.unit, &analysis.diagnostics)
                .into_iter()
                .map(|object| object.map(|id| analysis.model.absolute_name(id)))
                .collect();
        let named = |needle: &str| {
            let at = analysis
                .diagnostics
                .iter()
                .position(|d| d.message.contains(needle))
                .unwrap_or_else(|| panic!("a diagnostic about {needle}"));
            names[at].clone()
        };
        assert_eq!(named("nowhere").as_deref(), Some("Main.Outer.x"));
        assert_eq!(named("missing").as_deref(), Some("Main.Lib.y"));
    }
}
