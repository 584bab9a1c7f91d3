//! What an editor user can do about a diagnostic that the engine words for every front end.
//!
//! A model whose include needs a path macro the editor did not set (AnyBody sets
//! `ANYBODY_PATH_INSTALLDIR` itself; AMMR models expect `ANYBODY_PATH_AMMR` and the folders under
//! it) fails with the engine's `unknown-path-macro` or `include-not-found`. `lsp-check` users
//! pass `-p NAME=DIR`; in the editor the same comes from the `anyscript.pathMacros` setting, so
//! the server's copy of the message says so, and where the macro is one AnyBody or AMMR defines,
//! which folder it usually names.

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

/// The editor hint for `name`: how to set it, and what it usually names.
fn hint_for(name: &str) -> String {
    let mut hint =
        format!("In the editor, set \"anyscript.pathMacros\": {{\"{name}\": \"<dir>\"}}");
    if let Some(folder) = usual_folder(name) {
        hint.push_str(&format!(" ({name} is usually {folder})"));
    }
    hint
}

/// The diagnostic's message as the editor shows it: the engine's text, then, for a path macro
/// the model needs and the editor may set, how to set it.
pub fn editor_message(d: &Diagnostic) -> String {
    let names: Vec<&str> = match d.code {
        "unknown-path-macro" => path_macros_in(&d.message).into_iter().take(1).collect(),
        "include-not-found" => path_macros_in(&d.message)
            .into_iter()
            .filter(|name| name.starts_with("ANYBODY_PATH_") && !set_from_main_file(name))
            .collect(),
        _ => Vec::new(),
    };
    if names.is_empty() {
        return d.message.clone();
    }
    let hints: Vec<String> = names.iter().map(|name| hint_for(name)).collect();
    format!("{}\n{}.", d.message, hints.join(".\n"))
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
