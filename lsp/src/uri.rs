//! `file:` URIs and the engine's paths, both ways, by the rules of a [`PathStyle`]
//! (docs/contracts.md §5, "Paths and URIs"). Pure functions: the server calls them with the host's
//! style, the tests with either.
//!
//! - A URI's path is percent-decoded (as UTF-8) and normalised by the style's rules; a query or
//!   fragment is no part of the file's name. `file:///c%3A/x`, `file:///C:/x` and
//!   `file:///c:/x` are one Windows path, `C:/x`. A URI with a host names a UNC path in the
//!   Windows style (`file://server/share/x` is `//server/share/x`) and no local file in the
//!   Posix style.
//! - The URI of a path is spelled as VS Code spells it: every byte but ASCII letters, digits,
//!   `-._~` and the separator `/` percent-encoded (UTF-8), a drive letter in lower case with its
//!   colon encoded (`file:///c%3A/x`), a UNC server as the URI's host (in lower case).

use engine::source::{PathStyle, normalize_path_in};

/// The engine path that a `file:` URI names, or `None` if it names no file in `style` (another
/// scheme, no path, a host in the Posix style).
pub fn path_of_file_uri(uri: &str, style: PathStyle) -> Option<String> {
    let scheme_end = uri.find(':')?;
    if !uri[..scheme_end].eq_ignore_ascii_case("file") {
        return None;
    }
    let rest = &uri[scheme_end + 1..];
    // The query and the fragment are not part of the path; a `#` or `?` in a file name comes
    // percent-encoded.
    let rest = &rest[..rest.find(['?', '#']).unwrap_or(rest.len())];
    let (host, path) = match rest.strip_prefix("//") {
        Some(after) => {
            let end = after.find('/').unwrap_or(after.len());
            (&after[..end], &after[end..])
        }
        None => ("", rest),
    };
    let path = percent_decode(path);
    let host = percent_decode(host);
    if path.is_empty() && host.is_empty() {
        return None;
    }
    if !host.is_empty() && !host.eq_ignore_ascii_case("localhost") {
        return match style {
            PathStyle::Windows => Some(normalize_path_in(&format!("//{host}{path}"), style)),
            PathStyle::Posix => None,
        };
    }
    if !path.starts_with('/') {
        return None;
    }
    Some(normalize_path_in(&path, style))
}

/// The `file:` URI of an absolute engine path, in VS Code's spelling; `None` for a relative or
/// virtual path (`<define X>`), which no URI names.
pub fn file_uri_of_path(path: &str, style: PathStyle) -> Option<String> {
    let path = normalize_path_in(path, style);
    let bytes = path.as_bytes();
    let mut uri = String::from("file://");
    if style == PathStyle::Windows
        && let Some(unc) = path.strip_prefix("//")
    {
        let (server, rest) = unc.split_at(unc.find('/').unwrap_or(unc.len()));
        percent_encode_into(&server.to_lowercase(), &mut uri);
        percent_encode_into(if rest.is_empty() { "/" } else { rest }, &mut uri);
        return Some(uri);
    }
    if bytes.len() >= 2 && bytes[0].is_ascii_alphabetic() && bytes[1] == b':' {
        uri.push('/');
        uri.push(char::from(bytes[0].to_ascii_lowercase()));
        uri.push_str("%3A");
        let rest = &path[2..];
        percent_encode_into(if rest.is_empty() { "/" } else { rest }, &mut uri);
        return Some(uri);
    }
    if !path.starts_with('/') {
        return None;
    }
    percent_encode_into(&path, &mut uri);
    Some(uri)
}

/// Appends `text` to `out` with every byte but the unreserved ones and `/` percent-encoded.
pub fn percent_encode_into(text: &str, out: &mut String) {
    for byte in text.bytes() {
        if byte.is_ascii_alphanumeric() || matches!(byte, b'-' | b'.' | b'_' | b'~' | b'/') {
            out.push(char::from(byte));
        } else {
            out.push_str(&format!("%{byte:02X}"));
        }
    }
}

