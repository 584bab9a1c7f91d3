//! Snippet text: escaping for placeholders and choices, and the plain text of a snippet.

/// Escapes text for a snippet placeholder (`${1:...}`).
pub(super) fn escape_placeholder(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        if matches!(c, '\\' | '$' | '}') {
            out.push('\\');
        }
        out.push(c);
    }
    out
}

/// Escapes text for a snippet choice (`${1|a,b|}`).
pub(super) fn escape_choice(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        if matches!(c, '\\' | '$' | '}' | ',' | '|') {
            out.push('\\');
        }
        out.push(c);
    }
    out
}

/// Escapes plain snippet text.
pub(super) fn escape_text(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        if matches!(c, '\\' | '$') {
            out.push('\\');
        }
        out.push(c);
    }
    out
}

/// The text a snippet inserts when the editor cannot do snippets: each placeholder's text
/// (the first choice of a choice), tab stops removed, escapes undone.
pub fn snippet_to_plain(snippet: &str) -> String {
    let chars: Vec<char> = snippet.chars().collect();
    let mut out = String::with_capacity(snippet.len());
    plain_into(&chars, &mut 0, &mut out, false);
    out
}

/// Copies snippet text from `chars[*at..]` into `out` until the end, or with `nested` until
/// the `}` that closes the placeholder being read (consumed).
pub(super) fn plain_into(chars: &[char], at: &mut usize, out: &mut String, nested: bool) {
    while *at < chars.len() {
        let c = chars[*at];
        match c {
            '\\' if *at + 1 < chars.len() => {
                out.push(chars[*at + 1]);
                *at += 2;
            }
            '}' if nested => {
                *at += 1;
                return;
            }
            '$' => {
                *at += 1;
                if chars.get(*at) == Some(&'{') {
                    *at += 1;
                    while chars.get(*at).is_some_and(char::is_ascii_digit) {
                        *at += 1;
                    }
                    match chars.get(*at) {
                        Some(':') => {
                            *at += 1;
                            plain_into(chars, at, out, true);
                        }
                        Some('|') => {
                            *at += 1;
                            let mut first = String::new();
                            let mut in_first = true;
                            while *at < chars.len() {
                                let c = chars[*at];
                                if c == '\\' && *at + 1 < chars.len() {
                                    if in_first {
                                        first.push(chars[*at + 1]);
                                    }
                                    *at += 2;
                                    continue;
                                }
                                *at += 1;
                                match c {
                                    ',' => in_first = false,
                                    '|' => break,
                                    _ if in_first => first.push(c),
                                    _ => {}
                                }
                            }
                            if chars.get(*at) == Some(&'}') {
                                *at += 1;
                            }
                            out.push_str(&first);
                        }
                        _ => {
                            if chars.get(*at) == Some(&'}') {
                                *at += 1;
                            }
                        }
                    }
                } else {
                    while chars.get(*at).is_some_and(char::is_ascii_digit) {
                        *at += 1;
                    }
                }
            }
            _ => {
                out.push(c);
                *at += 1;
            }
        }
    }
}
