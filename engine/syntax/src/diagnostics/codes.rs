//! The registry of diagnostic codes: every code the engine and the tools emit, declared once
//! with its default severity, a one-line description and a short model that triggers it.
//!
//! [`Diagnostic`](super::Diagnostic)'s constructors check their code against this registry in
//! debug builds, so a test that reaches an unregistered code fails. `docs/diagnostics.md` is
//! generated from it ([`markdown`]); a test keeps the committed file in step.

use super::Severity;

/// The part of the tools that emits a code.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Origin {
    /// The file parse and the unit parse.
    Syntax,
    /// Includes, conditionals, macros and class templates.
    Preprocessor,
    /// Names, classes, members and references of the model tree.
    Model,
    /// Load-time values.
    Evaluation,
    /// The data files and C3D files a model reads at load time.
    DataFiles,
    /// The load-time checks of a study's mechanical system.
    Mechanics,
    /// Running a study.
    Run,
    /// `lsp-check`'s checks of test files.
    Checker,
}

impl Origin {
    /// A heading for the documentation.
    pub fn title(self) -> &'static str {
        match self {
            Origin::Syntax => "Syntax",
            Origin::Preprocessor => "Preprocessor",
            Origin::Model => "Model: names, classes, members and references",
            Origin::Evaluation => "Load-time values",
            Origin::DataFiles => "Data files",
            Origin::Mechanics => "Mechanical system (at load time)",
            Origin::Run => "Study runs",
            Origin::Checker => "lsp-check test files",
        }
    }
}

/// One diagnostic code.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Code {
    /// The stable code, in kebab case (`unresolved-object`).
    pub name: &'static str,
    /// The severity it is emitted with, unless the place that emits it says otherwise.
    pub severity: Severity,
    /// The part of the tools that emits it.
    pub origin: Origin,
    /// What it means, in one line.
    pub description: &'static str,
    /// A short model (or test file) that triggers it; several files are each introduced by a
    /// line `//- name`.
    pub example: &'static str,
}

const fn code(
    name: &'static str,
    severity: Severity,
    origin: Origin,
    description: &'static str,
    example: &'static str,
) -> Code {
    Code {
        name,
        severity,
        origin,
        description,
        example,
    }
}

use Origin::*;
use Severity::{Error, Info, Warning};

