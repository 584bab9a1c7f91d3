//! The preprocessor's names: macros, path macros, `#include` paths and directive keywords.

use std::collections::HashSet;

use anyscript_syntax::source::{is_absolute, join_path, normalize_path, parent_dir};

use super::snippets::escape_placeholder;
use super::{CompletionInput, CompletionKind, CursorContext, Item, Out, PathDirective};

/// `#define` and `#path` names: the model's (active ones) and the buffer's.
pub(super) fn macros(
    out: &mut Out,
    input: &CompletionInput<'_>,
    context: &CursorContext,
    group: &'static str,
) {
    if let Some(analysis) = input.analysis {
        for info in &analysis.unit.macros {
            let insert = call_macro(&info.name, info.params.as_deref());
            out.push(
                Item::new(info.name.clone(), CompletionKind::Macro, group)
                    .detail(macro_detail(&info.name, info.params.as_deref(), &info.body))
                    .snippet(insert),
            );
        }
        for info in &analysis.unit.paths {
            out.push(
                Item::new(info.name.clone(), CompletionKind::Macro, group)
                    .detail(format!("#path {} \"{}\"", info.name, info.value)),
            );
        }
    }
    for define in &context.defines {
        let detail = if define.is_path {
            format!("#path {} {}", define.name, define.value)
        } else {
            macro_detail(&define.name, define.params.as_deref(), &define.value)
        };
        out.push(
            Item::new(define.name.clone(), CompletionKind::Macro, group)
                .detail(detail)
                .snippet(call_macro(&define.name, define.params.as_deref())),
        );
    }
}

pub(super) fn macro_detail(name: &str, params: Option<&[String]>, body: &str) -> String {
    match params {
        Some(params) => format!("#define {name}({}) {body}", params.join(", ")),
        None => format!("#define {name} {body}"),
    }
    .trim_end()
    .to_owned()
}

pub(super) fn call_macro(name: &str, params: Option<&[String]>) -> String {
    match params {
        Some(params) if !params.is_empty() => {
            let stops: Vec<String> = params
                .iter()
                .enumerate()
                .map(|(i, param)| format!("${{{}:{}}}", i + 1, escape_placeholder(param)))
                .collect();
            format!("{name}({})", stops.join(", "))
        }
        Some(_) => format!("{name}()"),
        None => name.to_owned(),
    }
}

/// The path names `<NAME>` may use: the model's, the buffer's, and AnyBody's built-ins.
pub(super) fn path_names(
    input: &CompletionInput<'_>,
    context: &CursorContext,
) -> Vec<(String, String)> {
    let mut names: Vec<(String, String)> = Vec::new();
    if let Some(analysis) = input.analysis {
        for info in &analysis.unit.paths {
            names.push((info.name.clone(), info.value.clone()));
        }
    }
    let dir = parent_dir(input.path).to_owned();
    for define in context.defines.iter().filter(|define| define.is_path) {
        let value = define.value.trim().trim_matches('"');
        let expanded = expand_path_names(value, &names);
        let resolved = if is_absolute(&normalize_path(&expanded)) {
            normalize_path(&expanded)
        } else {
            join_path(&dir, &expanded)
        };
        names.push((define.name.clone(), resolved));
    }
    if input.analysis.is_none() {
        names.push(("ANYBODY_PATH_MAINFILEDIR".to_owned(), dir.clone()));
        names.push(("ANYBODY_PATH_MAINFILE".to_owned(), input.path.to_owned()));
    }
    let mut seen = HashSet::new();
    names.retain(|(name, _)| seen.insert(name.clone()));
    names
}

pub(super) fn expand_path_names(text: &str, names: &[(String, String)]) -> String {
    let mut out = text.to_owned();
    for (name, value) in names {
        out = out.replace(&format!("<{name}>"), value);
    }
    out
}

pub(super) fn path_string(
    out: &mut Out,
    input: &CompletionInput<'_>,
    context: &CursorContext,
    directive: PathDirective,
    written: &str,
    start: usize,
    offset: usize,
) {
    let names = path_names(input, context);
    // `<ANY|`: a path name being typed.
    if let Some(open) = written.rfind('<')
        && !written[open..].contains('>')
    {
        out.replace = start + open..offset;
        out.partial = written[open..].to_owned();
        for (name, value) in &names {
            out.push(
                Item::new(format!("<{name}>"), CompletionKind::Macro, "20").detail(value.clone()),
            );
        }
        return;
    }
    let separator = written.rfind(['/', '\\']);
    let (dir_written, partial_start) = match separator {
        Some(index) => (&written[..index], index + 1),
        None => ("", 0),
    };
    out.replace = start + partial_start..offset;
    out.partial = written[partial_start..].to_owned();
    if separator.is_none() {
        for (name, value) in &names {
            out.push(
                Item::new(format!("<{name}>"), CompletionKind::Macro, "20").detail(value.clone()),
            );
        }
    }
    let Some(files) = input.files else {
        return;
    };
    let expanded = expand_path_names(dir_written, &names);
    let dir = if is_absolute(&normalize_path(&expanded)) {
        normalize_path(&expanded)
    } else {
        join_path(parent_dir(input.path), &expanded)
    };
    let Some(mut entries) = files.list_dir(&dir) else {
        return;
    };
    entries.sort();
    for entry in entries {
        if entry.starts_with('.') {
            continue;
        }
        let full = join_path(&dir, &entry);
        if full == input.path {
            continue;
        }
        let is_dir = files.list_dir(&full).is_some();
        if is_dir {
            let mut item = Item::new(entry.clone(), CompletionKind::Folder, "10").detail(full);
            // The separator too: the next name follows at once.
            item.insert_text = format!("{entry}/");
            out.push(item);
        } else if directive == PathDirective::Path || entry.to_ascii_lowercase().ends_with(".any") {
            out.push(Item::new(entry.clone(), CompletionKind::File, "11").detail(full));
        }
    }
}

pub(super) fn directive_keywords(out: &mut Out) {
    const DIRECTIVES: &[(&str, &str)] = &[
        ("include", "#include \"$1\""),
        ("import", "#import \"$1\""),
        ("define", "#define ${1:NAME} $0"),
        ("undef", "#undef ${1:NAME}"),
        ("path", "#path ${1:NAME} \"$2\""),
        ("if", "#if ${1:condition}\n$0\n#endif"),
        ("ifdef", "#ifdef ${1:NAME}\n$0\n#endif"),
        ("ifndef", "#ifndef ${1:NAME}\n$0\n#endif"),
        ("ifpathexists", "#ifpathexists \"$1\"\n$0\n#endif"),
        ("ifnpathexists", "#ifnpathexists \"$1\"\n$0\n#endif"),
        ("else", "#else"),
        ("endif", "#endif"),
        (
            "class_template",
            "#class_template ${1:Name}($2) {\n  $0\n};",
        ),
        ("var", "#var "),
    ];
    for (word, snippet) in DIRECTIVES {
        let mut item = Item::new(format!("#{word}"), CompletionKind::Snippet, "10")
            .detail("directive")
            .snippet((*snippet).to_owned());
        item.filter_text = Some((*word).to_owned());
        out.push(item);
    }
}
