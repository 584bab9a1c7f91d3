use super::*;
use crate::navigation::fixture::{analyse, at};

const MODEL: &str = r#"
//- /main.any
#include "Parameters.any"
Main = {
  /// The arm, everything the study simulates.
  AnyFolder ArmModel = {
    /** The upper arm,
      * hinged at the shoulder. */
    AnySeg Seg = {
      AnyVar a = 2; ///< Half the mass.
      Mass = 2*a;
      Jii = {0.01, 0.01, 0.01}*a;
      r0 = {0, LEN, 0};
      AnyRefNode Node = { sRel = {0, 0.1, 0}; };
    };
    AnyRefNode &Ref = Seg.Node;
    AnyVar b = Seg.Axes0[0][0];
  };
};
//- /Parameters.any
#define LEN 0.3
"#;

fn hover_text(path: &str, needle: &str, shift: usize) -> String {
    let analysis = analyse(MODEL);
    assert_eq!(analysis.error_count(), 0, "{:#?}", analysis.diagnostics);
    let (file, offset) = at(&analysis, path, needle, shift);
    match hover(&analysis, file, offset) {
        Some(info) => format!(
            "[{}] {}",
            &analysis.file(file).text[info.range.clone()],
            info.markdown
        ),
        None => "none".to_owned(),
    }
}

#[test]
fn an_assigned_member_shows_its_value_and_documentation() {
    insta::assert_snapshot!("mass", hover_text("/main.any", "Mass = 2*a", 1));
}

#[test]
fn an_expression_shows_its_load_time_value() {
    // On the operator: the value of `2*a`; on `Jii`'s vector the scaled vector.
    insta::assert_snapshot!(
        "expression",
        format!(
            "{}\n\n{}",
            hover_text("/main.any", "2*a;", 1),
            hover_text("/main.any", "}*a", 1)
        )
    );
}

#[test]
fn doc_comments_before_and_after_a_declaration() {
    insta::assert_snapshot!(
        "docs",
        [
            hover_text("/main.any", "ArmModel", 1),
            hover_text("/main.any", "a = 2", 0),
            hover_text("/main.any", "Seg = {", 0),
        ]
        .join("\n\n----\n\n")
    );
}

#[test]
fn a_reference_shows_where_it_leads() {
    insta::assert_snapshot!("reference", hover_text("/main.any", "Ref =", 0));
}

#[test]
fn macros_and_includes() {
    insta::assert_snapshot!(
        "preprocessor",
        [
            hover_text("/main.any", "LEN", 1),
            hover_text("/main.any", "Parameters.any", 3),
        ]
        .join("\n\n----\n\n")
    );
}

#[test]
fn a_class_shows_its_description_and_members() {
    let text = hover_text("/main.any", "AnySeg", 2);
    assert!(
        text.starts_with("[AnySeg] ```anyscript\nclass AnySeg : "),
        "{text}"
    );
    assert!(text.contains("\n- `Mass` `AnyVar` obligatory"), "{text}");
    assert!(text.contains("\n- `Axes0` `AnyMat33`"), "{text}");
    // A built-in member the model reads but does not set.
    let member = hover_text("/main.any", "Axes0[0]", 1);
    assert!(
        member.starts_with("[Axes0] ```anyscript\nMain.ArmModel.Seg.Axes0\n```"),
        "{member}"
    );
    assert!(
        member.contains("Member of `AnySeg`: `AnyMat33`"),
        "{member}"
    );
}

#[test]
fn the_word_under_the_cursor_is_found_at_its_start_inside_and_at_its_end() {
    let text = "AnySeg Seg = {};";
    assert_eq!(super::word_at(text, 0), Some("AnySeg"));
    assert_eq!(super::word_at(text, 3), Some("AnySeg"));
    assert_eq!(super::word_at(text, 6), Some("AnySeg"));
    assert_eq!(super::word_at(text, 11), None);
    assert_eq!(super::word_at("x = é1;", 6), Some("é1"));
    assert_eq!(super::word_at("", 0), None);
}