/// Every code, grouped by origin and sorted by name within a group.
pub const CODES: &[Code] = &[
    // Syntax.
    code(
        "nesting-too-deep",
        Error,
        Syntax,
        "Braces, brackets, parentheses or operators nest deeper than the tools follow (4,000 levels of syntax tree: some 1,300 folders, 2,000 brackets or a sum of 4,000 terms); the file or model is not analysed further.",
        "Main = {\n  AnyVar x = ((((((((((((((((((((1))))))))))))))))))));\n};\n//  ...but 2,000 or more '(' deep",
    ),
    code(
        "syntax-error",
        Error,
        Syntax,
        "The text does not parse: a missing ';', an unclosed '{', string or comment, a stray token.",
        "Main = {\n  AnyVar a = 1\n};",
    ),
    // Preprocessor.
    code(
        "expansion-limit",
        Error,
        Preprocessor,
        "A macro use expands to more than 100,000 tokens or 10,000 expansions, or macros nest more than 400 deep in it (the rest of the use is not expanded); or the unit grew past 10 million tokens (the rest is not read).",
        "#define A0 0,0,0,0,0,0,0,0,0,0\n#define A1 A0,A0,A0,A0,A0,A0,A0,A0,A0,A0\n#define A2 A1,A1,A1,A1,A1,A1,A1,A1,A1,A1\n#define A3 A2,A2,A2,A2,A2,A2,A2,A2,A2,A2\n#define A4 A3,A3,A3,A3,A3,A3,A3,A3,A3,A3\n#define A5 A4,A4,A4,A4,A4,A4,A4,A4,A4,A4\n#define A6 A5,A5,A5,A5,A5,A5,A5,A5,A5,A5\n#define A7 A6,A6,A6,A6,A6,A6,A6,A6,A6,A6\nMain = { AnyIntArray a = {A7}; };",
    ),
    code(
        "include-cycle",
        Error,
        Preprocessor,
        "A file includes itself, directly or through other files.",
        "// main.any\n#include \"main.any\"\nMain = {};",
    ),
    code(
        "include-not-found",
        Error,
        Preprocessor,
        "An `#include` or `#import` names a file that does not exist.",
        "#include \"Missing.any\"\nMain = {};",
    ),
    code(
        "macro-arguments",
        Error,
        Preprocessor,
        "A function-like macro is called with the wrong number of arguments, or its `(` is not closed.",
        "#define TWICE(x) (2*(x))\nMain = { AnyVar a = TWICE(1, 2); };",
    ),
    code(
        "possible-typo",
        Warning,
        Preprocessor,
        "A name is neither declared nor known, but is close to one that is: in an `#if` (where it counts as 0) or in the model.",
        "#define USE_MUSCLES 1\n#if USE_MUSCLE\n#endif\nMain = {};",
    ),
    code(
        "preprocessor-expression",
        Error,
        Preprocessor,
        "The condition of an `#if` or `#elif` is no valid expression.",
        "#if 1 =\n#endif\nMain = {};",
    ),
    code(
        "preprocessor-syntax",
        Error,
        Preprocessor,
        "A directive is written wrongly: `#include` without a quoted file name, `#define` without a name, `#path` without a value.",
        "#include Missing.any\nMain = {};",
    ),
    code(
        "template-argument-missing",
        Error,
        Preprocessor,
        "A class template instance does not give an argument that has no default.",
        "#class_template Node(DX) { AnyVec3 sRel = {DX, 0, 0}; };\nMain = { Node N = {}; };",
    ),
    code(
        "template-argument-unknown",
        Error,
        Preprocessor,
        "A class template instance gives an argument the template does not have.",
        "#class_template Node(DX) { AnyVec3 sRel = {DX, 0, 0}; };\nMain = { Node N(DX = 1, DY = 2) = {}; };",
    ),
    code(
        "template-redefined",
        Error,
        Preprocessor,
        "A `#class_template` of a name an earlier one already has: AnyBody keeps no two templates of one name.",
        "#class_template Node(DX) { AnyVec3 sRel = {DX, 0, 0}; };\n#class_template Node(DY) { AnyVec3 sRel = {0, DY, 0}; };\nMain = {};",
    ),
    code(
        "template-syntax",
        Error,
        Preprocessor,
        "A `#class_template` definition or instance is written wrongly, or templates instantiate each other without end.",
        "#class_template Node(DX)\nMain = {};",
    ),
    code(
        "unbalanced-conditional",
        Error,
        Preprocessor,
        "An `#else`, `#elif` or `#endif` without its `#if`, or a file that closes a conditional it did not open.",
        "Main = {};\n#endif",
    ),
    code(
        "unknown-directive",
        Error,
        Preprocessor,
        "A `#word` at the start of a line is no directive.",
        "#inlcude \"Model.any\"\nMain = {};",
    ),
    code(
        "unknown-path-macro",
        Error,
        Preprocessor,
        "An include path uses a `<NAME>` that no `#path` defines.",
        "#path MODEL_DIR \"Model\"\n#include \"<MODEL_DIRS>/Model.any\"\nMain = {};",
    ),
    code(
        "unterminated-conditional",
        Error,
        Preprocessor,
        "An `#if` is still open at the end of the file.",
        "#if 1\nMain = {};",
    ),
    // Model.
    code(
        "deprecated-class",
        Warning,
        Model,
        "A class is written by its old name.",
        "Main = { AnyViaPointMuscle M = {}; };",
    ),
    code(
        "deprecated-member",
        Warning,
        Model,
        "A member is written by its old name.",
        "Main = { AnyMuscleModel M = { F0 = 100; Lfbar = 0.1; Lt0 = 0.2; }; };",
    ),
    code(
        "double-initialization",
        Error,
        Model,
        "An object is given a value twice.",
        "Main = { AnyVar a = 1; a = 2; };",
    ),
    code(
        "duplicate-declaration",
        Error,
        Model,
        "A name is declared twice in one object.",
        "Main = { AnyVar a = 1; AnyVar a = 2; };",
    ),
    code(
        "fatal-message",
        Error,
        Model,
        "An `AnyMessage` of type `MSG_ErrorFatal` or `MSG_Error` is raised at load time (`TriggerPreProcess` true).",
        "Main = {\n  AnyMessage Stop = {\n    TriggerPreProcess = On;\n    Type = MSG_ErrorFatal;\n    Message = \"This combination is not allowed\";\n  };\n};",
    ),
    code(
        "folder-assignment-expected",
        Error,
        Model,
        "A folder or object is assigned with `=` where AnyScript expects a reference `Type &Name = ...;`.",
        "Main = {\n  AnySeg Arm = { Mass = 1; Jii = {1, 1, 1}; };\n  AnySeg Copy = Arm;\n};",
    ),
    code(
        "implicit-folder",
        Warning,
        Model,
        "A re-opened name that nothing declares makes a new folder.",
        "Main = {\n  Drivers = { AnyVar a = 1; };\n};",
    ),
    code(
        "initialization-denied",
        Error,
        Model,
        "A member that only the system sets (a study's `t`, an output) is given a value.",
        "Main = { AnyBodyStudy Study = { t = 1; }; };",
    ),
    code(
        "obligatory-member-missing",
        Error,
        Model,
        "An object lacks a member its class requires (a segment's `Mass`, a variable's value) or a reference input it cannot do without (a driver's measure, a muscle's strength model).",
        "Main = { AnyVar Length; };",
    ),
    code(
        "placeholder",
        Error,
        Model,
        "A `<Placeholder>` left by the class inserter stands where a name or value belongs.",
        "Main = { AnyVar <ObjectName> = 1; };",
    ),
    code(
        "reference-class",
        Error,
        Model,
        "A reference refers to an object whose class is neither its declared class nor derived from it.",
        "Main = {\n  AnyFolder F = {};\n  AnySeg &S = F;\n};",
    ),
    code(
        "reference-cycle",
        Error,
        Model,
        "References refer to each other in a cycle.",
        "Main = { AnyRefNode &A = B; AnyRefNode &B = A; };",
    ),
    code(
        "shadows-builtin",
        Warning,
        Model,
        "A declaration hides a built-in constant or function.",
        "Main = { AnyVar pi = 3; };",
    ),
    code(
        "unknown-class",
        Error,
        Model,
        "A declaration names a class that does not exist.",
        "Main = { AnyBone B = {}; };",
    ),
    code(
        "unknown-macro",
        Error,
        Model,
        "A bare name or call stands as a statement, and no macro of that name is defined.",
        "Main = {\n  DRAW_NODES;\n};",
    ),
    code(
        "unknown-member",
        Error,
        Model,
        "A member is assigned that the class does not have: its member list is complete, or the name is a near miss of a known member or of an object declared beside it (docs/contracts.md §1.3).",
        "Main = { AnyRefNode N = { sRell = {0, 0, 0}; }; };",
    ),
    code(
        "unknown-member-unverified",
        Warning,
        Model,
        "A member is assigned that a class known only in part may not have, and nothing known is close to it: it may be a built-in member the catalog lacks.",
        "Main = { AnyBodyStudy Study = { MyOwnSetting = 10; }; };",
    ),
    code(
        "unknown-name-unverified",
        Warning,
        Model,
        "A name is read that neither its object declares nor its class, known only in part, lists, and nothing known is close to it: it may be a built-in member the catalog lacks, or a name that exists nowhere.",
        "Main = { AnyBodyStudy Study = { tEnd = tFinal; }; };",
    ),
    code(
        "unresolved-object",
        Error,
        Model,
        "A name or path does not resolve to an object, and no built-in member can carry it (docs/contracts.md §1.3).",
        "Main = { AnyVar a = b; };",
    ),
    // Evaluation.
    code(
        "division-by-zero",
        Error,
        Evaluation,
        "A load-time value divides by zero.",
        "Main = { AnyVar a = 1/0; };",
    ),
    code(
        "eval-cycle",
        Error,
        Evaluation,
        "A value depends on itself.",
        "Main = { AnyVar a = a + 1; };",
    ),
    code(
        "function-arguments",
        Error,
        Evaluation,
        "A built-in function, or a transformation called like one, is given the wrong number of arguments.",
        "Main = { AnyVar a = sin(1, 2); };",
    ),
    code(
        "index-out-of-range",
        Error,
        Evaluation,
        "A load-time value is indexed past its end (or with a negative or fractional index).",
        "Main = { AnyVar a = {1, 2}[2]; };",
    ),
    code(
        "int-fraction",
        Warning,
        Evaluation,
        "An `AnyInt` is given a number with a fraction. What AnyBody makes of it (an error, or rounding) is not established, so it is a warning.",
        "Main = { AnyInt i = 1.5; };",
    ),
    code(
        "transform-fit",
        Error,
        Evaluation,
        "A landmark-fitted transformation cannot be computed from its points (too few, or all in a plane).",
        "Main = {\n  AnyFunTransform3DLin2 Flat = {\n    Points0 = {{0,0,0},{1,0,0},{0,1,0},{1,1,0}};\n    Points1 = Points0;\n    Mode = VTK_LANDMARK_AFFINE;\n  };\n  AnyVec3 p = Flat({0, 0, 0});\n};",
    ),
    code(
        "wrong-dimension",
        Error,
        Evaluation,
        "A member that must be a 3-vector or a 3x3 matrix has a value of another shape, or an operator is applied to two values whose shapes do not fit (`{1, 2, 3} + {1, 2}`, a matrix product whose inner sizes differ).",
        "Main = { AnyVec3 v = {1, 2}; };",
    ),
    code(
        "wrong-type",
        Error,
        Evaluation,
        "A value class is given a value of a type it cannot hold: a string in an `AnyVar`, a number in an `AnyString`, a vector in an `AnyVar`. Only a literal or a value the evaluator computed counts.",
        "Main = { AnyVar b = \"text\"; };",
    ),
    // Data files.
    code(
        "bvh-unreadable",
        Error,
        DataFiles,
        "An `AnyInputBVH` file is not a BVH file (its line is named), or the object's settings cannot be used with it.",
        "//- main.any\nMain = { AnyInputBVH BVH = { FileName = \"Walk.bvh\"; }; };\n//- Walk.bvh\nnot a BVH file",
    ),
    code(
        "c3d-unreadable",
        Error,
        DataFiles,
        "An `AnyInputC3D` file cannot be read, or holds nothing the model can use.",
        "//- main.any\nMain = { AnyInputC3D C3D = { FileName = \"Trial.c3d\"; }; };\n//- Trial.c3d\nnot a C3D file",
    ),
    code(
        "data-file-malformed",
        Error,
        DataFiles,
        "A data file a model reads at load time (an `AnyInputFile`'s) is not a table of numbers: a row holds a field that is no number, or another count of columns than the first row.",
        "//- main.any\nMain = { AnyInputFile Angles = { FileName = \"Angles.txt\"; }; };\n//- Angles.txt\nt,Knee\n0.0, 0.1\n0.1, x\n",
    ),
    code(
        "data-file-not-found",
        Error,
        DataFiles,
        "A data file a model reads at load time cannot be opened (a warning for a surface file).",
        "Main = { AnyFunInterpol F = { Type = PiecewiseLinear; FileName = \"Missing.txt\"; }; };",
    ),
    // Mechanics.
    code(
        "kinematically-indeterminate",
        Warning,
        Mechanics,
        "A study has too few (or too many) kinematic constraints for its degrees of freedom.",
        "Main = {\n  AnyFolder Model = {\n    AnyFixedRefFrame Ground = { AnyRefNode Hinge = { sRel = {0, 0, 0}; }; };\n    AnySeg Arm = {\n      Mass = 1; Jii = {0.01, 0.01, 0.01};\n      AnyRefNode End = { sRel = {-0.2, 0, 0}; };\n    };\n    AnyRevoluteJoint Hinge = {\n      Axis = z;\n      AnyRefFrame &Ground = .Ground.Hinge;\n      AnyRefNode &Arm = .Arm.End;\n    };\n  };\n  AnyBodyStudy Study = { AnyFolder &Model = .Model; tEnd = 1; nStep = 2; };\n};",
    ),
    code(
        "statically-indeterminate",
        Warning,
        Mechanics,
        "A study has more reaction forces than rigid-body degrees of freedom.",
        "Main = {\n  AnyFolder Model = {\n    AnyFixedRefFrame Ground = { AnyRefNode Hinge = { sRel = {0, 0, 0}; }; };\n    AnySeg Arm = {\n      Mass = 1; Jii = {0.01, 0.01, 0.01};\n      AnyRefNode End = { sRel = {-0.2, 0, 0}; };\n    };\n    AnyRevoluteJoint Hinge = {\n      Axis = z;\n      AnyRefFrame &Ground = .Ground.Hinge;\n      AnyRefNode &Arm = .Arm.End;\n    };\n    AnyKinEqSimpleDriver Motion = {\n      AnyRevoluteJoint &Joint = .Hinge;\n      DriverPos = {0}; DriverVel = {1};\n    };\n    AnyReacForce Support = { AnyRevoluteJoint &Joint = .Hinge; };\n  };\n  AnyBodyStudy Study = { AnyFolder &Model = .Model; tEnd = 1; nStep = 2; };\n};",
    ),
    // Runs.
    code(
        "study-run",
        Error,
        Run,
        "A message of a study run at the place it names; its severity is the message's (error, warning or notice).",
        "// Run Main.Study.Kinematics of the kinematically-indeterminate example: the run's\n// error about too few constraints is reported at the study.",
    ),
    // Checker.
    code(
        "expected-error-not-found",
        Error,
        Checker,
        "A test file's header expects an error (`expect_errors`) that the load does not give.",
        "// expect_errors = ['Unresolved object']\nMain = {};",
    ),
    code(
        "test-header",
        Warning,
        Checker,
        "A test file's AnyPyTools header cannot be read (not valid Python, or of the wrong form).",
        "// define = {'A': \nMain = {};",
    ),
];

