//! The front end at typing speed, on AMMR's full-body models: the cold load of StandingModel and
//! of the Plug-in-gait FullBody model, each on one thread and on every core (the before and after
//! of the parallel load, in one run); a comment, a value and a structural edit in an
//! application file and in a body file of StandingModel, re-analysed from the previous
//! analysis; and a second main file that includes the same body model.
//!
//! The models are licensed and not in the repository: set `ANYSCRIPT_CORPUS` to a folder that
//! holds the model repository as `AnyBody+ammr/`. Without it the benchmark says so and measures
//! nothing. Run with `ANYSCRIPT_CORPUS=... cargo bench -p anyscript-model --bench front_end`.

// The binaries (`anyscript-lsp`, `lsp-check`) allocate with mimalloc; so does this benchmark.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

#[path = "../../examples/common/edits.rs"]
mod edits;

use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

use anyscript_model::analysis::{Analysis, AnalysisOptions, analyze, analyze_after};
use anyscript_syntax::source::{MemoryFiles, normalize_path};
use criterion::{Criterion, criterion_group, criterion_main};
use edits::{EditKind, edited};

/// StandingModel's main file, under the model repository.
const STANDING: &str = "Application/Examples/StandingModel/StandingModel.Main.any";
/// The gait model from motion capture.
const FULL_BODY: &str = "Application/MocapExamples/Plug-in-gait_Simple/FullBody.main.any";
/// Another application of the same body model.
const SECOND: &str = "Application/Examples/FreePosture/FreePostureFullBodyStatic.Main.any";
/// The application file edited, and the statement edited in it.
const APPLICATION_FILE: (&str, &str) = (
    "Application/Examples/StandingModel/Model/Mannequin.any",
    "GlenohumeralAbduction = 4",
);
/// The body file edited, and the statement edited in it.
const BODY_FILE: (&str, &str) = ("Body/AAUHuman/Trunk/PelvisSeg.any", "sRel = {");

/// Reads the model repository into memory once: the benchmark measures the engine, not the
/// disk. Text files are decoded as the editor decodes them; the rest (C3D, STL) are bytes.
fn load_tree(root: &Path, files: &mut MemoryFiles) {
    let Ok(entries) = std::fs::read_dir(root) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_dir() {
            load_tree(&path, files);
        } else if let Ok(bytes) = std::fs::read(&path) {
            let name = normalize_path(&path.display().to_string());
            let text = path.extension().is_some_and(|ext| {
                ["any", "txt", "csv", "dat", "anyset", "anymcr"]
                    .iter()
                    .any(|known| ext.eq_ignore_ascii_case(known))
            });
            if text {
                files.insert(&name, &anyscript_syntax::text::decode(&bytes));
            } else {
                files.insert_bytes(&name, &bytes);
            }
        }
    }
}

fn front_end(c: &mut Criterion) {
    let Ok(corpus) = std::env::var("ANYSCRIPT_CORPUS") else {
        eprintln!(
            "ANYSCRIPT_CORPUS is not set: the front-end benchmarks need AnyBody+ammr and are skipped"
        );
        return;
    };
    let ammr = Path::new(&corpus).join("AnyBody+ammr");
    if !ammr.is_dir() {
        eprintln!(
            "{} is not a folder: the front-end benchmarks are skipped",
            ammr.display()
        );
        return;
    }
    let path = |relative: &str| normalize_path(&ammr.join(relative).display().to_string());
    let mut files = MemoryFiles::new();
    load_tree(&ammr, &mut files);
    let options = AnalysisOptions::default();
    let one_thread = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a pool of one thread");

    let mut group = c.benchmark_group("cold_load");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(10));
    for (name, main) in [("standing_model", STANDING), ("full_body_gait", FULL_BODY)] {
        let main = path(main);
        describe(name, &analyze(&files, &main, &options));
        group.bench_function(format!("{name}/one_thread"), |b| {
            b.iter(|| one_thread.install(|| black_box(analyze(&files, &main, &options))))
        });
        group.bench_function(format!("{name}/all_cores"), |b| {
            b.iter(|| black_box(analyze(&files, &main, &options)))
        });
    }
    group.finish();

    let standing = path(STANDING);
    let first = analyze(&files, &standing, &options);
    let mut group = c.benchmark_group("edit");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(6));
    for (place, (file, anchor)) in [("application", APPLICATION_FILE), ("body", BODY_FILE)] {
        let file = path(file);
        let Some(source) = first
            .real_files()
            .find(|f| f.path.eq_ignore_ascii_case(&file))
        else {
            eprintln!("{file} is not a file of StandingModel: its edits are skipped");
            continue;
        };
        for kind in EditKind::ALL {
            let Some(text) = edited(&source.text, anchor, kind) else {
                eprintln!("no `{anchor}` in {file}: its edits are skipped");
                continue;
            };
            let mut after = files.clone();
            after.insert(&source.path, &text);
            let again = analyze_after(&after, &standing, &options, Some(&first));
            eprintln!("{place} {} edit: {:?}", kind.name(), again.reuse());
            group.bench_function(format!("{place}/{}", kind.name()), |b| {
                b.iter(|| black_box(analyze_after(&after, &standing, &options, Some(&first))))
            });
        }
    }
    group.finish();

    let mut group = c.benchmark_group("second_main");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(10));
    let second = path(SECOND);
    describe("second main", &analyze(&files, &second, &options));
    group.bench_function("free_posture_beside_standing", |b| {
        b.iter(|| black_box(analyze(&files, &second, &options)))
    });
    group.finish();
}

/// What was loaded, so that a figure can be told from a model that did not load.
fn describe(name: &str, analysis: &Analysis) {
    eprintln!(
        "{name}: {} files, {:.1} MB unit, {} objects, {} errors, {} warnings",
        analysis.real_files().count(),
        analysis.unit.text.len() as f64 / 1e6,
        analysis.model.objects().len(),
        analysis.error_count(),
        analysis.warning_count()
    );
}

criterion_group!(benches, front_end);
criterion_main!(benches);