/// `text` with its `%XX` escapes decoded; the bytes are read as UTF-8, an invalid sequence
/// replaced (a URI from a client that escaped Latin-1 still names some file, not none). A `%`
/// not followed by two hex digits stays as it is.
fn percent_decode(text: &str) -> String {
    let bytes = text.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut index = 0;
    while index < bytes.len() {
        let escaped = (bytes[index] == b'%')
            .then(|| {
                Some((
                    hex_value(*bytes.get(index + 1)?)?,
                    hex_value(*bytes.get(index + 2)?)?,
                ))
            })
            .flatten();
        match escaped {
            Some((high, low)) => {
                out.push(high << 4 | low);
                index += 3;
            }
            None => {
                out.push(bytes[index]);
                index += 1;
            }
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

fn hex_value(byte: u8) -> Option<u8> {
    char::from(byte)
        .to_digit(16)
        .and_then(|digit| u8::try_from(digit).ok())
}

#[cfg(test)]
mod tests {
    use super::*;

    const WIN: PathStyle = PathStyle::Windows;
    const POSIX: PathStyle = PathStyle::Posix;

    #[test]
    fn windows_drive_uris_in_every_spelling_name_one_path() {
        for uri in [
            "file:///c%3A/Users/Me/Main.any",
            "file:///C:/Users/Me/Main.any",
            "file:///c:/Users/Me/Main.any",
            "file:///C%3a/Users/Me/Main.any",
            "file://localhost/c%3A/Users/Me/Main.any",
            "FILE:///c%3A/Users/Me/./Main.any",
        ] {
            assert_eq!(
                path_of_file_uri(uri, WIN).as_deref(),
                Some("C:/Users/Me/Main.any"),
                "{uri}"
            );
        }
        assert_eq!(
            file_uri_of_path(r"C:\Users\Me\Main.any", WIN).as_deref(),
            Some("file:///c%3A/Users/Me/Main.any")
        );
        assert_eq!(
            file_uri_of_path("c:", WIN).as_deref(),
            Some("file:///c%3A/")
        );
    }

    #[test]
    fn unc_paths_are_uris_with_a_host_on_windows_only() {
        assert_eq!(
            path_of_file_uri("file://server/share/Model/x.any", WIN).as_deref(),
            Some("//server/share/Model/x.any")
        );
        assert_eq!(
            file_uri_of_path(r"\\Server\share\Model\x y.any", WIN).as_deref(),
            Some("file://server/share/Model/x%20y.any")
        );
        assert_eq!(path_of_file_uri("file://server/share/x.any", POSIX), None);
    }

    #[test]
    fn special_characters_round_trip() {
        let path = "/w/AnyBody+ammr/a b/#1/100%/Bizeps-é-ü/Main.any";
        let uri = file_uri_of_path(path, POSIX).expect("absolute");
        assert_eq!(
            uri,
            "file:///w/AnyBody%2Bammr/a%20b/%231/100%25/Bizeps-%C3%A9-%C3%BC/Main.any"
        );
        assert_eq!(path_of_file_uri(&uri, POSIX).as_deref(), Some(path));
        // Clients that leave `+`, `é` or a space unescaped name the same file.
        assert_eq!(
            path_of_file_uri("file:///w/AnyBody+ammr/Bizeps-é/a b.any", POSIX).as_deref(),
            Some("/w/AnyBody+ammr/Bizeps-é/a b.any")
        );
        let windows = "C:/Users/Jörg/AnyBody+ammr/Main.any";
        let uri = file_uri_of_path(windows, WIN).expect("absolute");
        assert_eq!(uri, "file:///c%3A/Users/J%C3%B6rg/AnyBody%2Bammr/Main.any");
        assert_eq!(path_of_file_uri(&uri, WIN).as_deref(), Some(windows));
    }

    #[test]
    fn a_drive_uri_on_posix_is_a_plain_path() {
        // On Linux no drive exists: the URI's path is a path like any other, with a folder
        // named `c:`.
        assert_eq!(
            path_of_file_uri("file:///c%3A/x/Main.any", POSIX).as_deref(),
            Some("/c:/x/Main.any")
        );
    }

    #[test]
    fn what_names_no_file_is_none_and_nothing_panics() {
        for uri in [
            "untitled:Untitled-1",
            "file:",
            "file://",
            "file:relative/x.any",
            "https://example.com/x.any",
            "",
            "no scheme",
        ] {
            assert_eq!(path_of_file_uri(uri, WIN), None, "{uri}");
            assert_eq!(path_of_file_uri(uri, POSIX), None, "{uri}");
        }
        assert_eq!(
            path_of_file_uri("file:///w/%zz%/%C3(.any?query#frag", POSIX).as_deref(),
            Some("/w/%zz%/\u{FFFD}(.any")
        );
        assert_eq!(file_uri_of_path("Model/x.any", POSIX), None);
        assert_eq!(file_uri_of_path("<define X>", WIN), None);
    }
}
