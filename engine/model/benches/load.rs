//! Loading a full-body model: AMMR's `Application/Examples/StandingModel` analysed cold
//! (preprocess, unit parse, model, resolution, checks), and each phase on its own.
//!
//! The model is licensed and not in the repository: set `ANYSCRIPT_CORPUS` to a folder that
//! holds the model repository as `AnyBody+ammr/`. Without it the benchmark says so
//! and measures nothing. Run with `ANYSCRIPT_CORPUS=... cargo bench -p anyscript-model --bench load`.

// The binaries (`anyscript-lsp`, `lsp-check`) allocate with mimalloc; so does this benchmark.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

use std::hint::black_box;
use std::sync::Arc;
use std::time::Duration;

use anyscript_model::analysis::{AnalysisOptions, analyze, analyze_after};
use anyscript_syntax::source::{FileProvider, MemoryFiles, normalize_path};
use criterion::{Criterion, criterion_group, criterion_main};

/// Reads the corpus from disk once, into memory: the benchmark measures the engine, not the disk.
fn load_tree(root: &std::path::Path, files: &mut MemoryFiles) {
    let Ok(entries) = std::fs::read_dir(root) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_dir() {
            load_tree(&path, files);
        } else if path
            .extension()
            .is_some_and(|ext| ext.eq_ignore_ascii_case("any"))
            && let Ok(bytes) = std::fs::read(&path)
        {
            let text = anyscript_syntax::text::decode(&bytes);
            files.insert(&normalize_path(&path.display().to_string()), &text);
        }
    }
}

fn standing_model(c: &mut Criterion) {
    let Ok(corpus) = std::env::var("ANYSCRIPT_CORPUS") else {
        eprintln!(
            "ANYSCRIPT_CORPUS is not set: the StandingModel benchmark needs AnyBody/ammr and is skipped"
        );
        return;
    };
    let ammr = std::path::Path::new(&corpus).join("AnyBody+ammr");
    let mut files = MemoryFiles::new();
    load_tree(&ammr, &mut files);
    let main = normalize_path(
        &ammr
            .join("Application/Examples/StandingModel/StandingModel.main.any")
            .display()
            .to_string(),
    );
    let provider: Arc<dyn FileProvider> = Arc::new(files);
    let options = AnalysisOptions::default();
    let first = analyze(provider.as_ref(), &main, &options);
    // The edited model: one number changed in one body file of the model.
    let (edited_files, edited_path) = edit_one_number(&files_snapshot(&first), &first);
    eprintln!(
        "StandingModel: {} files, {:.1} MB unit, {} objects, {} errors, {} warnings",
        first.real_files().count(),
        first.unit.text.len() as f64 / 1e6,
        first.model.objects().len(),
        first.error_count(),
        first.warning_count()
    );

    let mut group = c.benchmark_group("standing_model");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(8));
    group.bench_function("analyze", |b| {
        b.iter(|| black_box(analyze(provider.as_ref(), &main, &options)))
    });
    let unit =
        anyscript_model::preprocess::preprocess(provider.as_ref(), &main, &options.preprocess);
    group.bench_function("preprocess", |b| {
        b.iter(|| {
            black_box(anyscript_model::preprocess::preprocess(
                provider.as_ref(),
                &main,
                &options.preprocess,
            ))
        })
    });
    group.bench_function("unit_parse", |b| {
        b.iter(|| black_box(anyscript_syntax::parse::parse(&unit.text)))
    });
    let tree = anyscript_syntax::parse::parse(&unit.text);
    let catalog = anyscript_model::catalog::catalog();
    group.bench_function("model", |b| {
        b.iter(|| {
            black_box(anyscript_model::model::Model::build(
                &tree, &unit.text, catalog,
            ))
        })
    });
    let model = anyscript_model::model::Model::build(&tree, &unit.text, catalog);
    group.bench_function("checks", |b| {
        b.iter(|| black_box(anyscript_model::check::check(&unit, &tree, &model, catalog)))
    });
    let edited: Arc<dyn FileProvider> = Arc::new(edited_files);
    let again = analyze_after(edited.as_ref(), &main, &options, Some(&first));
    eprintln!(
        "re-analysis edits {edited_path}: {:?}, {} errors",
        again.reuse(),
        again.error_count()
    );
    group.bench_function("reanalyze_after_one_edit", |b| {
        b.iter(|| {
            black_box(analyze_after(
                edited.as_ref(),
                &main,
                &options,
                Some(&first),
            ))
        })
    });
    group.finish();
}

/// Every file of an analysis, as an in-memory tree.
fn files_snapshot(analysis: &anyscript_model::analysis::Analysis) -> Vec<(String, String)> {
    analysis
        .real_files()
        .map(|file| (file.path.clone(), file.text.to_string()))
        .collect()
}

/// The model's files with one digit of one `sRel` in a body file changed.
fn edit_one_number(
    files: &[(String, String)],
    analysis: &anyscript_model::analysis::Analysis,
) -> (MemoryFiles, String) {
    let mut memory = MemoryFiles::new();
    let mut edited = String::new();
    for (path, text) in files {
        let mut text = text.clone();
        if edited.is_empty()
            && path.contains("/Body/")
            && let Some(at) = text.find("sRel = {")
            && let Some(digit) = text[at..].find(|c: char| c.is_ascii_digit())
        {
            let index = at + digit;
            let old = text.as_bytes()[index];
            let new = if old == b'9' { "8" } else { "9" };
            text.replace_range(index..index + 1, new);
            edited = path.clone();
        }
        memory.insert(path, &text);
    }
    let _ = analysis;
    (memory, edited)
}

criterion_group!(benches, standing_model);
criterion_main!(benches);
