//! The evaluator: each line of the input becomes the value of one object of a small model (with
//! numbers, vectors, matrices, strings, references and a segment around it to read), and every
//! object is evaluated and its shape checked, as the analysis does at load time.
#![no_main]

use engine::catalog::catalog;
use engine::eval::Evaluator;
use engine::model::{Model, ObjectId};
use engine::syntax::{MAX_TREE_DEPTH, parse, too_deep};
use libfuzzer_sys::fuzz_target;

/// What the fuzzed values can read.
const PRELUDE: &str = "Main = {
  AnyVar a = 2;
  AnyVector v = {1, 2, 3};
  AnyMatrix m = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  AnyString s = \"text\";
  AnyIntVar n = 3;
  AnyFolder F = { AnyVar b = .a * 2; AnyVector w = ..v / 2; };
  AnySeg Seg = { Mass = 1; Jii = {1, 1, 1}; AnyRefNode Node = { sRel = {0.1, 0, 0}; }; };
  AnyFunInterpol Fun = { Type = PiecewiseLinear; T = {0, 1}; Data = {{0, 1}}; };
";

/// The classes the fuzzed values are given, in turn.
const CLASSES: &[&str] = &[
    "AnyVar",
    "AnyVector",
    "AnyMatrix",
    "AnyString",
    "AnyIntVar",
    "AnyFloat",
];

fuzz_target!(|data: &[u8]| {
    let input = String::from_utf8_lossy(data);
    let mut text = PRELUDE.to_owned();
    for (index, line) in input.lines().take(32).enumerate() {
        let class = CLASSES[index % CLASSES.len()];
        text.push_str(&format!("  {class} E{index} = {line};\n"));
    }
    text.push_str("};\n");
    anyscript_fuzz::on_big_stack(|| evaluate(&text));
});

fn evaluate(text: &str) {
    let tree = parse(text);
    // The analysis checks no model nested deeper than this (`nesting-too-deep`).
    if too_deep(&tree, MAX_TREE_DEPTH).is_some() {
        return;
    }
    let model = Model::build(&tree, text, catalog());
    let mut evaluator = Evaluator::new(&model, catalog());
    let _ = evaluator.check_all();
    for index in 0..model.objects().len() {
        let value = evaluator.object_value(ObjectId(index as u32));
        let _ = value.describe();
        let _ = value.shape();
    }
}
