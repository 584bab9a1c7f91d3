//! Go to definition on a real full-body model: AMMR's `Application/Examples/StandingModel`, a
//! few hundred files deep. Fifty references sampled with a fixed seed among the path segments of
//! the model's values (each written in a file and naming an object declared in a file) must each
//! lead to a declaration whose text is the name referenced; most of them cross an include.
//!
//! The model is licensed and not part of this repository: set `ANYSCRIPT_CORPUS` to the folder
//! that holds `AnyBody+ammr`. Without it the test says so and passes. It calls the engine, not
//! the server, to be quick; run it with `--release` to be quicker.

use std::collections::HashSet;
use std::path::Path;

use engine::analysis::{Analysis, AnalysisOptions, analyze};
use engine::catalog::catalog;
use engine::ide::navigation::written_location;
use engine::model::{ExprKind, ObjectKind, Resolution};
use engine::source::{FileId, MemoryFiles, normalize_path};

/// Reads every `.any` file below `root` into memory.
fn load_tree(root: &Path, files: &mut MemoryFiles) {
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
            files.insert(
                &normalize_path(&path.display().to_string()),
                &engine::text::decode(&bytes),
            );
        }
    }
}

/// A reference to check: where the name is written, the name, and what it names.
struct Sample {
    file: FileId,
    offset: usize,
    name: String,
    object: engine::model::ObjectId,
}

/// Every path segment of every value that names a declared object, both written in files.
fn candidates(analysis: &Analysis) -> Vec<Sample> {
    let model = &analysis.model;
    let mut seen = HashSet::new();
    let mut out = Vec::new();
    for object in model.objects() {
        for site in &object.values {
            site.expr().walk(&mut |expr| {
                let ExprKind::Path { dots, segments } = &expr.kind else {
                    return;
                };
                for index in 0..segments.len() {
                    let prefix = &segments[..=index];
                    let Resolution::Object(id) =
                        model.resolve_path_inner(site.frame, *dots, prefix, catalog(), false)
                    else {
                        break;
                    };
                    let target = model.object(id);
                    let declared_in_a_file =
                        matches!(target.kind, ObjectKind::Declared | ObjectKind::Reference)
                            && target
                                .name_range
                                .as_ref()
                                .and_then(|range| written_location(analysis, range))
                                .is_some();
                    let segment = &segments[index];
                    let Some(location) = written_location(analysis, &segment.range) else {
                        continue;
                    };
                    if declared_in_a_file && seen.insert(segment.range.start) {
                        out.push(Sample {
                            file: location.file,
                            offset: location.range.start,
                            name: segment.name.clone(),
                            object: id,
                        });
                    }
                }
            });
        }
    }
    out.sort_by_key(|sample| (sample.file, sample.offset));
    out
}

/// xorshift64: a fixed-seed sequence, so the sample is the same on every run.
fn next(state: &mut u64) -> u64 {
    *state ^= *state << 13;
    *state ^= *state >> 7;
    *state ^= *state << 17;
    *state
}

#[test]
fn definition_works_across_includes_on_50_sampled_references() {
    let Some(corpus) = std::env::var_os("ANYSCRIPT_CORPUS") else {
        println!("ANYSCRIPT_CORPUS is not set: the StandingModel navigation test is skipped");
        return;
    };
    let ammr = Path::new(&corpus).join("AnyBody+ammr");
    assert!(
        ammr.is_dir(),
        "ANYSCRIPT_CORPUS={} has no AnyBody+ammr folder",
        Path::new(&corpus).display()
    );
    let mut files = MemoryFiles::new();
    load_tree(&ammr, &mut files);
    let main = normalize_path(
        &ammr
            .join("Application/Examples/StandingModel/StandingModel.main.any")
            .display()
            .to_string(),
    );
    let analysis = analyze(&files, &main, &AnalysisOptions::default());
    let pool = candidates(&analysis);
    assert!(pool.len() >= 50, "only {} candidate references", pool.len());

    let mut state = 0x9E37_79B9_7F4A_7C15_u64;
    let mut picked = HashSet::new();
    while picked.len() < 50 {
        picked.insert((next(&mut state) % pool.len() as u64) as usize);
    }
    let mut picked: Vec<usize> = picked.into_iter().collect();
    picked.sort();

    let mut failures = Vec::new();
    let mut across = 0;
    for &index in &picked {
        let sample = &pool[index];
        let from = &analysis.file(sample.file).path;
        let line = analysis
            .file(sample.file)
            .lines
            .line_col(sample.offset)
            .line;
        let Some((file, range)) =
            engine::ide::definition_at(&analysis, sample.file, sample.offset, false)
        else {
            failures.push(format!("{from}:{line} {}: no definition", sample.name));
            continue;
        };
        let text = analysis.file(file).text.get(range.clone()).unwrap_or("");
        let expected = engine::ide::declaration_location(&analysis, sample.object);
        if text != sample.name || expected != Some((file, range)) {
            failures.push(format!(
                "{from}:{line} {}: landed on {:?} in {}",
                sample.name,
                text,
                analysis.file(file).path
            ));
            continue;
        }
        if file != sample.file {
            across += 1;
        }
        // Following references lands on the real object's declaration.
        let Some(real) = analysis.model.follow(sample.object, catalog()) else {
            continue;
        };
        if let Some((file, range)) =
            engine::ide::definition_at(&analysis, sample.file, sample.offset, true)
        {
            let text = analysis.file(file).text.get(range).unwrap_or("");
            let real_name = &analysis.model.object(real).name;
            let from_template = analysis
                .model
                .object(real)
                .name_range
                .as_ref()
                .and_then(|r| written_location(&analysis, r))
                .is_none();
            if *text != **real_name && !from_template {
                failures.push(format!(
                    "{from}:{line} {}: followed to {text:?}, not {real_name}",
                    sample.name
                ));
            }
        }
    }
    println!(
        "StandingModel: {} files, {} candidate references, 50 sampled, {across} land in another file",
        analysis.unit.files.len(),
        pool.len()
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert!(across > 0, "no sampled reference crosses an include");
}
