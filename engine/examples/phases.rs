//! Times the phases of one analysis (preprocess, unit parse, model, checks) on a main file, then
//! a re-analysis after one number of the model changed (and how much of the first it reused).
//! `cargo run --release -p engine --example phases -- MAIN.any`

mod common;

use std::sync::Arc;
use std::time::Instant;

use common::Disk;
use engine::source::{FileProvider, normalize_path};

/// The disk, with one file's text replaced.
struct Edited {
    path: String,
    text: Arc<str>,
}

impl FileProvider for Edited {
    fn read(&self, path: &str) -> Option<Arc<str>> {
        if path == self.path {
            return Some(self.text.clone());
        }
        Disk.read(path)
    }
    fn read_bytes(&self, path: &str) -> Option<Arc<[u8]>> {
        Disk.read_bytes(path)
    }
    fn list_dir(&self, path: &str) -> Option<Vec<String>> {
        Disk.list_dir(path)
    }
    fn exists(&self, path: &str) -> bool {
        Disk.exists(path)
    }
}

fn main() {
    for arg in std::env::args().skip(1) {
        let path = normalize_path(
            &std::fs::canonicalize(&arg)
                .map(|p| p.display().to_string())
                .unwrap_or(arg.clone()),
        );
        let mut options = engine::preprocess::Options::default();
        if let Ok(dir) = std::env::var("ANYBODY_INSTALLDIR") {
            options.paths.push(("ANYBODY_PATH_INSTALLDIR".into(), dir));
        }
        for round in 0..3 {
            cold(&path, &options, round);
        }
        reanalyses(&path, &options);
    }
}

/// One cold analysis, phase by phase.
fn cold(path: &str, options: &engine::preprocess::Options, round: usize) {
    let t0 = Instant::now();
    let unit = engine::preprocess::preprocess(&Disk, path, options);
    let t1 = Instant::now();
    let tree = engine::syntax::parse(&unit.text);
    let t2 = Instant::now();
    let model = engine::model::Model::build(&tree, &unit.text, engine::catalog::catalog());
    let t3 = Instant::now();
    let diagnostics = engine::check::check(&unit, &tree, &model, engine::catalog::catalog());
    let t4 = Instant::now();
    let ms = |a: Instant, b: Instant| (b - a).as_secs_f64() * 1e3;
    println!(
        "round {round}: preprocess {:.0} ms, parse {:.0} ms ({:.1} MB), model {:.0} ms ({} objects), checks {:.0} ms ({} diagnostics), total {:.0} ms",
        ms(t0, t1),
        ms(t1, t2),
        unit.text.len() as f64 / 1e6,
        ms(t2, t3),
        model.objects().len(),
        ms(t3, t4),
        diagnostics.len(),
        ms(t0, t4)
    );
}

/// Re-analyses after one digit of the first `sRel` of a few included files changed, as a user
/// would type it.
fn reanalyses(path: &str, options: &engine::preprocess::Options) {
    let analysis_options = engine::analysis::AnalysisOptions {
        preprocess: options.clone(),
    };
    let first = engine::analysis::analyze(&Disk, path, &analysis_options);
    let candidates = first.unit.files.iter().skip(1).filter_map(|file| {
        let at = file.text.find("sRel = {")?;
        let digit = file.text[at..].find(|c: char| c.is_ascii_digit())?;
        Some((file, at + digit))
    });
    for (file, at) in candidates.step_by(2).take(6) {
        let mut text = file.text.to_string();
        let new = if text.as_bytes()[at] == b'9' {
            "8"
        } else {
            "9"
        };
        text.replace_range(at..at + 1, new);
        let edited = Edited {
            path: file.path.clone(),
            text: Arc::from(text),
        };
        let mut times = Vec::new();
        let mut reuse = None;
        for _ in 0..3 {
            let t0 = Instant::now();
            let again =
                engine::analysis::analyze_after(&edited, path, &analysis_options, Some(&first));
            times.push(format!("{:.1}", t0.elapsed().as_secs_f64() * 1e3));
            reuse = Some(again.reuse());
        }
        println!(
            "re-analysis after an edit of {}: {} ms ({reuse:?})",
            edited.path,
            times.join(" / "),
        );
    }
}
