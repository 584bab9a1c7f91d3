//! What a user can do about a diagnostic that the engine words for every front end.
//!
//! A model whose include needs a path macro nobody set (AnyBody sets `ANYBODY_PATH_INSTALLDIR`
//! itself; AMMR models expect `ANYBODY_PATH_AMMR` and the folders under it) fails with the
//! engine's `unknown-path-macro` or `include-not-found`. `lsp-check` users pass `-p NAME=DIR`
//! (the human format adds a `help:` line saying so); in the editor the same comes from the
//! `anyscript.pathMacros` setting, so the server's copy of the message says that. Where the macro
//! is one AnyBody or the AMMR defines, both say which folder it usually names.

use engine::diagnostics::Diagnostic;

/// The folder a well-known path macro usually names, for the hint.
fn usual_folder(name: &str) -> Option<&'static str> {
    Some(match name {
        "ANYBODY_PATH_AMMR" => "the AMMR folder (the one holding libdef.any, Body/ and Tools/)",
        "ANYBODY_PATH_BODY" => "the human body model of the AMMR (<AMMR>/Body/AAUHuman)",
        "ANYBODY_PATH_MODELUTILS" | "ANYBODY_PATH_TOOLBOX" => {
            "the model utilities of the AMMR (<AMMR>/Tools/ModelUtilities)"
        }
        "ANYBODY_PATH_INSTALLDIR" => {
            "AnyBody's installation folder, e.g. C:/Program Files/AnyBody Technology/AnyBody.8.x"
        }
        "ANYBODY_PATH_EXEDIR" => "the folder of AnyBody's programs in its installation folder",
        "ANYBODY_PATH_MYFILES" => "your AnyBody files folder under Documents",
        _ => return None,
    })
}

/// The path macros set from the main file: a setting cannot be the cure when these fail.
fn set_from_main_file(name: &str) -> bool {
    matches!(name, "ANYBODY_PATH_MAINFILEDIR" | "ANYBODY_PATH_MAINFILE")
}

/// The `<NAME>` path macros written in `text`, in order.
fn path_macros_in(text: &str) -> Vec<&str> {
    let mut names = Vec::new();
    let mut rest = text;
    while let Some(open) = rest.find('<') {
        let after = &rest[open + 1..];
        let Some(close) = after.find('>') else {
            break;
        };
        let name = &after[..close];
        let valid = !name.is_empty()
            && name
                .bytes()
                .all(|byte| byte.is_ascii_alphanumeric() || byte == b'_');
        if valid && !names.contains(&name) {
            names.push(name);
        }
        rest = &after[close + 1..];
    }
    names
}

/// ` (NAME is usually FOLDER)` for a well-known path macro, else nothing.
fn usually(name: &str) -> String {
    usual_folder(name)
        .map(|folder| format!(" ({name} is usually {folder})"))
        .unwrap_or_default()
}

/// The editor hint for `name`: how to set it, and what it usually names.
fn hint_for(name: &str) -> String {
    format!(
        "In the editor, set \"anyscript.pathMacros\": {{\"{name}\": \"<dir>\"}}{}",
        usually(name)
    )
}

/// The path macros a finding with `code` and `message` asks the user to set: the unknown one of
/// `unknown-path-macro`, the `ANYBODY_PATH_...` ones of an include that was not found.
fn macros_to_set<'m>(code: &str, message: &'m str) -> Vec<&'m str> {
    match code {
        "unknown-path-macro" => path_macros_in(message).into_iter().take(1).collect(),
        "include-not-found" => path_macros_in(message)
            .into_iter()
            .filter(|name| name.starts_with("ANYBODY_PATH_") && !set_from_main_file(name))
            .collect(),
        _ => Vec::new(),
    }
}

/// The diagnostic's message as the editor shows it: the engine's text, then, for a path macro
/// the model needs and the editor may set, how to set it.
pub fn editor_message(d: &Diagnostic) -> String {
    let names = macros_to_set(d.code, &d.message);
    if names.is_empty() {
        return d.message.clone();
    }
    let hints: Vec<String> = names.iter().map(|name| hint_for(name)).collect();
    format!("{}\n{}.", d.message, hints.join(".\n"))
}

/// For `lsp-check`: how to give the path macros a finding needs on the command line, or `None`.
pub fn command_line_help(code: &str, message: &str) -> Option<String> {
    let names = macros_to_set(code, message);
    if names.is_empty() {
        return None;
    }
    let hints: Vec<String> = names
        .iter()
        .map(|name| format!("pass -p {name}=<dir>{}", usually(name)))
        .collect();
    Some(hints.join("; "))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn diagnostic(code: &'static str, message: &str) -> Diagnostic {
        Diagnostic::error(engine::source::FileId(0), 0..1, code, message.to_owned())
    }

    #[test]
    fn an_unknown_path_macro_says_how_to_set_it() {
        let d = diagnostic(
            "unknown-path-macro",
            "Unknown path name <ANYBODY_PATH_AMMR>: no #path defines it",
        );
        let message = editor_message(&d);
        assert!(message.starts_with(&d.message), "{message}");
        assert!(
            message.contains("set \"anyscript.pathMacros\": {\"ANYBODY_PATH_AMMR\": \"<dir>\"}"),
            "{message}"
        );
        assert!(message.contains("the AMMR folder"), "{message}");
    }

    #[test]
    fn a_missing_include_under_an_anybody_path_says_how_to_set_it() {
        let d = diagnostic(
            "include-not-found",
            "Cannot open file : <ANYBODY_PATH_INSTALLDIR>/AMMR/libdef.any",
        );
        let message = editor_message(&d);
        assert!(
            message.contains("\"ANYBODY_PATH_INSTALLDIR\": \"<dir>\""),
            "{message}"
        );
        assert!(message.contains("installation folder"), "{message}");
    }

    #[test]
    fn other_messages_are_left_as_they_are() {
        for (code, text) in [
            ("include-not-found", "Cannot open file : Model/Missing.any"),
            (
                "include-not-found",
                "Cannot open file : <ANYBODY_PATH_MAINFILEDIR>/x.any",
            ),
            ("include-not-found", "Cannot open file : <MY_DIR>/x.any"),
            ("unresolved-object", "Unresolved object <ANYBODY_PATH_AMMR>"),
        ] {
            assert_eq!(editor_message(&diagnostic(code, text)), text);
        }
    }

    #[test]
    fn the_command_line_help_names_the_option() {
        let help = command_line_help(
            "unknown-path-macro",
            "Unknown path name <ANYBODY_PATH_BODY>: no #path defines it",
        );
        assert_eq!(
            help.as_deref(),
            Some(
                "pass -p ANYBODY_PATH_BODY=<dir> (ANYBODY_PATH_BODY is usually the human body \
                 model of the AMMR (<AMMR>/Body/AAUHuman))"
            )
        );
        assert_eq!(
            command_line_help("include-not-found", "Cannot open file : x.any"),
            None
        );
    }

    #[test]
    fn a_custom_macro_gets_the_setting_without_a_folder() {
        let d = diagnostic(
            "unknown-path-macro",
            "Unknown path name <DATA_DIR>: no #path defines it",
        );
        let message = editor_message(&d);
        assert!(message.contains("{\"DATA_DIR\": \"<dir>\"}"), "{message}");
        assert!(!message.contains("usually"), "{message}");
    }
}
