//! The load on every core must give exactly what the load on one thread gives: the same unit,
//! tree, model, data files and diagnostics, in the same order. Each model is analysed in a pool
//! of one thread (where `rayon::join` runs its halves one after the other) and in a pool of
//! two, and the two analyses are compared part by part. The models are the repository's arm
//! models and, with `ANYSCRIPT_CORPUS` set, AMMR's StandingModel.

use std::path::Path;

use anyscript_model::analysis::{Analysis, AnalysisOptions, analyze};
use anyscript_syntax::source::{MemoryFiles, normalize_path};

use super::incremental::differences;

/// The `.any` files below `root`, in memory.
fn read_tree(root: &Path, files: &mut MemoryFiles) {
    let Ok(entries) = std::fs::read_dir(root) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_dir() {
            read_tree(&path, files);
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

/// The analysis of `main` in a pool of `threads` threads.
fn analysed_with(threads: usize, files: &MemoryFiles, main: &str) -> Analysis {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a thread pool")
        .install(|| analyze(files, main, &AnalysisOptions::default()))
}

/// Analyses `main` (below `root`) on one thread and on two, and says how they differ.
fn compare(root: &Path, main: &Path) -> Analysis {
    let mut files = MemoryFiles::new();
    read_tree(root, &mut files);
    let main = normalize_path(&main.display().to_string());
    let sequential = analysed_with(1, &files, &main);
    let parallel = analysed_with(2, &files, &main);
    assert_eq!(
        differences(&parallel, &sequential),
        Vec::<String>::new(),
        "{main}"
    );
    assert_eq!(parallel.diagnostics, sequential.diagnostics, "{main}");
    parallel
}

#[test]
fn the_arm_models_load_on_two_threads_as_on_one() {
    let repository = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    for (folder, main) in [
        ("tests/fixtures/arm2d", "ArmModel.main.any"),
        ("examples/arm2d", "Arm2D.main.any"),
    ] {
        let root = repository.join(folder);
        let analysis = compare(&root, &root.join(main));
        assert!(analysis.model.objects().len() > 10, "{folder} loaded");
    }
}

#[test]
fn the_standing_model_loads_on_two_threads_as_on_one() {
    let Some(corpus) = std::env::var_os("ANYSCRIPT_CORPUS") else {
        eprintln!("ANYSCRIPT_CORPUS is not set: skipping the parallel StandingModel load check");
        return;
    };
    let ammr = Path::new(&corpus).join("AnyBody+ammr");
    let main = ammr.join("Application/Examples/StandingModel/StandingModel.Main.any");
    if !main.exists() {
        eprintln!("{} is absent: skipping", main.display());
        return;
    }
    let analysis = compare(&ammr, &main);
    assert!(!analysis.diagnostics.is_empty() || analysis.model.objects().len() > 1000);
}
