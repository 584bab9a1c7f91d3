//! The server's URIs and paths: any string read as a `file:` URI in both path styles, and the
//! URI of the path it names read back to the same path (the same by the style's rules: a
//! URI spells a UNC server in lower case, and Windows folds case).
#![no_main]

use anyscript_lsp::uri::{file_uri_of_path, path_of_file_uri};
use engine::source::PathStyle;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    for style in [PathStyle::Posix, PathStyle::Windows] {
        // A name with control characters (an escaped NUL, say) is no file's name, and the
        // normalisation trims them: such URIs are left out, as such paths are below. So are
        // paths that end in blanks (`/a/..%20%20`): a path's surrounding blanks are no part
        // of it, so its last name reads `..` once the path is normalised.
        if let Some(path) = path_of_file_uri(&text, style)
            && !path.chars().any(char::is_control)
            && path.trim() == path
            && let Some(uri) = file_uri_of_path(&path, style)
        {
            let back = path_of_file_uri(&uri, style);
            assert!(
                back.as_deref()
                    .is_some_and(|back| style.same_name(back, &path)),
                "{uri} names {back:?}, not {path} ({style:?})"
            );
        }
        // A path, too, gives a URI that names it. Only a path rooted in the style, though: on
        // Posix a drive path (`C:/x`, from a model written on Windows) has a URI, but that
        // URI names the ordinary path `/c:/x` (docs/contracts.md §5.6).
        let rooted = match style {
            PathStyle::Posix => text.trim().starts_with(['/', '\\']),
            PathStyle::Windows => true,
        };
        // A path's surrounding blanks are no part of it (normalize_path_in trims them), but
        // a URI can carry them escaped; such names are left out.
        let rooted = rooted && !text.chars().any(|c| c.is_whitespace() || c.is_control());
        if rooted
            && let Some(uri) = file_uri_of_path(&text, style)
            && let Some(path) = path_of_file_uri(&uri, style)
        {
            assert_eq!(
                file_uri_of_path(&path, style).as_deref(),
                Some(uri.as_str()),
                "the path of {uri} gives another URI ({style:?})"
            );
        }
    }
});
