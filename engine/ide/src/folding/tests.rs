use super::*;

const FILE: &str = r#"// A model.
// Two comment lines.
#include "A.any"
#include "B.any"
Main = {
  /* A block
     comment. */
  AnyFolder F = {
    AnyVar a = 1;
  };
  #if A == 1
  AnyVar b = 1;
  #elif A == 2
  AnyVar b = 2;
  #else
  AnyVar b = 3;
  #endif
  AnyVar v = {
    1, 2, 3
  };
};
"#;

#[test]
fn bodies_conditionals_comments_and_includes_fold() {
    let tree = anyscript_syntax::parse::parse(FILE);
    let lines: Vec<&str> = FILE.lines().collect();
    let folds: Vec<String> = folding_ranges(&tree, FILE)
        .iter()
        .map(|fold| {
            format!(
                "{:?} {}-{}: {}",
                fold.kind,
                fold.start_line,
                fold.end_line,
                lines[fold.start_line as usize].trim()
            )
        })
        .collect();
    insta::assert_snapshot!("folds", folds.join("\n"));
}

#[test]
fn selection_grows_from_a_path_segment_to_the_file() {
    let text = "Main = {\n  AnyFolder F = {\n    AnyVar a = ..Segs.UpperArm.Node;\n  };\n};\n";
    let tree = anyscript_syntax::parse::parse(text);
    let offset = text.find("UpperArm").unwrap_or(0) + 2;
    let steps: Vec<&str> = selection_ranges(&tree, text, offset)
        .into_iter()
        .map(|range| &text[range])
        .collect();
    insta::assert_snapshot!("selection", steps.join("\n----\n"));
}
