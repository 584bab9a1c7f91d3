//! Preprocesses main files from disk and reports the unit: files, size, time, preprocessor
//! diagnostics and unit-parse errors mapped back to the files. A developer's tool:
//! `cargo run --release -p engine --example unit_stats -- MAIN.any...`

use std::sync::Arc;
use std::time::Instant;

use engine::preprocess::{Options, preprocess};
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
    let verbose = std::env::var("VERBOSE").is_ok();
    for arg in std::env::args().skip(1) {
        let path = std::fs::canonicalize(&arg)
            .map(|p| p.display().to_string())
            .unwrap_or(arg.clone());
        let path = normalize_path(&path);
        let start = Instant::now();
        let mut options = Options::default();
        if let Ok(dir) = std::env::var("ANYBODY_INSTALLDIR") {
            options.paths.push(("ANYBODY_PATH_INSTALLDIR".into(), dir));
        }
        let unit = preprocess(&Disk, &path, &options);
        let pre = start.elapsed();
        let start = Instant::now();
        let tree = engine::syntax::parse(&unit.text);
        let parse = start.elapsed();
        let errors = engine::syntax::syntax_errors(&tree, &unit.text);
        println!(
            "{}: {} files, {:.1} MB unit, {} tokens, preprocess {:.0} ms, parse {:.0} ms, {} pre-diagnostics, {} parse errors",
            arg,
            unit.files
                .iter()
                .filter(|f| !f.path.starts_with('<'))
                .count(),
            unit.text.len() as f64 / 1e6,
            unit.map.entries().len(),
            pre.as_secs_f64() * 1e3,
            parse.as_secs_f64() * 1e3,
            unit.diagnostics.len(),
            errors.len()
        );
        for d in unit
            .diagnostics
            .iter()
            .take(if verbose { 1000 } else { 10 })
        {
            let file = unit.file(d.file);
            let lc = file.lines.line_col(d.range.start);
            println!(
                "  {}:{}:{}: {}: {}",
                file.path, lc.line, lc.column, d.code, d.message
            );
        }
        for e in errors.iter().take(if verbose { 1000 } else { 10 }) {
            if let Some(loc) = unit.source_location(e.range.clone()) {
                let file = unit.file(loc.file);
                let lc = file.lines.line_col(loc.range.start);
                let line_text = file
                    .lines
                    .line_range(&file.text, lc.line)
                    .map(|r| file.text[r].trim().to_owned())
                    .unwrap_or_default();
                println!(
                    "  {}:{}:{}: syntax: {}   | {}",
                    file.path,
                    lc.line,
                    lc.column,
                    e.message,
                    line_text.chars().take(120).collect::<String>()
                );
            }
        }
        if let Ok(dump) = std::env::var("DUMP") {
            std::fs::write(dump, &unit.text).ok();
        }
    }
}
