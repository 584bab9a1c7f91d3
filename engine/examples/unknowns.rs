//! Why is a value unknown at load time? Evaluates objects of a model and walks down what their
//! values read to the unknown leaves: the objects that are unknown while everything they read is
//! known (or that read nothing). A developer's tool:
//! `cargo run --release -p engine --example unknowns -- MAIN.any Main.Path.To.Object...`
//! (`ANYBODY_INSTALLDIR` sets the path macro of the same name.)

mod common;

use std::collections::BTreeSet;

use common::Disk;
use engine::analysis::{AnalysisOptions, analyze};
use engine::eval::{Evaluator, Value};
use engine::model::ObjectId;
use engine::source::normalize_path;

fn main() {
    let mut args = std::env::args().skip(1);
    let Some(main_file) = args.next() else {
        eprintln!("usage: unknowns MAIN.any Main.Object...");
        return;
    };
    let path = std::fs::canonicalize(&main_file)
        .map(|p| p.display().to_string())
        .unwrap_or(main_file);
    let mut options = AnalysisOptions::default();
    if let Ok(dir) = std::env::var("ANYBODY_INSTALLDIR") {
        options
            .preprocess
            .paths
            .push(("ANYBODY_PATH_INSTALLDIR".into(), dir));
    }
    let analysis = analyze(&Disk, &normalize_path(&path), &options);
    let model = &analysis.model;
    let catalog = engine::catalog::catalog();
    for name in args {
        let rest = name.strip_prefix("Main.").unwrap_or(&name);
        let Some(id) = model.member_at(model.root(), rest) else {
            println!("{name}: not found");
            continue;
        };
        let mut evaluator = Evaluator::new(model, catalog);
        evaluator.record_reads();
        let value = evaluator.object_value(id);
        let reads = evaluator.take_reads();
        println!("{name} = {}", short(&value));
        let mut seen = BTreeSet::new();
        let mut leaves = Vec::new();
        walk(id, &reads, &mut evaluator, &mut seen, &mut leaves);
        for leaf in leaves.iter().take(12) {
            let object = model.object(*leaf);
            let site = Evaluator::winning_site(model, *leaf);
            let text = site
                .map(|s| {
                    let range = s.expr_range();
                    analysis.unit.text[range.start as usize..range.end as usize].to_owned()
                })
                .unwrap_or_else(|| "<no value>".into());
            println!(
                "  leaf {} ({}): {}",
                model.absolute_name(*leaf),
                object.class,
                text.chars().take(160).collect::<String>()
            );
        }
    }
}

fn walk(
    id: ObjectId,
    reads: &[(ObjectId, ObjectId)],
    evaluator: &mut Evaluator,
    seen: &mut BTreeSet<ObjectId>,
    leaves: &mut Vec<ObjectId>,
) {
    if !seen.insert(id) {
        return;
    }
    let mut unknown_reads = false;
    for &(reader, read) in reads {
        if reader == id && read != id && evaluator.object_value(read) == Value::Unknown {
            unknown_reads = true;
            walk(read, reads, evaluator, seen, leaves);
        }
    }
    if !unknown_reads {
        leaves.push(id);
    }
}

fn short(value: &Value) -> String {
    let text = format!("{value:?}");
    text.chars().take(200).collect()
}
