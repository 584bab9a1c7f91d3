//! Times the phases of one analysis (preprocess, unit parse, model, checks) on a main file.
//! `cargo run --release -p engine --example phases -- MAIN.any`

use std::sync::Arc;
use std::time::Instant;

use engine::source::{FileProvider, normalize_path};

struct Disk;

impl FileProvider for Disk {
    fn read(&self, path: &str) -> Option<Arc<str>> {
        let bytes = std::fs::read(path).ok()?;
        Some(Arc::from(engine::text::decode(&bytes)))
    }
    fn list_dir(&self, path: &str) -> Option<Vec<String>> {
        let entries = std::fs::read_dir(if path.is_empty() { "." } else { path }).ok()?;
        Some(
            entries
                .filter_map(|e| e.ok()?.file_name().into_string().ok())
                .collect(),
        )
    }
    fn exists(&self, path: &str) -> bool {
        std::path::Path::new(path).exists()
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
            let t0 = Instant::now();
            let unit = engine::preprocess::preprocess(&Disk, &path, &options);
            let t1 = Instant::now();
            let tree = engine::syntax::parse(&unit.text);
            let t2 = Instant::now();
            let model = engine::model::Model::build(&tree, &unit.text, engine::catalog::catalog());
            let t3 = Instant::now();
            let diagnostics =
                engine::check::check(&unit, &tree, &model, engine::catalog::catalog());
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
    }
}
