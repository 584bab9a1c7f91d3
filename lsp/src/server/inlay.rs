//! Inlay hints (`textDocument/inlayHint`, docs/contracts.md §5.4): what the last runs of a
//! model's studies found, at the lines they concern: at each driver the range of its values,
//! at each muscle its peak activity and force, at each joint its peak reaction, at each study
//! its largest muscle activity and the step where it occurs. Made from the output series the
//! runs kept (the ones `anyscript.studyOutput` answers), so a hint and the series agree.

use std::collections::HashSet;
use std::sync::Arc;

use engine::analysis::Analysis;
use engine::catalog::catalog;
use engine::mech::{self, RunResult, Series};
use tower_lsp_server::ls_types::*;

use super::documents::path_of_uri;
use super::{State, studies, text};

/// Whether the client takes `workspace/inlayHint/refresh`.
pub fn refresh_support(capabilities: &ClientCapabilities) -> bool {
    capabilities
        .workspace
        .as_ref()
        .and_then(|workspace| workspace.inlay_hint.as_ref())
        .and_then(|hints| hints.refresh_support)
        .unwrap_or(false)
}

/// Asks the client for the hints again after a run changed what they show.
pub async fn refresh(client: &tower_lsp_server::Client, state: &std::sync::Mutex<State>) {
    if super::lock(state).inlay_hint_refresh {
        let _ = client.inlay_hint_refresh().await;
    }
}

/// `textDocument/inlayHint`: the hints of the document within the asked range, `None` when
/// the setting `anyscript.inlayHints.enabled` is off or no model holds the document.
///
/// Answered from the analysis of the text the editor has (waiting for it a little, as the
/// colours do): each hint is placed at its object's declaration in that analysis, found by the
/// object's name, so a hint follows its object when lines move above it and goes when the
/// object goes. A hint from a run on an earlier text of the model is marked stale.
pub async fn inlay_hints(
    state: &std::sync::Mutex<State>,
    params: &InlayHintParams,
) -> Option<Vec<InlayHint>> {
    if super::lock(state).settings.hide_inlay_hints {
        return None;
    }
    let (analysis, _, _) = super::colors::current_waiting(state, &params.text_document.uri).await?;
    let state = super::lock(state);
    let path = path_of_uri(&params.text_document.uri)?;
    let main = state.mains_of_file.get(&path)?.iter().find(|main| {
        state
            .models
            .get(*main)
            .is_some_and(|entry| Arc::ptr_eq(&entry.analysis, &analysis))
    })?;
    let mut results: Vec<(&str, &RunResult, bool)> = studies::last_runs(&state, main, &analysis)
        .map(|(operation, result, stale)| (operation, result.as_ref(), stale))
        .collect();
    // An inverse dynamics holds everything a kinematics does and more: it speaks first; a
    // run of the current text speaks before a stale one.
    results.sort_by_key(|(operation, _, stale)| {
        (*stale, !operation.ends_with(".InverseDynamics"), *operation)
    });
    let mut seen = HashSet::new();
    let mut hints = Vec::new();
    for (operation, result, stale) in results {
        let study = operation
            .rsplit_once('.')
            .map_or(operation, |(study, _)| study);
        let place =
            |object: &str, label: String| hint_at(&state, &analysis, &path, object, label, stale);
        if seen.insert(format!("study {study}"))
            && let Some(label) = study_label(result, study)
        {
            hints.extend(place(study, label));
        }
        for (name, series) in result.series.iter() {
            let Some((object, label)) = object_label(&analysis, result, name, series) else {
                continue;
            };
            if seen.insert(object.clone()) {
                hints.extend(place(&object, label));
            }
        }
    }
    hints.retain(|hint| {
        let position = hint.position;
        position >= params.range.start && position <= params.range.end
    });
    Some(hints)
}

/// The label of the object a series is an output of, if that object gets one: a driver by
/// its `Pos`, a muscle by its `Activity` (and `Fm`), a joint by its reaction.
fn object_label(
    analysis: &Analysis,
    result: &RunResult,
    name: &str,
    series: &Series,
) -> Option<(String, String)> {
    let class_of = |object: &str| {
        let id = mech::find_object(&analysis.model, catalog(), object)?;
        Some(analysis.model.object(id).class.clone())
    };
    let is = |object: &str, ancestors: &[&str]| {
        class_of(object).is_some_and(|class| {
            ancestors
                .iter()
                .any(|ancestor| catalog().is_subclass_of(&class, ancestor))
        })
    };
    if let Some(object) = name.strip_suffix(".Pos")
        && is(object, &["AnyKinEqDriver", "AnyKinDriver"])
    {
        let ranges: Vec<String> = component_ranges(series)?
            .into_iter()
            .map(|(low, high)| format!("[{}, {}]", number(low), number(high)))
            .collect();
        return Some((object.to_owned(), format!("Pos ∈ {}", ranges.join(" "))));
    }
    if let Some(object) = name.strip_suffix(".Activity")
        && is(object, &["AnyMuscle"])
    {
        let (activity, _) = peak(series)?;
        let mut label = format!("peak activity {}", number(activity));
        if let Some((force, _)) = result.series.get(&format!("{object}.Fm")).and_then(peak) {
            label.push_str(&format!(" · peak force {}", number(force)));
        }
        return Some((object.to_owned(), label));
    }
    let joint = name
        .strip_suffix(".Constraints.Reaction.Fout")
        .or_else(|| name.strip_suffix(".Reaction.Fout"))?;
    if !is(joint, &["AnyJoint"]) {
        return None;
    }
    let (reaction, _) = peak_magnitude(series)?;
    Some((
        joint.to_owned(),
        format!("peak reaction {}", number(reaction)),
    ))
}

