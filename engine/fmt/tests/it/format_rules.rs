//! The formatter's rules on small inputs: each case is an insta snapshot of the input and the
//! output, and every case also checks that the safety check accepts the result and that
//! formatting the result again changes nothing.

use anyscript_fmt::{FormatOptions, TextEdit, format, format_edits, format_range, try_format};

/// Formats `input`, asserts safety and idempotence, and renders input and output for a
/// snapshot (a `·` marks each trailing blank, so that they show).
fn case_with(input: &str, options: &FormatOptions) -> String {
    let output = match try_format(input, options) {
        Ok(output) => output,
        Err(error) => panic!("{error}\ninput:\n{input}"),
    };
    assert_eq!(
        format(&output, options),
        output,
        "formatting again changes the result of:\n{input}"
    );
    let edits = format_edits(input, options);
    assert_eq!(
        apply(input, &edits),
        output,
        "the edits give the formatted text"
    );
    assert_eq!(
        format_edits(&output, options),
        [],
        "no edits on formatted text"
    );
    format!("{}\n---- formatted ----\n{}", show(input), show(&output))
}

fn case(input: &str) -> String {
    case_with(input, &FormatOptions::default())
}

fn show(text: &str) -> String {
    text.split('\n')
        .map(|line| {
            let trimmed = line.trim_end_matches([' ', '\t']);
            format!("{trimmed}{}", "·".repeat(line.len() - trimmed.len()))
        })
        .collect::<Vec<_>>()
        .join("\n")
}

fn apply(text: &str, edits: &[TextEdit]) -> String {
    let mut out = text.to_owned();
    for edit in edits.iter().rev() {
        out.replace_range(edit.range.clone(), &edit.new_text);
    }
    out
}

#[test]
fn nested_bodies() {
    insta::assert_snapshot!(case(
        "Main={\nAnyFolder Model={\n      AnySeg Seg = {\nMass=1;Jii={0.1, 0.1,0.1};\n   };\n};\n   AnyBodyStudy Study =\n   {\n   AnyFolder &Model=.Model;\n  };\n};\n"
    ));
}

#[test]
fn arrays_over_several_lines() {
    insta::assert_snapshot!(case(
        "AnyMat33 M = {\n{1,0,0},\n     {0,1,0},\n{0,0,1}\n};\nAnyVector v = {0.1, 0.2,\n0.3,\n    0.4};\nAnyVar f = vnorm(a\n- b)*0.5\n+ c;\nx = f({\n1, 2\n});\n"
    ));
}

#[test]
fn spacing_keeps_dense_expressions() {
    insta::assert_snapshot!(case(
        "AnyVar a=..Sign*-0.013;\nb??=  {0,0,1}*a'   ;\nc =  RotMat(pi/2,z)*.Axes0' ;\nAnyFolder&  R =.X;\nAnyFolder & S= &Main.Y ;\nAnyString s = \"<ANYBODY_PATH_BODY>/a  b.any\";\nTpl T(A=1, B =  2) = {};\nN##_000 = {1 , 2,3};\n"
    ));
}

#[test]
fn one_statement_per_line() {
    insta::assert_snapshot!(case(
        "AnyVar a = 1; AnyVar b = 2;\nAnyFolder F = {\n  x = 1;   y = 2; // two\n  drw = {RGB = {1,0,0}; ScaleXYZ = {1,1,1};};\n  z = 3;;\n  w = 4;};    AnyDrawRefFrame drw = {};\nAnyFolder G = {a = 1; b = 2;\n  c = 3;};\n"
    ));
}

#[test]
fn directives_at_odd_positions() {
    insta::assert_snapshot!(case(
        "AnyFolder F = {\n    Axes0=..Axes0\n#if _LEFT_RIGHT_ == \"LEFT\"\n* RotMat(pi,y)\n#endif;\n#if MODELTYPE == 1\n    x = 1;\n#else #if MODELTYPE == 2\n  x = 2;\n#endif#endif\n};\n"
    ));
}

/// Each branch of a conditional starts from the state before the `#if`: the second branch
/// continues the expression as the first does. (The file parse sees both branches at once, so
/// these files have syntax errors and are only re-indented.)
#[test]
fn conditional_branches_start_from_the_same_state() {
    insta::assert_snapshot!(case(
        "AnyFolder F = {\n  Link = PATH +\n  #if A\n  \"/a.html\";\n  #else\n  \"/b.html\";\n  #endif\n#if A\nAnyDrawSurf DrwA =\n#else\nAnyDrawSurf DrwB =\n#endif\n{\nFileName = \"x\";\n};\n    #ifdef A\n    AnyFolder G = {\n    #else\n    AnyFolder H = {\n    #endif\n    y = 1;\n    };\n};\n"
    ));
}

#[test]
fn includes_inside_braces() {
    insta::assert_snapshot!(case(
        "AnyFolder A = {\nviewMuscle = {#include \"../drawSettings/MusDrawSettings.any\"};\nC = {B = {\n#include \"DrawMarker.any\"};};\n  #include \"x.any\"   y = 1;\n#endif    DriverPos = pi/180*{1,2};\n};\n"
    ));
}

