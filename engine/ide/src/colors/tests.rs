use super::*;
use crate::navigation::fixture::{analyse, file};

/// Every colour of `/main.any`, one line each: the text it covers, the colour, and whether the
/// picker may replace it.
fn colors_of(fixture: &str) -> String {
    let analysis = analyse(fixture);
    let id = file(&analysis, "/main.any");
    let text = &analysis.file(id).text;
    document_colors(&analysis, id)
        .iter()
        .map(|color| {
            format!(
                "{:?} -> {} {}",
                &text[color.range.clone()],
                color_text(color.rgb),
                if color.editable {
                    "editable"
                } else {
                    "shown only"
                }
            )
        })
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn every_literal_form_is_a_colour() {
    let shown = colors_of(
        r#"
//- /main.any
Main = {
  AnyFolder F = {
    AnyFolder A = { AnyVec3 RGB = {0.5, .5, 1}; };
    AnyFolder B = { AnyVec3 RGB = {1., 5e-1, -0}; };
    AnyFolder C = { AnyVec3 RGB={0,0.25,1}; };
    AnyFolder D = { AnyVec3 RGB = { 1 /* red */ , // green
        0.2, +0.3 }; };
    AnyFolder E = { AnyVec3 RGB = {2, -1, 0.5,}; };
    AnyFolder G = { AnyVec3 RGB = {0, 0, 1} };
  };
};
"#,
    );
    insta::assert_snapshot!(shown);
}

#[test]
fn a_member_named_rgb_of_any_class_is_a_colour() {
    let shown = colors_of(
        r#"
//- /main.any
Main = {
  AnySeg Seg = {
    Mass = 1; Jii = {1, 1, 1};
    AnyDrawSeg Draw = { RGB = {0.1, 0.2, 0.3}; };
  };
};
"#,
    );
    assert_eq!(shown, r#""{0.1, 0.2, 0.3}" -> {0.1, 0.2, 0.3} editable"#);
}

#[test]
fn an_expression_or_a_reference_shows_its_colour_without_an_edit() {
    let shown = colors_of(
        r#"
//- /main.any
#define RED {1, 0, 0}
Main = {
  AnyVec3 Bone = {0.9, 0.9, 0.8};
  AnyFolder A = { AnyVec3 RGB = .Bone; };
  AnyFolder B = { AnyVec3 RGB = {0.5, 0.5, 0.5} * 2; };
  AnyFolder C = { AnyVec3 RGB = RED; };
};
"#,
    );
    insta::assert_snapshot!(shown);
}

#[test]
fn comments_strings_inactive_code_and_other_values_are_no_colours() {
    let shown = colors_of(
        r#"
//- /main.any
Main = {
  // AnyVec3 RGB = {1, 0, 0};
  /* AnyVec3 RGB = {0, 1, 0}; */
  AnyString S = "RGB = {0, 0, 1};";
#if 0
  AnyFolder Off = { AnyVec3 RGB = {1, 1, 0}; };
#endif
  AnyFolder Two = { AnyVector RGB = {1, 0}; };
  AnyFolder Name = { AnyString RGB = "red"; };
  AnyFolder Other = { AnyVec3 Colour = {1, 0, 1}; };
};
"#,
    );
    assert_eq!(shown, "");
}

#[test]
fn the_literal_reader_takes_only_three_numbers_in_braces() {
    assert_eq!(literal_vector("{1, 0, 0}"), Some([1.0, 0.0, 0.0]));
    assert_eq!(
        literal_vector("{ -.5 , +1. ,5e-1 , }"),
        Some([-0.5, 1.0, 0.5])
    );
    assert_eq!(
        literal_vector("{1, /* c */ 0, // c\n 0}"),
        Some([1.0, 0.0, 0.0])
    );
    for text in [
        "{1, 0}",
        "{1, 0, 0, 0}",
        "{a, 0, 0}",
        "{1 0 0}",
        "1, 0, 0",
        "{1, 0, 0",
        "",
        "{}",
        "{--1, 0, 0}",
    ] {
        assert_eq!(literal_vector(text), None, "{text}");
    }
}

#[test]
fn the_picker_writes_the_shortest_form_with_three_decimals() {
    assert_eq!(color_text([0.5, 1.0, 0.0]), "{0.5, 1, 0}");
    assert_eq!(color_text([1.0 / 3.0, 0.1234, 0.9999]), "{0.333, 0.123, 1}");
    assert_eq!(color_text([-0.0001, 2.0, 0.25]), "{0, 1, 0.25}");
}
