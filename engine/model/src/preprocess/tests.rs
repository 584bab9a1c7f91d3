use super::*;
use anyscript_syntax::source::MemoryFiles;

fn unit(fixture: &str) -> Unit {
    let files = MemoryFiles::from_fixture(fixture);
    preprocess(&files, "/m/main.any", &Options::default())
}

/// The unit text with blanks kept only where they separate two words: the exact spacing is no
/// contract, the tokens are.
fn squash(text: &str) -> String {
    let mut out = String::new();
    let mut pending_space = false;
    for c in text.chars() {
        if c.is_whitespace() {
            pending_space = true;
            continue;
        }
        let word = |c: char| c.is_alphanumeric() || c == '_' || c == '"';
        if pending_space && out.chars().last().is_some_and(word) && word(c) {
            out.push(' ');
        }
        pending_space = false;
        out.push(c);
    }
    out
}

fn codes(unit: &Unit) -> Vec<&'static str> {
    unit.diagnostics.iter().map(|d| d.code).collect()
}

#[test]
fn includes_are_spliced_where_the_directive_stands() {
    let unit = unit(
        r#"//- /m/main.any
Main = { AnyFolder F = {#include "Model/inner.any"}; };
//- /m/Model/Inner.any
AnyVar a = 1;
"#,
    );
    assert_eq!(squash(&unit.text), "Main={AnyFolder F={AnyVar a=1;};};");
    assert!(unit.diagnostics.is_empty(), "{:?}", unit.diagnostics);
    assert_eq!(unit.includes.len(), 1);
    assert_eq!(
        unit.file(unit.includes[0].to.unwrap()).path,
        "/m/Model/Inner.any"
    );
}

#[test]
fn conditionals_split_expressions() {
    let unit = unit(
        r#"//- /m/main.any
#define SIDE "LEFT"
A = B
#if SIDE == "LEFT"
* RotMat(pi,y)
#else
* 2
#endif;
#ifdef UNDEFINED
junk junk
#endif#endif
"#,
    );
    assert_eq!(squash(&unit.text), "A=B*RotMat(pi,y);");
    assert_eq!(codes(&unit), ["unbalanced-conditional"]);
    assert!(!unit.inactive.is_empty());
}

#[test]
fn macros_expand_with_arguments_and_pasting() {
    let unit = unit(
        r#"//- /m/main.any
#define ZEROS(M,N) (0.0*iarr(1,M)'*{iarr(1,N)})
#define EXPECT(NAME, V) AnyInt Expect_##NAME = V;
#define REF ..GenericGlobalRefFrame
x = ZEROS(3, 2);
EXPECT(one, 1)
AnyFolder &G = REF.Node;
"#,
    );
    assert_eq!(
        squash(&unit.text),
        "x=(0.0*iarr(1,3)'*{iarr(1,2)});AnyInt Expect_one=1;AnyFolder&G=..GenericGlobalRefFrame.Node;"
    );
    assert!(unit.text.contains("..GenericGlobalRefFrame.Node"));
    assert!(unit.diagnostics.is_empty(), "{:?}", unit.diagnostics);
    let entry = unit.map.entry_at(unit.text.find("iarr").unwrap()).unwrap();
    assert_ne!(entry.expansion, NO_EXPANSION);
    let location = unit
        .source_location(unit.text.find("iarr").unwrap()..unit.text.find("iarr").unwrap() + 4)
        .unwrap();
    assert_eq!(
        &unit.file(location.file).text[location.range],
        "ZEROS(3, 2)"
    );
}

#[test]
fn paths_resolve_relative_to_the_defining_file() {
    let unit = unit(
        r#"//- /m/main.any
#include "Body/defs.any"
#include "<BODY>/Seg.any"
#include "<BODY>\..\Body\seg.ANY "
#include "<BODY>Seg.any"
F = ANYBODY_PATH_MAINFILEDIR + "/out";
#ifpathexists "<BODY>/Seg.any"
ok = 1;
#endif
#ifnpathexists "<BODY>/none.any"
ok2 = 1;
#endif
//- /m/Body/defs.any
#path BODY "."
//- /m/Body/Seg.any
s = 1;
"#,
    );
    assert!(unit.diagnostics.is_empty(), "{:?}", unit.diagnostics);
    assert_eq!(
        squash(&unit.text),
        "s=1;s=1;s=1;F=\"/m/\"+\"/out\";ok=1;ok2=1;"
    );
}

#[test]
fn missing_includes_and_cycles_are_reported_at_the_directive() {
    let unit = unit(
        r#"//- /m/main.any
#include "a.any"
#include "missing.any"
//- /m/a.any
#include "main.any"
"#,
    );
    assert_eq!(codes(&unit), ["include-cycle", "include-not-found"]);
    let missing = &unit.diagnostics[1];
    assert_eq!(missing.message, "Cannot open file : missing.any");
    assert_eq!(
        &unit.file(missing.file).text[missing.range.clone()],
        "#include \"missing.any\""
    );
}

#[test]
fn unterminated_conditional_is_reported_at_its_if() {
    let unit = unit(
        r#"//- /m/main.any
#include "a.any"
x = 1;
//- /m/a.any
#ifndef GUARD
y = 2;
"#,
    );
    assert_eq!(codes(&unit), ["unterminated-conditional"]);
    assert_eq!(squash(&unit.text), "y=2;x=1;");
}

#[test]
fn elif_after_a_false_if_reads_its_condition() {
    // The `#elif` line is read while the `#if` branch is still the inactive one: its
    // condition must be expanded as active text, or it looks empty.
    let unit = unit(
        r#"//- /m/main.any
#define FLAG 2
#if 0
x = 0;
#elif FLAG == 2
x = 2;
#else
x = 3;
#endif
"#,
    );
    assert_eq!(codes(&unit), Vec::<&str>::new());
    assert_eq!(squash(&unit.text), "x=2;");
}

#[test]
fn class_templates_expand_with_named_arguments() {
    let unit = unit(
        r#"//- /m/main.any
#class_template Marker (NAME, KINTOL = 1, __CLASS__ = AnyRefNode) {
  #var sRel = {0,0,0};
  AnyVar Tol = KINTOL;
  #if KINTOL == 1
  AnyVar One = 1;
  #endif
  AnyString Label = #__NAME__;
  AnyVar NAME##X = 0;
};
Marker M1 (NAME = Hip) = { sRel = {1,0,0}; };
Marker M2 (NAME = Knee, KINTOL = 2);
"#,
    );
    assert!(unit.diagnostics.is_empty(), "{:?}", unit.diagnostics);
    assert_eq!(
        squash(&unit.text),
        "AnyRefNode M1={#var sRel={0,0,0};AnyVar Tol=1;AnyVar One=1;AnyString Label=\"M1\";AnyVar HipX=0;sRel={1,0,0};};\
         AnyRefNode M2={#var sRel={0,0,0};AnyVar Tol=2;AnyString Label=\"M2\";AnyVar KneeX=0;};"
    );
    assert_eq!(unit.templates.len(), 1);
}

#[test]
fn template_argument_errors() {
    let unit = unit(
        r#"//- /m/main.any
#class_template T (A) { AnyVar a = A; };
T x (B = 2) = {};
"#,
    );
    assert_eq!(
        codes(&unit),
        ["template-argument-unknown", "template-argument-missing"]
    );
}

#[test]
fn unknown_directive_in_active_code_is_an_error_but_not_when_inactive() {
    let unit = unit(
        r#"//- /m/main.any
#if 0
#NOT_SUPPORTED__+++
#endif
#ERROR_here
"#,
    );
    assert_eq!(codes(&unit), ["unknown-directive"]);
}

#[test]
fn missing_main_file() {
    let files = MemoryFiles::new();
    let unit = preprocess(&files, "/nowhere.main.any", &Options::default());
    assert_eq!(codes(&unit), ["include-not-found"]);
}

#[test]
fn typed_reference_parameters_become_reference_members() {
    let unit = unit(
        r#"//- /m/main.any
#class_template Contact (AnyRefFrame &Base, SHOW = 0) {
  Base = { AnyRefNode N = {}; };
  #if SHOW
  AnyVar shown = 1;
  #endif
};
Contact C (Base = Seg.Node, SHOW = 1) = { AnySeg Seg = {}; };
"#,
    );
    assert!(unit.diagnostics.is_empty(), "{:?}", unit.diagnostics);
    assert_eq!(
        squash(&unit.text),
        "AnyFolder C={AnyRefFrame&Base=Seg.Node;Base={AnyRefNode N={};};AnyVar shown=1;AnySeg Seg={};};"
    );
}

