//! The colour picker: `textDocument/documentColor` and `textDocument/colorPresentation` over
//! [`engine::ide::colors`]. Colours come from the model, so they are answered from the analysis
//! of the document as the editor has it: a request that arrives while that analysis is still
//! running, or before the first one, waits for it a little (an editor asks for colours once
//! after opening or editing a file, and not again when the analysis lands); a document that no
//! model holds gets none after that wait.

use std::sync::{Arc, Mutex};
use std::time::Duration;

use engine::analysis::Analysis;
use engine::ide::colors::{self, Color};
use engine::source::FileId;
use tower_lsp_server::ls_types::{
    self as lsp, ColorInformation, ColorPresentation, ColorPresentationParams, DocumentColorParams,
    TextEdit, Uri,
};

use super::documents::path_of_uri;
use super::text::{self, Encoding};
use super::{State, lock};

/// How often, and how many times, a request looks again for an analysis of the current text.
const WAIT_STEP: Duration = Duration::from_millis(50);
const WAIT_STEPS: usize = 200;

/// The analysis holding `uri` if it read the text the editor has, with the file and the
/// position encoding. `Err(())` while the analysis lags behind the editor's text, and while an
/// open document has no analysis yet (an editor asks for colours as soon as it opens a file,
/// before the first analysis of its model is done).
fn current(state: &State, uri: &Uri) -> Result<Option<(Arc<Analysis>, FileId, Encoding)>, ()> {
    let Some(path) = path_of_uri(uri) else {
        return Ok(None);
    };
    let Some(analysis) = state.analysis_of(&path) else {
        // Worth waiting for only while a model that may hold the document is being analysed:
        // a file of no model must not hold a request slot for long.
        let Some(doc) = state.documents.get(&path) else {
            return Ok(None);
        };
        let candidates = super::Backend::mains_for(state, &path, &doc.text());
        // Scheduled (it has a generation) and not done: a main that nothing scheduled (one
        // discovered after the document was opened) is no reason to wait.
        let pending = candidates
            .iter()
            .any(|main| state.generation.contains_key(main) && !state.models.contains_key(main));
        return if pending { Err(()) } else { Ok(None) };
    };
    let Some(file) = analysis.unit.file_by_path(&path) else {
        return Ok(None);
    };
    if let Some(doc) = state.documents.get(&path)
        && *doc.shared_text() != *analysis.file(file).text
    {
        return Err(());
    }
    Ok(Some((analysis, file, state.encoding())))
}

/// [`current`], waiting up to [`WAIT_STEPS`] × [`WAIT_STEP`] for the analysis to catch up.
pub(super) async fn current_waiting(
    state: &Mutex<State>,
    uri: &Uri,
) -> Option<(Arc<Analysis>, FileId, Encoding)> {
    for _ in 0..WAIT_STEPS {
        let found = current(&lock(state), uri);
        match found {
            Ok(found) => return found,
            Err(()) => tokio::time::sleep(WAIT_STEP).await,
        }
    }
    None
}

fn lsp_range(analysis: &Analysis, file: FileId, color: &Color, encoding: Encoding) -> lsp::Range {
    let source = analysis.file(file);
    text::text_range(&source.text, &source.lines, color.range.clone(), encoding)
}

/// `textDocument/documentColor`: the colours of the `RGB` values of the document.
pub async fn document_colors(
    state: &Mutex<State>,
    params: &DocumentColorParams,
) -> Vec<ColorInformation> {
    let Some((analysis, file, encoding)) = current_waiting(state, &params.text_document.uri).await
    else {
        return Vec::new();
    };
    colors::document_colors(&analysis, file)
        .iter()
        .map(|color| ColorInformation {
            range: lsp_range(&analysis, file, color, encoding),
            color: lsp::Color {
                red: color.rgb[0] as f32,
                green: color.rgb[1] as f32,
                blue: color.rgb[2] as f32,
                alpha: 1.0,
            },
        })
        .collect()
}

/// `textDocument/colorPresentation`: `{r, g, b}` for the picked colour. Only a value written as
/// three numeric literals is replaced. For an expression or a reference the presentation's edit
/// writes the value's own text back (LSP clients apply the label when a presentation has no
/// edit): turning `.Colors.Bone` into numbers would cut the model's link to a shared colour and
/// change what the model means, so the picker only shows such a colour.
pub async fn color_presentations(
    state: &Mutex<State>,
    params: &ColorPresentationParams,
) -> Vec<ColorPresentation> {
    let rgb = [
        f64::from(params.color.red),
        f64::from(params.color.green),
        f64::from(params.color.blue),
    ];
    let label = colors::color_text(rgb);
    let Some((analysis, file, encoding)) = current_waiting(state, &params.text_document.uri).await
    else {
        return Vec::new();
    };
    let found = colors::document_colors(&analysis, file)
        .into_iter()
        .find(|color| lsp_range(&analysis, file, color, encoding) == params.range);
    let Some(color) = found else {
        return Vec::new();
    };
    if color.editable {
        return vec![ColorPresentation {
            text_edit: Some(TextEdit::new(params.range, label.clone())),
            label,
            additional_text_edits: None,
        }];
    }
    let written = analysis.file(file).text[color.range.clone()].to_owned();
    vec![ColorPresentation {
        label: format!(
            "{} (computed by the model: edit the value itself)",
            colors::color_text(color.rgb)
        ),
        text_edit: Some(TextEdit::new(params.range, written)),
        additional_text_edits: None,
    }]
}