/// The registered code `name`.
pub fn lookup(name: &str) -> Option<&'static Code> {
    CODES.iter().find(|code| code.name == name)
}

/// Whether `name` is a registered code.
pub fn is_registered(name: &str) -> bool {
    lookup(name).is_some()
}

/// `docs/diagnostics.md`: every code with its severity, description and example, by origin.
pub fn markdown() -> String {
    let mut out = String::from(
        "# Diagnostic codes\n\n\
         Every diagnostic the engine, `lsp-check` and the language server emit carries one of \
         these codes.\n\
         This file is generated from `engine/syntax/src/diagnostics/codes.rs`; \
         regenerate it with `UPDATE_DOCS=1 cargo test -p anyscript-syntax`.\n",
    );
    let mut origin = None;
    for code in CODES {
        if origin != Some(code.origin) {
            origin = Some(code.origin);
            out.push_str(&format!("\n## {}\n", code.origin.title()));
        }
        out.push_str(&format!(
            "\n### `{}`\n\n{}: {}\n\n```anyscript\n{}\n```\n",
            code.name,
            severity_name(code.severity),
            code.description,
            code.example
        ));
    }
    out
}

fn severity_name(severity: Severity) -> &'static str {
    match severity {
        Error => "Error",
        Warning => "Warning",
        Info => "Info",
    }
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;

    #[test]
    fn codes_are_unique_kebab_case_and_grouped_by_origin() {
        for (i, code) in CODES.iter().enumerate() {
            assert!(
                code.name.split('-').all(|word| !word.is_empty()
                    && word
                        .chars()
                        .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit())),
                "{} is not kebab case",
                code.name
            );
            assert!(
                CODES[..i].iter().all(|earlier| earlier.name != code.name),
                "{} is registered twice",
                code.name
            );
            assert!(
                !code.description.contains('\n') && code.description.ends_with('.'),
                "{}: the description is one sentence on one line",
                code.name
            );
            assert!(
                !code.example.trim().is_empty(),
                "{} has no example",
                code.name
            );
        }
        for pair in CODES.windows(2) {
            assert!(
                (pair[0].origin, pair[0].name) < (pair[1].origin, pair[1].name),
                "{} and {} are out of order",
                pair[0].name,
                pair[1].name
            );
        }
    }

    /// `docs/diagnostics.md` is what the registry gives; `UPDATE_DOCS=1` rewrites it.
    #[test]
    fn the_committed_documentation_is_the_registrys() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/diagnostics.md");
        let expected = markdown();
        if std::env::var_os("UPDATE_DOCS").is_some() {
            std::fs::write(&path, &expected).expect("docs/diagnostics.md is writable");
            return;
        }
        let committed = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            committed == expected,
            "docs/diagnostics.md differs from the registry in engine/syntax/src/diagnostics/codes.rs; \
             regenerate it with `UPDATE_DOCS=1 cargo test -p anyscript-syntax`"
        );
    }

    #[test]
    #[cfg(debug_assertions)]
    #[should_panic(expected = "not in the registry")]
    fn an_unregistered_code_cannot_be_emitted() {
        let _ = super::super::Diagnostic::error(
            crate::source::FileId(0),
            0..0,
            "no-such-code",
            "message",
        );
    }
}
