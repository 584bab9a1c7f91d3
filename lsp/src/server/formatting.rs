//! Document and range formatting: LSP's options to the engine's formatter, its byte edits back
//! to LSP ranges; the `anyscript.format.*` settings override the editor's options. The formatter keeps every token (it checks so itself), so the edits are safe
//! to apply to the open buffer.

use engine::format::{FormatOptions, format_edits, format_range};
use serde_json::Value;
use tower_lsp_server::ls_types::{FormattingOptions, Range, TextEdit};

use super::State;
use super::documents::path_of_uri;
use super::text::{rope_offset, rope_position};

/// `anyscript.format.indentSize` and `anyscript.format.insertSpaces`: when set, they win over
/// the editor's `FormattingOptions` (a team's AnyScript style need not be the editor's default
/// for every language); `null` or absent leaves the editor's.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FormatSettings {
    /// Spaces per indent level.
    pub indent_size: Option<u32>,
    /// Whether to indent with spaces (else tabs).
    pub insert_spaces: Option<bool>,
}

impl FormatSettings {
    /// Reads the settings from the `anyscript` section (nested `format: {...}` as VS Code sends
    /// it, or the flat `"format.indentSize"` keys); values of the wrong type are ignored.
    pub fn from_json(section: &Value) -> FormatSettings {
        FormatSettings {
            indent_size: setting(section, "format", "indentSize")
                .and_then(Value::as_u64)
                .and_then(|size| u32::try_from(size).ok()),
            insert_spaces: setting(section, "format", "insertSpaces").and_then(Value::as_bool),
        }
    }
}

/// `section.group.key`, nested or as a flat dotted key.
pub fn setting<'v>(section: &'v Value, group: &str, key: &str) -> Option<&'v Value> {
    section
        .get(group)
        .and_then(|nested| nested.get(key))
        .or_else(|| section.get(format!("{group}.{key}")))
        .filter(|value| !value.is_null())
}

fn options(lsp: &FormattingOptions, settings: FormatSettings) -> FormatOptions {
    let width = settings.indent_size.unwrap_or(lsp.tab_size);
    let spaces = settings.insert_spaces.unwrap_or(lsp.insert_spaces);
    FormatOptions {
        indent_width: (width as usize).clamp(1, 16),
        use_tabs: !spaces,
    }
}

/// The edits that format an open document, or only the lines of `range`.
pub fn formatting(
    state: &State,
    uri: &tower_lsp_server::ls_types::Uri,
    range: Option<Range>,
    lsp_options: &FormattingOptions,
) -> Option<Vec<TextEdit>> {
    let path = path_of_uri(uri)?;
    let doc = state.documents.get(&path)?;
    let encoding = state.encoding();
    let text = doc.text();
    let options = options(lsp_options, state.settings.format);
    let edits = match range {
        Some(range) => {
            let start = rope_offset(&doc.rope, range.start, encoding);
            let end = rope_offset(&doc.rope, range.end, encoding);
            format_range(&text, start..end, &options)
        }
        None => format_edits(&text, &options),
    };
    Some(
        edits
            .into_iter()
            .map(|edit| TextEdit {
                range: Range::new(
                    rope_position(&doc.rope, edit.range.start, encoding),
                    rope_position(&doc.rope, edit.range.end, encoding),
                ),
                new_text: edit.new_text,
            })
            .collect(),
    )
}