#[test]
fn a_directive_right_after_a_macro_use_is_still_a_directive() {
    let unit = unit(
        r#"//- /m/main.any
#define LOCAL(x,y,z) sRel = {x,y,z};
AnyRefNode N = {LOCAL(1, 2, 3) #include "draw.any"};
#define CODE(name) AnyVar name = 1;
#include "list.any"
#undef CODE
CODE(after)
//- /m/draw.any
AnyDrawNode drw = {};
//- /m/list.any
CODE(a)
CODE(b)
"#,
    );
    assert!(unit.diagnostics.is_empty(), "{:?}", unit.diagnostics);
    assert_eq!(
        squash(&unit.text),
        "AnyRefNode N={sRel={1,2,3};AnyDrawNode drw={};};AnyVar a=1;AnyVar b=1;CODE(after)"
    );
}

#[test]
fn path_values_expand_macros_and_other_paths() {
    let unit = unit(
        r#"//- /m/main.any
#define DIRNAME ANYBODY_NAME_MAINFILEDIR
#define DATASET "Set1"
#path DATA "<ANYBODY_PATH_MAINFILEDIR>/" + DATASET
#path COPY DATA
#path BAD 12
#include "<COPY>/x.any"
n = DIRNAME;
//- /m/Set1/x.any
x = 1;
"#,
    );
    assert_eq!(codes(&unit), ["preprocessor-syntax"]);
    assert_eq!(squash(&unit.text), "x=1;n=\"m\";");
}

#[test]
fn a_parameter_list_after_a_blank_is_one_when_the_body_uses_it() {
    let unit = unit(
        "//- /m/main.any
#define WRAP (Text) AnyString S = Text;
#define ANGLE (30*pi/180)
#define ALIAS (Other)
WRAP (\"x\")
AnyVar A = ANGLE;
AnyVar B = ALIAS;
",
    );
    assert_eq!(
        squash(&unit.text),
        "AnyString S=\"x\";AnyVar A=(30*pi/180);AnyVar B=(Other);"
    );
}

#[test]
fn windows_includes_ignore_case_and_name_one_file_once() {
    // On Windows the same file reached by several spellings is one file: the include guard
    // holds, the includes point at one file with the spelling on disk.
    let files = MemoryFiles::new().with_style(anyscript_syntax::source::PathStyle::Windows);
    let mut files = files;
    files.insert(
        "C:/m/Main.any",
        "#include \"Model\\segs.ANY\"\n#include \"model/SEGS.any\"\n#include \"c:\\M\\Model\\Segs.any\"\nMain = {};\n",
    );
    files.insert(
        "C:/m/Model/Segs.any",
        "#ifndef SEGS_ANY\n#define SEGS_ANY\nAnyVar Segs = 1;\n#endif\n",
    );
    let unit = preprocess(&files, "c:\\m\\main.any", &Options::default());
    assert!(unit.diagnostics.is_empty(), "{:?}", unit.diagnostics);
    assert_eq!(squash(&unit.text), "AnyVar Segs=1;Main={};");
    assert_eq!(unit.includes.len(), 3);
    let targets: Vec<&str> = unit
        .includes
        .iter()
        .map(|include| unit.file(include.to.expect("found")).path.as_str())
        .collect();
    assert_eq!(targets, ["C:/m/Model/Segs.any"; 3]);
    assert_eq!(unit.includes[0].to, unit.includes[2].to);
}