#[test]
fn defines_and_line_bounded_directives() {
    insta::assert_snapshot!(case(
        "AnyFolder F = {\n#define SIMPLE 1\n      #define F(a, b) AnyVar a = b;  \\\n    AnyVar a##_2 = b\n        #path P \"<ANYBODY_PATH_BODY>/x\"\n#ifdef X\n#undef X\n#endif\n  #NOT_SUPPORTED__++++\n    x = #NAME;\n};\n"
    ));
}

#[test]
fn comments_at_line_ends_and_doc_comments() {
    insta::assert_snapshot!(case(
        "AnyFolder F = {\n    Mass = 1;        // kg\n    Length = 0.5;    // m\n  AnyVar v = 1;///< the value\n/// The study\n      AnyBodyStudy S = {};\n    /* a block\n       comment, kept\n         as a unit */\n  /** doc\n   * comment */ AnyVar w = 2;\n// {\n};\n"
    ));
}

#[test]
fn crlf_input_keeps_crlf() {
    let input = "A={\r\nx=1;\r\n\r\n   y = 2; z = 3;\r\n};";
    let options = FormatOptions::default();
    let output = try_format(input, &options).expect("safe");
    assert_eq!(
        output,
        "A = {\r\n  x = 1;\r\n\r\n  y = 2;\r\n  z = 3;\r\n};"
    );
    assert_eq!(format(&output, &options), output);
    // A mixed file gets its majority line end everywhere.
    assert_eq!(
        format("a = 1;\r\nb = 2;\r\nc = 3;\n", &options),
        "a = 1;\r\nb = 2;\r\nc = 3;\r\n"
    );
    assert_eq!(format("a = 1;\nb = 2;\n", &options), "a = 1;\nb = 2;\n");
}

#[test]
fn fragment_of_array_elements() {
    insta::assert_snapshot!(case(
        "RefFolder.x.Activity,\n   RefFolder.y.Activity,\n RefFolder.z.Activity\n  + 1,\n{1,\n2}\n"
    ));
}

#[test]
fn fragment_indented_as_a_body_keeps_its_base() {
    insta::assert_snapshot!(case(
        "  // a file included inside a body\n  AnyVar a = 1;\n    AnyFolder F = {\n  x = 1;\n      };\n  #include \"b.any\"\n"
    ));
}

#[test]
fn fragment_closing_brackets_of_another_file() {
    insta::assert_snapshot!(case("x = 1;\n    };\n  AnyVar b = 2;\n};\n"));
}

#[test]
fn broken_code_is_only_reindented() {
    insta::assert_snapshot!(case(
        "AnyFolder F = {\nAnyVar a=1;\nAnyFolder G = {\nAnyVar b=2 ; AnyVar c=3;\n\nAnyVar d = 4;\n};\n"
    ));
}

#[test]
fn tabs_and_other_widths() {
    let input = "A = {\n\tx = 1;\n\tB = {\n\t\ty\t=\t2;\n\t};\n};\n";
    insta::assert_snapshot!("tabs_default", case(input));
    insta::assert_snapshot!(
        "tabs_use_tabs",
        case_with(
            input,
            &FormatOptions {
                indent_width: 2,
                use_tabs: true
            }
        )
    );
    insta::assert_snapshot!(
        "tabs_width_4",
        case_with(
            input,
            &FormatOptions {
                indent_width: 4,
                use_tabs: false
            }
        )
    );
}

#[test]
fn markers_and_non_ascii_text() {
    insta::assert_snapshot!(case(
        "§AnyReacForce ExtraReactionForces = {\n§#define BM_ARM_LEFT OFF§\n  Any§Opt§Study S = {x=0.5§8§;};\n    // Müller ¨\n   §.§ArmModel§.x=1;\n};\n"
    ));
}

#[test]
fn empty_and_blank_inputs() {
    let options = FormatOptions::default();
    assert_eq!(format("", &options), "");
    assert_eq!(format("\n\n", &options), "\n\n");
    assert_eq!(format("   \n  ", &options), "\n");
    assert_eq!(format("x=1;", &options), "x = 1;");
    assert_eq!(format("\u{feff}  x=1;\n", &options), "\u{feff}  x = 1;\n");
}

#[test]
fn range_formatting_touches_only_its_lines() {
    let text = "A = {\nx=1;\ny=2;\n    z=3;\n};\n";
    let options = FormatOptions::default();
    let second_line = 6..10;
    let edits = format_range(text, second_line.clone(), &options);
    assert!(!edits.is_empty());
    for edit in &edits {
        assert!(edit.range.start >= 6 && edit.range.end <= 10, "{edit:?}");
    }
    assert_eq!(apply(text, &edits), "A = {\n  x = 1;\ny=2;\n    z=3;\n};\n");
    // A range that ends at the start of a line leaves that line alone.
    assert_eq!(format_range(text, 6..11, &options), edits);
    // Lines 2 to 4.
    let edits = format_range(text, 7..18, &options);
    assert_eq!(
        apply(text, &edits),
        "A = {\n  x = 1;\n  y = 2;\n  z = 3;\n};\n"
    );
    // Out-of-range and inverted ranges are clamped, not a panic.
    assert_eq!(format_range(text, 100..200, &options), []);
    let inverted = std::ops::Range { start: 9, end: 3 };
    let _ = format_range(text, inverted, &options);
}
