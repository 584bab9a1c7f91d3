//! The formatter on broken and odd text: a model that uses most constructs, cut, spliced and
//! sprinkled with brackets, quotes, comment openers, directives and line ends. On every variant
//! the safety check must accept the result (a rejection is a formatter bug, even though
//! `format` would then safely return the input) and formatting must be idempotent.

use anyscript_fmt::{FormatOptions, format, format_edits, try_format};

const MODEL: &str = r#"// A model that uses most constructs.
#ifndef MODEL_ANY
#define MODEL_ANY
#define ZEROS(M,N) (0.0*iarr(1,M)'*{iarr(1,N)})
#define BODY Main = { \
    AnyVar x = 1; \
  }
#path OUT "<ANYBODY_PATH_MAINFILEDIR>/Output"

Main = {
  AnyFolder Model={
    AnySeg Seg = {
      Mass=1;Jii={0.1,0.1,0.1}; // inertia
      r0 = ..Sign*-0.013*{1,0,0}';
      AnyRefNode Node ={sRel={0,0.1,0};ARel=RotMat(pi/2,z);};
      /* a block
         comment */
    };
    AnyRevoluteJoint Jnt = {
      AnyRefFrame& ref0 = .Seg.Node;
      AnyRefFrame &ref1 = Main.Ground;
      Axis=z;
    };
    viewMuscle = {#include "draw.any"};
    Axes0 = .Axes1
    #if BM_ARM == 1
    * RotMat(pi,y)
    #else
    * RotMat(0,y)
    #endif
    ;
    AnyVar a ??= 2; AnyVar b = 3;
    Tpl T(A=1, B = {1,2}) = {};
    SOME_MACRO(x)
    #var AnyVar V = #default;
    Name##_000 = "a  b <MACRO> \path\";
  };
  #class_template Tpl (A, B = 2, AnyFolder &C = .X) = {
    AnyVar v = A;
  };
  AnyBodyStudy Study =
  {
    AnyFolder &Model = .Model;
    nStep = 10;
  };
};
#endif#endif
§AnyVar§ M§ = 0.5§8§;
#NOT_SUPPORTED__+++
"#;

const PIECES: &[&str] = &[
    "{",
    "}",
    "(",
    ")",
    "\"",
    "/*",
    "*/",
    "//",
    ";",
    ",",
    "=",
    "&",
    "'",
    "\n",
    "\r\n",
    " ",
    "\t",
    "\\\n",
    "\\",
    "#if A\n",
    "#else",
    "#endif",
    "#define X \\\n",
    "#include \"a\"",
    "#FOO ",
    "#NAME",
    "??=",
    "§",
    "¨",
];

/// A xorshift generator: the variants are the same on every run.
struct Rng(u64);

impl Rng {
    fn below(&mut self, n: usize) -> usize {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 % n.max(1) as u64) as usize
    }
}

fn boundary_at_or_before(text: &str, mut at: usize) -> usize {
    while !text.is_char_boundary(at) {
        at -= 1;
    }
    at
}

fn mutate(rng: &mut Rng, text: &str) -> String {
    let mut text = text.to_owned();
    for _ in 0..1 + rng.below(8) {
        let at = boundary_at_or_before(&text, rng.below(text.len() + 1));
        match rng.below(5) {
            0 | 1 => text.insert_str(at, PIECES[rng.below(PIECES.len())]),
            2 => {
                let end = boundary_at_or_before(&text, (at + rng.below(80)).min(text.len()));
                text.replace_range(at..end, "");
            }
            3 => text.truncate(at),
            _ => {
                if let Some(index) = text[at..].find('\n') {
                    text.replace_range(at + index..at + index + 1, " ");
                }
            }
        }
    }
    text
}

fn check(text: &str, options: &FormatOptions) {
    let once = match try_format(text, options) {
        Ok(once) => once,
        Err(error) => panic!("{error}\ninput: {text:?}"),
    };
    assert_eq!(format(&once, options), once, "not idempotent on {text:?}");
    assert_eq!(format_edits(&once, options), [], "edits on formatted text");
}

#[test]
fn mutated_models_format_safely_and_idempotently() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let crlf = MODEL.replace('\n', "\r\n");
    let options = [
        FormatOptions::default(),
        FormatOptions {
            indent_width: 4,
            use_tabs: false,
        },
        FormatOptions {
            indent_width: 2,
            use_tabs: true,
        },
    ];
    let tree = anyscript_syntax::parse::parse(MODEL);
    let errors = anyscript_syntax::parse::syntax_errors(&tree, MODEL);
    assert!(errors.is_empty(), "the model parses: {errors:?}");
    for options in &options {
        check(MODEL, options);
        check(&crlf, options);
    }
    for round in 0..2000 {
        let base = if round % 4 == 0 { &crlf } else { MODEL };
        let variant = mutate(&mut rng, base);
        check(&variant, &options[round % options.len()]);
    }
}

#[test]
fn pathological_inputs() {
    let options = FormatOptions::default();
    for text in [
        "{".repeat(3000),
        "}".repeat(3000),
        "({[".repeat(1000),
        "/*".to_owned(),
        "\"".to_owned(),
        "#define A \\".to_owned(),
        "#define A \\\n".to_owned(),
        "\r".repeat(10),
        "\r\n\r\n \t \r\n".to_owned(),
        "x = \"abc   \n#define S \"s   \n".to_owned(),
        "A = {\n  x = 1;\n  };          #FOO   \n  y = 2;\n};\n".to_owned(),
    ] {
        check(&text, &options);
    }
}
