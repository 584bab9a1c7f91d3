//! The three kinds of edit a user makes while typing, as text changes of one file: shared by the
//! `profile` example and the `front_end` benchmark so that both measure the same edits.

/// What an edit changes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EditKind {
    /// A character typed at the end of a comment line: no token changes.
    Comment,
    /// One digit of a number changed: one value changes, and no offset moves.
    Value,
    /// A digit typed into a number: one value changes and every offset after it moves.
    Digit,
    /// A new variable declared after a statement: the model gains an object.
    Structural,
}

impl EditKind {
    /// Every kind, in the order the figures list them.
    pub const ALL: [EditKind; 4] = [
        EditKind::Comment,
        EditKind::Value,
        EditKind::Digit,
        EditKind::Structural,
    ];

    /// The kind's name in the figures.
    pub fn name(self) -> &'static str {
        match self {
            EditKind::Comment => "comment",
            EditKind::Value => "value",
            EditKind::Digit => "digit",
            EditKind::Structural => "structural",
        }
    }
}

/// `text` with an edit of `kind` near the first `anchor` (a statement that holds a number), or
/// `None` when the text has no such place.
pub fn edited(text: &str, anchor: &str, kind: EditKind) -> Option<String> {
    let at = text.find(anchor)?;
    let mut text = text.to_owned();
    match kind {
        EditKind::Comment => {
            // The end of the first line that is a comment of its own: typing there changes no
            // token, whatever the line holds.
            let mut offset = 0;
            let line_end = text.split_inclusive('\n').find_map(|line| {
                let start = offset;
                offset += line.len();
                line.trim_start()
                    .starts_with("//")
                    .then(|| start + line.trim_end().len())
            })?;
            text.insert(line_end, 'x');
        }
        EditKind::Value => {
            let digit = at + text[at..].find(|c: char| c.is_ascii_digit())?;
            let new = if text.as_bytes()[digit] == b'9' {
                "8"
            } else {
                "9"
            };
            text.replace_range(digit..digit + 1, new);
        }
        EditKind::Digit => {
            let digit = at + text[at..].find(|c: char| c.is_ascii_digit())?;
            text.insert(digit + 1, '1');
        }
        EditKind::Structural => {
            let end = at + text[at..].find(';')? + 1;
            text.insert_str(end, "\nAnyVar ProfileProbe = 1;");
        }
    }
    Some(text)
}
