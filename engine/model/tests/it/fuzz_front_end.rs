//! Bad input never panics: truncated, shuffled and spliced variants of corpus-like models go
//! through the whole front end (preprocessor, unit parse, model, evaluation, checks). The
//! variants come from a fixed-seed generator, so a failure reproduces.

use anyscript_model::analysis::{AnalysisOptions, analyze};
use anyscript_syntax::source::MemoryFiles;

/// A small model that uses most constructs: includes, conditionals, macros, paths, class
/// templates, references, re-opens, arrays, calls.
const MODEL: &str = r#"//- /m/main.any
#include "defs.any"
#define SCALE(x) (x)*FACTOR
#path DATA "Data"
#class_template Marker (NAME, __CLASS__ = AnyRefNode, AnyRefFrame &Base) {
  #var sRel = {0, 0, 0};
  AnyVar W = 1;
  AnyString Label = #__NAME__;
  AnyVar NAME##Weight = W;
  Base = { AnyRefNode Extra = {}; };
};
Main = {
  AnyFolder Model = {
    AnyFixedRefFrame Ground = { AnyRefNode Origin = { sRel = {0, 0, 0}; }; };
    AnySeg Arm = {
      Mass = 2; Jii = {0.1, 0.1, 0.1}*SCALE(2);
      AnyRefNode Elbow = { sRel = {0.3, 0, 0}; ARel = RotMat(pi/2, z); };
      #include "<DATA>/nodes.any"
    };
    AnyRevoluteJoint J = { Axis = z; AnyRefFrame &G = .Ground.Origin; AnyRefFrame &A = .Arm.Elbow; };
    Marker M (NAME = Hip, Base = .Arm) = { sRel = {1, 0, 0}; };
#if USE_DRIVER
    AnyKinEqSimpleDriver D = { AnyRevoluteJoint &J = .J; DriverPos = {0}; DriverVel = {1}; };
#else
    AnyVar NoDriver = iffun(1, 2, 3)/FACTOR;
#endif
  };
  Model.Arm = { AnyRefNode Wrist = { sRel = .Elbow.sRel*2; }; };
  AnyBodyStudy Study = { AnyFolder &Model = .Model; Gravity = {0, -9.81, 0}; nStep = 10; };
};
//- /m/defs.any
#ifndef DEFS
#define DEFS
#define FACTOR 2.0
#define USE_DRIVER 1
#endif
//- /m/Data/nodes.any
AnyRefNode Shoulder = { sRel = {-0.3, 0, 0}; };
"#;

/// A linear congruential generator: enough randomness, no dependency, fixed sequence.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.0 >> 33
    }
    fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            (self.next() as usize) % n
        }
    }
}

fn files_of(fixture: &str) -> Vec<(String, String)> {
    let mut files = Vec::new();
    for chunk in fixture.split("//- ").filter(|chunk| !chunk.is_empty()) {
        let (path, text) = chunk.split_once('\n').unwrap_or((chunk, ""));
        files.push((path.trim().to_owned(), text.to_owned()));
    }
    files
}

fn run(files: &[(String, String)]) {
    let mut memory = MemoryFiles::new();
    for (path, text) in files {
        memory.insert(path, text);
    }
    let analysis = analyze(&memory, "/m/main.any", &AnalysisOptions::default());
    for diagnostic in &analysis.diagnostics {
        let file = analysis.file(diagnostic.file);
        assert!(
            diagnostic.range.start <= diagnostic.range.end,
            "{diagnostic:?}"
        );
        assert!(
            diagnostic.range.end <= file.text.len(),
            "{diagnostic:?} past the end of {}",
            file.path
        );
        assert!(
            file.text.is_char_boundary(diagnostic.range.start)
                && file.text.is_char_boundary(diagnostic.range.end)
        );
    }
}

fn truncate_at_char(text: &str, at: usize) -> &str {
    let mut at = at.min(text.len());
    while !text.is_char_boundary(at) {
        at -= 1;
    }
    &text[..at]
}

#[test]
fn the_base_model_is_clean() {
    let mut memory = MemoryFiles::new();
    for (path, text) in files_of(MODEL) {
        memory.insert(&path, &text);
    }
    let analysis = analyze(&memory, "/m/main.any", &AnalysisOptions::default());
    let messages: Vec<_> = analysis
        .diagnostics
        .iter()
        .filter(|d| d.severity == anyscript_syntax::diagnostics::Severity::Error)
        .map(|d| format!("{}: {}", d.code, d.message))
        .collect();
    assert!(messages.is_empty(), "{messages:#?}");
}

#[test]
fn truncated_files_never_panic() {
    let base = files_of(MODEL);
    let mut rng = Rng(1);
    for _ in 0..300 {
        let mut files = base.clone();
        let which = rng.below(files.len());
        let cut = rng.below(files[which].1.len() + 1);
        files[which].1 = truncate_at_char(&files[which].1, cut).to_owned();
        run(&files);
    }
}

#[test]
fn shuffled_and_spliced_lines_never_panic() {
    let base = files_of(MODEL);
    let mut rng = Rng(7);
    for round in 0..300 {
        let mut files = base.clone();
        let which = rng.below(files.len());
        let mut lines: Vec<String> = files[which].1.lines().map(str::to_owned).collect();
        match round % 4 {
            0 => {
                for i in (1..lines.len()).rev() {
                    let j = rng.below(i + 1);
                    lines.swap(i, j);
                }
            }
            1 => {
                if !lines.is_empty() {
                    let i = rng.below(lines.len());
                    lines.remove(i);
                }
            }
            2 => {
                if !lines.is_empty() {
                    let i = rng.below(lines.len());
                    let j = rng.below(lines.len());
                    let line = lines[i].clone();
                    lines.insert(j, line);
                }
            }
            _ => {
                // Splice random bytes of the model's own characters into a line.
                let alphabet: Vec<char> = "{}();,.=&#\"<>*/'^-+[]§¨ \n\\AnyVar".chars().collect();
                if !lines.is_empty() {
                    let i = rng.below(lines.len());
                    let noise: String = (0..rng.below(8) + 1)
                        .map(|_| alphabet[rng.below(alphabet.len())])
                        .collect();
                    let at = rng.below(lines[i].len() + 1);
                    let at = truncate_at_char(&lines[i], at).len();
                    lines[i].insert_str(at, &noise);
                }
            }
        }
        files[which].1 = lines.join("\n");
        run(&files);
    }
}

#[test]
fn pathological_inputs_never_panic_or_hang() {
    let cases = [
        "#include \"main.any\"".to_owned(),
        "#define A A B\n#define B A\nMain = { AnyVar x = A; };".to_owned(),
        "#class_template T (X) { T Inner (X = X) = {}; };\nMain = { T t (X = 1) = {}; };"
            .to_owned(),
        "Main = {".repeat(500),
        "{".repeat(2000),
        "AnyVar x = ((((((((((((((((((((1))))))))))))))))))));".repeat(50),
        "#if\n#else\n#else\n#endif\n#endif".to_owned(),
        "Main = { AnyFolder &A = .B; AnyFolder &B = .A; A.x = 1; B = { C = {}; }; };".to_owned(),
        "\u{feff}Main = { AnyString s = \"unterminated; };".to_owned(),
        String::from_utf8_lossy(&[0xff, 0xfe, 0x00, 0x41]).into_owned(),
    ];
    for text in cases {
        run(&[("/m/main.any".to_owned(), text)]);
    }
}
