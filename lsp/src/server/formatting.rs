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

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn settings_are_read_nested_or_flat_and_null_means_the_editors() {
        let nested =
            FormatSettings::from_json(&json!({"format": {"indentSize": 4, "insertSpaces": false}}));
        assert_eq!(
            nested,
            FormatSettings {
                indent_size: Some(4),
                insert_spaces: Some(false)
            }
        );
        let flat = FormatSettings::from_json(&json!({"format.indentSize": 3}));
        assert_eq!(flat.indent_size, Some(3));
        let unset = FormatSettings::from_json(
            &json!({"format": {"indentSize": null, "insertSpaces": "yes"}}),
        );
        assert_eq!(unset, FormatSettings::default());
        let editor = FormattingOptions {
            tab_size: 2,
            insert_spaces: true,
            ..Default::default()
        };
        let chosen = options(&editor, nested);
        assert_eq!((chosen.indent_width, chosen.use_tabs), (4, true));
        let chosen = options(&editor, unset);
        assert_eq!((chosen.indent_width, chosen.use_tabs), (2, false));
    }
}
