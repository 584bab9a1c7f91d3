//! Document and range formatting: LSP's options to the engine's formatter, its byte edits back
//! to LSP ranges. The formatter keeps every token (it checks so itself), so the edits are safe
//! to apply to the open buffer.

use engine::format::{FormatOptions, format_edits, format_range};
use tower_lsp_server::ls_types::{FormattingOptions, Range, TextEdit};

use super::State;
use super::documents::path_of_uri;
use super::text::{rope_offset, rope_position};

fn options(lsp: &FormattingOptions) -> FormatOptions {
    FormatOptions {
        indent_width: (lsp.tab_size as usize).clamp(1, 16),
        use_tabs: !lsp.insert_spaces,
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
    let options = options(lsp_options);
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