/// `max muscle activity 0.42 at step 37 (t = 0.36)`, from the study's `MaxMuscleActivity`.
fn study_label(result: &RunResult, study: &str) -> Option<String> {
    let series = result.series.get(&format!("{study}.MaxMuscleActivity"))?;
    let (activity, step) = peak(series)?;
    let t = result
        .series
        .get("t")
        .and_then(|t| t.values()?.get(step).copied());
    Some(match t {
        Some(t) => format!(
            "max muscle activity {} at step {step} (t = {})",
            number(activity),
            number(t)
        ),
        None => format!("max muscle activity {} at step {step}", number(activity)),
    })
}

/// What a stale hint's label ends with.
const STALE: &str = " (stale)";

/// The hint `label` after the name of `object`'s declaration, if it is declared in `path`;
/// marked when it is `stale`.
fn hint_at(
    state: &State,
    analysis: &Analysis,
    path: &str,
    object: &str,
    label: String,
    stale: bool,
) -> Option<InlayHint> {
    let id = mech::find_object(&analysis.model, catalog(), object)?;
    let range = analysis.model.object(id).name_range.clone()?;
    let location = analysis
        .unit
        .source_location(range.start as usize..range.end as usize)?;
    let file = analysis.file(location.file);
    if file.path != path {
        return None;
    }
    let range = text::text_range(&file.text, &file.lines, location.range, state.encoding());
    let (label, tooltip) = if stale {
        (
            format!("{label}{STALE}"),
            "from a run of the study before the last edit of the model: the values may have \
             changed (the next run replaces them)",
        )
    } else {
        (
            label,
            "from the last run of the study (anyscript.studyOutput has the series)",
        )
    };
    Some(InlayHint {
        position: range.end,
        label: InlayHintLabel::String(label),
        kind: None,
        text_edits: None,
        tooltip: Some(InlayHintTooltip::String(tooltip.to_owned())),
        padding_left: Some(true),
        padding_right: None,
        data: None,
    })
}

/// The number of values in each step of `series`, and its flat values.
fn flat(series: &Series) -> Option<(usize, &[f64])> {
    let values = series.values()?;
    let steps = series.len();
    if steps == 0 || values.is_empty() || values.len() % steps != 0 {
        return None;
    }
    Some((values.len() / steps, values))
}

/// Per component of the rows of `series`, its smallest and largest value.
fn component_ranges(series: &Series) -> Option<Vec<(f64, f64)>> {
    let (width, values) = flat(series)?;
    let mut ranges = vec![(f64::INFINITY, f64::NEG_INFINITY); width];
    for row in values.chunks(width) {
        for (range, value) in ranges.iter_mut().zip(row) {
            range.0 = range.0.min(*value);
            range.1 = range.1.max(*value);
        }
    }
    Some(ranges)
}

/// The largest value of a scalar series and its step.
fn peak(series: &Series) -> Option<(f64, usize)> {
    let (width, values) = flat(series)?;
    values
        .iter()
        .enumerate()
        .filter(|(_, value)| value.is_finite())
        .max_by(|a, b| a.1.total_cmp(b.1))
        .map(|(index, value)| (*value, index / width))
}

/// The largest magnitude of the rows of a vector series and its step.
fn peak_magnitude(series: &Series) -> Option<(f64, usize)> {
    let (width, values) = flat(series)?;
    values
        .chunks(width)
        .map(|row| row.iter().map(|x| x * x).sum::<f64>().sqrt())
        .enumerate()
        .filter(|(_, magnitude)| magnitude.is_finite())
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(step, magnitude)| (magnitude, step))
}

/// A value as a hint shows it: four significant digits at most, no trailing zeros.
fn number(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let digits = (3 - x.abs().log10().floor() as i32).clamp(0, 6) as usize;
    let text = format!("{x:.digits$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        text
    }
}

#[cfg(test)]
mod tests {
    use super::number;

    #[test]
    fn numbers_keep_four_significant_digits() {
        assert_eq!(number(0.123456), "0.1235");
        assert_eq!(number(1234.6), "1235");
        assert_eq!(number(-1.5), "-1.5");
        assert_eq!(number(0.0), "0");
    }
}
