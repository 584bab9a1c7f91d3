//! Seeded mistakes: a small, clean model of a planar arm, spread over seven files with
//! `#include`, a `#define`, a function-like macro, a `#path`, an `#if`/`#else` and a class
//! template, and for each kind of diagnostic the engine emits copies of that model with one
//! mistake put in. Every case says where its diagnostics must be reported (the file, the line
//! of a snippet of the mutated file, the code) and asserts that nothing else is reported; the
//! rendered diagnostics of each group of cases are an insta snapshot. The valid variants must
//! give no diagnostic at all, and `every_code_is_seeded_at_least_once` keeps the cases covering
//! every code.
//!
//! The base model is written for these tests (it is not from a corpus). Its include chain is
//! `Arm.main.any` -> `Model/Model.any` -> `Model/Segments.any` -> `Model/Nodes/ElbowNodes.any`,
//! so that a mistake in `ElbowNodes.any` is three includes deep. What the engine does not yet
//! report right is in `SEEDED-MISTAKES-OPEN.md` beside this file.

use std::collections::BTreeMap;

use engine::analysis::{AnalysisOptions, analyze};
use engine::diagnostics::{Severity, codes};
use engine::source::MemoryFiles;

/// Every file of the model lives under this folder.
const ROOT: &str = "/arm/";
/// The main file, relative to [`ROOT`].
const MAIN: &str = "Arm.main.any";

const ARM_MAIN: &str = r#"// A planar arm with two segments: the base model of the seeded-mistake tests.
#define USE_MUSCLES 1
#define DEG2RAD(angle) ((angle)*pi/180)
#path MODEL_DIR "Model"

#include "<MODEL_DIR>/Templates.any"

Main = {
  AnyFolder ArmModel = {
    AnyString Description = "Planar arm, shoulder and elbow";
    AnyFixedRefFrame GlobalRef = {
      AnyRefNode Shoulder = {
        sRel = {0, 0, 0};
      };
    };
    #include "<MODEL_DIR>/Model.any"
    AnyFolder Drivers = {
      AnyKinEqSimpleDriver ShoulderMotion = {
        AnyRevoluteJoint &Jnt = ..Jnts.Shoulder;
        DriverPos = {DEG2RAD(-100)};
        DriverVel = {DEG2RAD(30)};
        Reaction.Type = {Off};
      };
      AnyKinEqSimpleDriver ElbowMotion = {
        AnyRevoluteJoint &Jnt = ..Jnts.Elbow;
        DriverPos = {DEG2RAD(90)};
        DriverVel = {DEG2RAD(45)};
        Reaction.Type = {Off};
      };
    };
  };
  AnyBodyStudy ArmStudy = {
    AnyFolder &Model = .ArmModel;
    Gravity = {0.0, -9.81, 0.0};
    tEnd = 1.0;
    nStep = 10;
  };
}; // Main
"#;

const TEMPLATES: &str = r#"// A node on the x axis of the segment it is declared in.
#class_template AxisNode(DX, __CLASS__ = AnyRefNode) {
  sRel = {DX, 0, 0};
};
"#;

const MODEL: &str = r#"// The mechanical parts of the arm.
#include "Segments.any"
#include "Joints.any"
#if USE_MUSCLES
#include "<MODEL_DIR>/Muscles.any"
#else
AnyFolder Muscles = {
  AnyVar Count = 0;
};
#endif
"#;

const SEGMENTS: &str = r#"AnyFolder Segs = {
  AnySeg UpperArm = {
    AnyVar Length = 0.4;
    Mass = 2;
    Jii = {0.005, 0.01, 0.01};
    AnyRefNode ShoulderNode = {
      sRel = {-0.5*.Length, 0, 0};
    };
    AnyRefNode ElbowNode = {
      sRel = {0.5*.Length, 0, 0};
    };
    AnyDrawSeg Drw = {};
  };
  AnySeg ForeArm = {
    Mass = 1.5;
    Jii = {0.004, 0.008, 0.008};
    #include "Nodes/ElbowNodes.any"
    AxisNode HandNode(DX = 0.2) = {};
    AnyDrawSeg Drw = {};
  };
}; // Segs
"#;

const ELBOW_NODES: &str = r#"// The nodes of the forearm near the elbow.
AnyRefNode ElbowNode = {
  sRel = {-0.2, 0, 0};
};
AnyRefNode BicepsInsertion = {
  sRel = .ElbowNode.sRel + {0.05, 0.01, 0};
};
"#;

const JOINTS: &str = r#"AnyFolder Jnts = {
  AnyRevoluteJoint Shoulder = {
    Axis = z;
    AnyRefFrame &Ground = ..GlobalRef.Shoulder;
    AnyRefNode &UpperArmNode = ..Segs.UpperArm.ShoulderNode;
  };
  AnyRevoluteJoint Elbow = {
    Axis = z;
    AnyRefNode &UpperArmNode = ..Segs.UpperArm.ElbowNode;
    AnyRefNode &ForeArmNode = ..Segs.ForeArm.ElbowNode;
  };
};
"#;

const MUSCLES: &str = r#"AnyFolder Muscles = {
  AnyMuscleModel SimpleModel = {
    F0 = 300;
  };
  AnyMuscleViaPoint Biceps = {
    AnyMuscleModel &Model = .SimpleModel;
    AnyRefNode &Origin = ..GlobalRef.Shoulder;
    AnyRefNode &Insertion = ..Segs.ForeArm.BicepsInsertion;
    AnyDrawMuscle Drw = {};
  };
};
"#;

/// The files of the clean model, by path relative to [`ROOT`].
fn base() -> BTreeMap<&'static str, String> {
    [
        (MAIN, ARM_MAIN),
        ("Model/Templates.any", TEMPLATES),
        ("Model/Model.any", MODEL),
        ("Model/Segments.any", SEGMENTS),
        ("Model/Nodes/ElbowNodes.any", ELBOW_NODES),
        ("Model/Joints.any", JOINTS),
        ("Model/Muscles.any", MUSCLES),
    ]
    .into_iter()
    .map(|(path, text)| (path, text.to_owned()))
    .collect()
}

/// Replaces the one occurrence of `from` in `file` by `to`.
///
/// # Panics
/// If `file` is not a file of the model, or `from` does not occur in it exactly once.
fn mutate(files: &mut BTreeMap<&'static str, String>, file: &str, from: &str, to: &str) {
    let text = files
        .get_mut(file)
        .unwrap_or_else(|| panic!("the model has no file {file}"));
    let count = text.matches(from).count();
    assert_eq!(
        count, 1,
        "{from:?} occurs {count} times in {file}, not once"
    );
    *text = text.replacen(from, to, 1);
}

/// The 1-based line of the one occurrence of `snippet` in `text`.
fn line_of(file: &str, text: &str, snippet: &str) -> u32 {
    let count = text.matches(snippet).count();
    assert_eq!(
        count, 1,
        "{snippet:?} occurs {count} times in the mutated {file}, not once"
    );
    let offset = text.find(snippet).expect("counted above");
    1 + text[..offset].matches('\n').count() as u32
}

/// One diagnostic as the cases compare them: the file relative to [`ROOT`], the line, the code.
type Place = (String, u32, &'static str);

/// What `analyze` reports for `files` (and, with `mechanics`, the load-time mechanics): each
/// diagnostic's place, and the diagnostics rendered as `path:line:col severity[code]: message`.
fn run(files: &BTreeMap<&'static str, String>, mechanics: bool) -> (Vec<Place>, Vec<String>) {
    let fixture: String = files
        .iter()
        .map(|(path, text)| format!("//- {ROOT}{path}\n{text}"))
        .collect();
    let provider = MemoryFiles::from_fixture(&fixture);
    let analysis = analyze(
        &provider,
        &format!("{ROOT}{MAIN}"),
        &AnalysisOptions::default(),
    );
    // With `mechanics`, the load-time warnings of the studies too (too few constraints, too
    // many reactions), which the mechanics layer gives; once `analyze` reports them itself they
    // are not counted twice. Like `lsp-check --run`, the mechanics is asked only about a model
    // that loads without errors.
    let mut diagnostics = analysis.diagnostics.clone();
    if mechanics && analysis.error_count() == 0 {
        for diagnostic in engine::mech::load_diagnostics(&analysis) {
            if !diagnostics.contains(&diagnostic) {
                diagnostics.push(diagnostic);
            }
        }
    }
    let mut places = Vec::new();
    let mut rendered = Vec::new();
    for diagnostic in &diagnostics {
        let file = analysis.file(diagnostic.file);
        let path = file
            .path
            .strip_prefix(ROOT)
            .unwrap_or(&file.path)
            .to_owned();
        let at = file.lines.line_col(diagnostic.range.start);
        let severity = match diagnostic.severity {
            Severity::Error => "error",
            Severity::Warning => "warning",
            Severity::Info => "info",
        };
        rendered.push(format!(
            "{path}:{}:{} {severity}[{}]: {}",
            at.line, at.column, diagnostic.code, diagnostic.message
        ));
        places.push((path, at.line, diagnostic.code));
    }
    (places, rendered)
}

/// One seeded mistake.
struct Case {
    /// What the mistake is.
    name: &'static str,
    /// The file to change, the snippet to replace and its replacement.
    edit: (&'static str, &'static str, &'static str),
    /// Each expected diagnostic: the file, a snippet of the mutated file that is on the
    /// diagnostic's line, and the code. Nothing else may be reported.
    expect: &'static [(&'static str, &'static str, &'static str)],
}

/// Runs the cases of one group: every case must report exactly what it expects. Returns the
/// rendered diagnostics of all cases, for the group's snapshot.
fn run_group(cases: &[Case], mechanics: bool) -> String {
    let mut failures = Vec::new();
    let mut snapshot = String::new();
    for case in cases {
        let mut files = base();
        let (file, from, to) = case.edit;
        mutate(&mut files, file, from, to);
        let mut expected: Vec<Place> = case
            .expect
            .iter()
            .map(|&(file, snippet, code)| {
                let text = files
                    .get(file)
                    .unwrap_or_else(|| panic!("the model has no file {file}"));
                (file.to_owned(), line_of(file, text, snippet), code)
            })
            .collect();
        expected.sort();
        let (mut actual, rendered) = run(&files, mechanics);
        actual.sort();
        if actual != expected {
            failures.push(format!(
                "{}:\n  expected {expected:?}\n  actual   {actual:?}\n    {}",
                case.name,
                rendered.join("\n    ")
            ));
        }
        snapshot.push_str(&format!("## {}\n", case.name));
        for line in &rendered {
            snapshot.push_str(line);
            snapshot.push('\n');
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
    snapshot
}

#[test]
fn the_base_model_is_clean() {
    let (_, rendered) = run(&base(), true);
    assert!(rendered.is_empty(), "{}", rendered.join("\n"));
}

const SYNTAX: &[Case] = &[
    Case {
        name: "missing ';' after a value, reported on its own line",
        edit: ("Model/Segments.any", "Mass = 2;", "Mass = 2"),
        expect: &[("Model/Segments.any", "Mass = 2", "syntax-error")],
    },
    Case {
        name: "missing ';' after the '}' of a body, three includes deep",
        edit: (
            "Model/Nodes/ElbowNodes.any",
            "};\nAnyRefNode BicepsInsertion",
            "}\nAnyRefNode BicepsInsertion",
        ),
        expect: &[(
            "Model/Nodes/ElbowNodes.any",
            "}\nAnyRefNode BicepsInsertion",
            "syntax-error",
        )],
    },
    Case {
        name: "stray ')' on a line of its own",
        edit: (
            "Model/Joints.any",
            "Axis = z;\n    AnyRefFrame",
            "Axis = z;\n    )\n    AnyRefFrame",
        ),
        expect: &[("Model/Joints.any", ")", "syntax-error")],
    },
    Case {
        name: "unterminated string",
        edit: (
            MAIN,
            "\"Planar arm, shoulder and elbow\";",
            "\"Planar arm, shoulder and elbow;",
        ),
        expect: &[(MAIN, "\"Planar arm", "syntax-error")],
    },
    Case {
        name: "unterminated string in an #include",
        edit: (
            "Model/Model.any",
            "#include \"Joints.any\"",
            "#include \"Joints.any",
        ),
        expect: &[("Model/Model.any", "\"Joints.any", "syntax-error")],
    },
    Case {
        name: "unterminated string and missing ';'",
        edit: (
            MAIN,
            "\"Planar arm, shoulder and elbow\";",
            "\"Planar arm, shoulder and elbow",
        ),
        expect: &[
            (MAIN, "\"Planar arm", "syntax-error"),
            (MAIN, "\"Planar arm", "syntax-error"),
        ],
    },
    Case {
        name: "missing ';' after the last value before '}'",
        edit: ("Model/Muscles.any", "F0 = 300;", "F0 = 300"),
        expect: &[("Model/Muscles.any", "F0 = 300", "syntax-error")],
    },
    Case {
        name: "missing '}' of the study in the main file",
        edit: (MAIN, "    nStep = 10;\n  };\n", "    nStep = 10;\n"),
        expect: &[(MAIN, "AnyBodyStudy ArmStudy = {", "syntax-error")],
    },
    Case {
        name: "missing ',' between the elements of a vector",
        edit: (
            "Model/Segments.any",
            "Jii = {0.005, 0.01, 0.01};",
            "Jii = {0.005 0.01, 0.01};",
        ),
        expect: &[("Model/Segments.any", "Jii = {0.005 0.01", "syntax-error")],
    },
    Case {
        name: "missing ';' after the last '}' of an included file",
        edit: (
            "Model/Joints.any",
            "ForeArm.ElbowNode;\n  };\n};\n",
            "ForeArm.ElbowNode;\n  };\n}\n",
        ),
        expect: &[("Model/Joints.any", "}\n", "syntax-error")],
    },
    Case {
        name: "missing =",
        edit: ("Model/Segments.any", "Mass = 1.5;", "Mass 1.5;"),
        expect: &[("Model/Segments.any", "Mass 1.5", "syntax-error")],
    },
    Case {
        name: "unterminated block comment",
        edit: (
            "Model/Joints.any",
            "    Axis = z;\n    AnyRefFrame",
            "    Axis = z; /* the shoulder's axis\n    AnyRefFrame",
        ),
        expect: &[("Model/Joints.any", "/*", "syntax-error")],
    },
    Case {
        name: "a '}' too many",
        edit: (
            "Model/Joints.any",
            "ShoulderNode;\n  };\n",
            "ShoulderNode;\n  };\n  };\n",
        ),
        expect: &[(
            "Model/Joints.any",
            "  };\n  AnyRevoluteJoint Elbow",
            "syntax-error",
        )],
    },
    Case {
        name: "a body's '{' left out, with the syntax error it makes in its own file",
        edit: (
            "Model/Segments.any",
            "    AnyRefNode ElbowNode = {\n      sRel = {0.5*.Length, 0, 0};",
            "    AnyRefNode ElbowNode =\n      sRel = {0.5*.Length, 0, 0};",
        ),
        expect: &[(
            "Model/Segments.any",
            "      sRel = {0.5*.Length, 0, 0};",
            "syntax-error",
        )],
    },
    Case {
        name: "missing closing brace in an included file",
        edit: (
            "Model/Segments.any",
            "      sRel = {-0.5*.Length, 0, 0};\n    };\n",
            "      sRel = {-0.5*.Length, 0, 0};\n",
        ),
        expect: &[("Model/Segments.any", "ShoulderNode = {", "syntax-error")],
    },
    Case {
        name: "missing closing brace of Main at the end of the main file",
        edit: (MAIN, "}; // Main\n", "// Main\n"),
        expect: &[(MAIN, "// Main", "syntax-error")],
    },
];

#[test]
fn syntax_errors() {
    insta::assert_snapshot!("syntax", run_group(SYNTAX, false));
}

const RESOLUTION: &[Case] = &[
    Case {
        name: "undeclared name in a macro argument in a driver",
        edit: (
            MAIN,
            "DriverPos = {DEG2RAD(-100)};",
            "DriverPos = {DEG2RAD(-StartAngle)};",
        ),
        expect: &[(MAIN, "DEG2RAD(-StartAngle)", "unresolved-object")],
    },
    Case {
        name: "typo in a member of a reference three includes deep",
        edit: (
            "Model/Nodes/ElbowNodes.any",
            ".ElbowNode.sRel +",
            ".ElbowNode.sRell +",
        ),
        expect: &[(
            "Model/Nodes/ElbowNodes.any",
            ".ElbowNode.sRell",
            "unresolved-object",
        )],
    },
    Case {
        name: "typo in a path with leading dots",
        edit: (
            "Model/Joints.any",
            "..Segs.UpperArm.ShoulderNode",
            "..Segs.UperArm.ShoulderNode",
        ),
        expect: &[("Model/Joints.any", "UperArm", "unresolved-object")],
    },
    Case {
        name: "one dot too few",
        edit: (
            "Model/Joints.any",
            "&Ground = ..GlobalRef.Shoulder;",
            "&Ground = .GlobalRef.Shoulder;",
        ),
        expect: &[("Model/Joints.any", ".GlobalRef", "unresolved-object")],
    },
    Case {
        name: "plain name that exists only one level up (no search of enclosing scopes)",
        edit: (
            "Model/Nodes/ElbowNodes.any",
            "sRel = .ElbowNode.sRel +",
            "sRel = ElbowNode.sRel +",
        ),
        expect: &[(
            "Model/Nodes/ElbowNodes.any",
            "sRel = ElbowNode",
            "unresolved-object",
        )],
    },
    Case {
        name: "misspelled absolute path Main.ArmModle",
        edit: (MAIN, "&Model = .ArmModel;", "&Model = Main.ArmModle;"),
        expect: &[(MAIN, "Main.ArmModle", "unresolved-object")],
    },
    Case {
        name: "typo of a declared node in a segment (AnySeg's member list is complete)",
        edit: (
            "Model/Joints.any",
            "..Segs.UpperArm.ElbowNode;",
            "..Segs.UpperArm.ElbowNod;",
        ),
        expect: &[("Model/Joints.any", "ElbowNod;", "unresolved-object")],
    },
    Case {
        name: "misspelled folder in an absolute re-open",
        edit: (
            MAIN,
            "    nStep = 10;\n  };\n",
            "    nStep = 10;\n  };\n  Main.ArmModel.Seg.UpperArm = {\n    AnyRefNode Marker = {};\n  };\n",
        ),
        expect: &[(MAIN, "Main.ArmModel.Seg", "unresolved-object")],
    },
    Case {
        name: "plain name in a study that exists only one level up",
        edit: (MAIN, "&Model = .ArmModel;", "&Model = ArmModel;"),
        expect: &[(MAIN, "&Model = ArmModel", "possible-typo")],
    },
    Case {
        name: "unresolved name in a class template argument",
        edit: (
            "Model/Segments.any",
            "AxisNode HandNode(DX = 0.2)",
            "AxisNode HandNode(DX = Lenght)",
        ),
        expect: &[(
            "Model/Segments.any",
            "AxisNode HandNode",
            "unresolved-object",
        )],
    },
    Case {
        name: "one dot too many three includes deep",
        edit: (
            "Model/Nodes/ElbowNodes.any",
            "sRel = .ElbowNode.sRel +",
            "sRel = ..ElbowNode.sRel +",
        ),
        expect: &[(
            "Model/Nodes/ElbowNodes.any",
            "..ElbowNode",
            "unresolved-object",
        )],
    },
    Case {
        name: "macro called with the wrong case",
        edit: (
            MAIN,
            "DriverVel = {DEG2RAD(30)};",
            "DriverVel = {deg2rad(30)};",
        ),
        expect: &[(MAIN, "deg2rad", "unresolved-object")],
    },
    Case {
        name: "macro called with a slip in its name",
        edit: (
            MAIN,
            "DriverVel = {DEG2RAD(45)};",
            "DriverVel = {DEG2RD(45)};",
        ),
        expect: &[(MAIN, "DEG2RD", "unresolved-object")],
    },
    Case {
        name: "typo on the third line of a vector",
        edit: (
            "Model/Segments.any",
            "Jii = {0.005, 0.01, 0.01};",
            "Jii = {\n      0.005,\n      0.01,\n      Lenght/40};",
        ),
        expect: &[("Model/Segments.any", "Lenght/40", "unresolved-object")],
    },
];

#[test]
fn resolution_errors() {
    insta::assert_snapshot!("resolution", run_group(RESOLUTION, false));
}

const CLASSES_AND_MEMBERS: &[Case] = &[
    Case {
        name: "class name with the wrong case",
        edit: ("Model/Segments.any", "AnySeg UpperArm", "Anyseg UpperArm"),
        expect: &[("Model/Segments.any", "Anyseg UpperArm", "unknown-class")],
    },
    Case {
        name: "made-up class",
        edit: ("Model/Segments.any", "AnySeg ForeArm", "AnyBone ForeArm"),
        expect: &[("Model/Segments.any", "AnyBone ForeArm", "unknown-class")],
    },
    Case {
        name: "member a complete class does not have",
        edit: (MAIN, "sRel = {0, 0, 0};", "sRell = {0, 0, 0};"),
        expect: &[(MAIN, "sRell", "unknown-member")],
    },
    Case {
        name: "member of a partly known class that is a near miss of a known one",
        edit: (MAIN, "nStep = 10;", "nSteps = 10;"),
        expect: &[(MAIN, "nSteps", "unknown-member")],
    },
    Case {
        name: "misspelt member in a class template's body, reported in the body",
        edit: (
            "Model/Templates.any",
            "  sRel = {DX, 0, 0};",
            "  sRell = {DX, 0, 0};",
        ),
        expect: &[("Model/Templates.any", "sRell", "unknown-member")],
    },
    Case {
        name: "misspelt member Axisq of a revolute joint",
        edit: (
            "Model/Joints.any",
            "Axis = z;\n    AnyRefFrame",
            "Axisq = z;\n    AnyRefFrame",
        ),
        expect: &[("Model/Joints.any", "Axisq", "unknown-member")],
    },
    Case {
        name: "name a partly known class may not have, far from every known name, read",
        edit: (MAIN, "tEnd = 1.0;", "tEnd = tFinal;"),
        expect: &[(MAIN, "tEnd", "unknown-name-unverified")],
    },
    Case {
        name: "member a partly known class may not have, far from every known name",
        edit: (MAIN, "nStep = 10;", "nStep = 10;\n    MyOwnSetting = 10;"),
        expect: &[(MAIN, "MyOwnSetting", "unknown-member-unverified")],
    },
    Case {
        name: "Mass forgotten",
        edit: ("Model/Segments.any", "    Mass = 2;\n", ""),
        expect: &[(
            "Model/Segments.any",
            "AnySeg UpperArm",
            "obligatory-member-missing",
        )],
    },
    Case {
        name: "Jii forgotten",
        edit: (
            "Model/Segments.any",
            "    Jii = {0.004, 0.008, 0.008};\n",
            "",
        ),
        expect: &[(
            "Model/Segments.any",
            "AnySeg ForeArm",
            "obligatory-member-missing",
        )],
    },
    Case {
        name: "F0 of a muscle model forgotten",
        edit: ("Model/Muscles.any", "    F0 = 300;\n", ""),
        expect: &[(
            "Model/Muscles.any",
            "AnyMuscleModel SimpleModel",
            "obligatory-member-missing",
        )],
    },
    Case {
        name: "assigning the study's output t",
        edit: (MAIN, "tEnd = 1.0;", "t = 1.0;"),
        expect: &[(MAIN, "t = 1.0", "initialization-denied")],
    },
    Case {
        name: "folder reference without '&'",
        edit: (
            MAIN,
            "AnyFolder &Model = .ArmModel;",
            "AnyFolder Model = .ArmModel;",
        ),
        expect: &[(MAIN, "AnyFolder Model", "folder-assignment-expected")],
    },
    Case {
        name: "folder copied by assignment",
        edit: (
            MAIN,
            "    AnyFolder Drivers = {\n",
            "    AnyFolder Copy = Segs;\n    AnyFolder Drivers = {\n",
        ),
        expect: &[(MAIN, "AnyFolder Copy", "folder-assignment-expected")],
    },
    Case {
        name: "node reference to a segment",
        edit: (
            "Model/Joints.any",
            "&UpperArmNode = ..Segs.UpperArm.ShoulderNode;",
            "&UpperArmNode = ..Segs.UpperArm;",
        ),
        expect: &[("Model/Joints.any", "..Segs.UpperArm;", "reference-class")],
    },
    Case {
        name: "segment reference to a folder",
        edit: (
            MAIN,
            "    AnyFolder Drivers = {\n",
            "    AnyFolder Drivers = {\n      AnySeg &S = .Jnts;\n",
        ),
        expect: &[(MAIN, "AnySeg &S", "reference-class")],
    },
    Case {
        name: "node declared twice, once in an included file",
        edit: (
            "Model/Segments.any",
            "    AxisNode HandNode",
            "    AnyRefNode ElbowNode = {\n      sRel = {-0.25, 0, 0};\n    };\n    AxisNode HandNode",
        ),
        expect: &[(
            "Model/Segments.any",
            "ElbowNode = {\n      sRel = {-0.25",
            "duplicate-declaration",
        )],
    },
    Case {
        name: "reference that refers to itself",
        edit: (
            "Model/Joints.any",
            "&ForeArmNode = ..Segs.ForeArm.ElbowNode;",
            "&ForeArmNode = ForeArmNode;",
        ),
        expect: &[("Model/Joints.any", "&ForeArmNode", "reference-cycle")],
    },
    Case {
        name: "member assigned twice in one body",
        edit: (MAIN, "nStep = 10;", "nStep = 10;\n    nStep = 20;"),
        expect: &[(MAIN, "nStep = 20", "double-initialization")],
    },
    Case {
        name: "member assigned again from another file",
        edit: (
            MAIN,
            "    nStep = 10;\n  };\n",
            "    nStep = 10;\n  };\n  Main.ArmModel.Segs.UpperArm.Mass = 2.5;\n",
        ),
        expect: &[(MAIN, "Mass = 2.5", "double-initialization")],
    },
    Case {
        name: "old class name",
        edit: (
            "Model/Muscles.any",
            "AnyMuscleViaPoint",
            "AnyViaPointMuscle",
        ),
        expect: &[("Model/Muscles.any", "AnyViaPointMuscle", "deprecated-class")],
    },
    Case {
        name: "old member name",
        edit: (
            "Model/Muscles.any",
            "F0 = 300;",
            "F0 = 300;\n    Lfbar = 0.12;",
        ),
        expect: &[("Model/Muscles.any", "Lfbar", "deprecated-member")],
    },
    Case {
        name: "variable named like a built-in constant",
        edit: (
            "Model/Segments.any",
            "AnyVar Length = 0.4;",
            "AnyVar Length = 0.4;\n    AnyVar pi = 3.14;",
        ),
        expect: &[("Model/Segments.any", "AnyVar pi", "shadows-builtin")],
    },
    Case {
        name: "folder re-opened that nothing declares",
        edit: (MAIN, "AnyFolder Drivers = {", "Drivers = {"),
        expect: &[(MAIN, "Drivers = {", "implicit-folder")],
    },
    Case {
        name: "object name left as the class inserter's placeholder",
        edit: (
            "Model/Segments.any",
            "    AxisNode HandNode",
            "    AnyRefNode <ObjectName> = {\n      sRel = {0.1, 0, 0};\n    };\n    AxisNode HandNode",
        ),
        expect: &[("Model/Segments.any", "<ObjectName>", "placeholder")],
    },
    Case {
        name: "value left as a placeholder",
        edit: ("Model/Muscles.any", "F0 = 300;", "F0 = <Insert strength>;"),
        expect: &[("Model/Muscles.any", "<Insert strength>", "placeholder")],
    },
    Case {
        name: "bare name that is no macro",
        edit: (
            "Model/Segments.any",
            "    AxisNode HandNode",
            "    DRAW_NODES;\n    AxisNode HandNode",
        ),
        expect: &[("Model/Segments.any", "DRAW_NODES", "unknown-macro")],
    },
    Case {
        name: "reference class with the wrong case",
        edit: (
            "Model/Joints.any",
            "AnyRefNode &UpperArmNode = ..Segs.UpperArm.ShoulderNode;",
            "AnyRefnode &UpperArmNode = ..Segs.UpperArm.ShoulderNode;",
        ),
        expect: &[("Model/Joints.any", "AnyRefnode", "unknown-class")],
    },
    Case {
        name: "variable declared without a value",
        edit: (
            "Model/Segments.any",
            "AnyVar Length = 0.4;",
            "AnyVar Length;",
        ),
        expect: &[(
            "Model/Segments.any",
            "AnyVar Length",
            "obligatory-member-missing",
        )],
    },
    Case {
        name: "misspelled class template name",
        edit: (
            "Model/Segments.any",
            "AxisNode HandNode",
            "AxisNod HandNode",
        ),
        expect: &[("Model/Segments.any", "AxisNod HandNode", "unknown-class")],
    },
    Case {
        name: "joint reference without '&'",
        edit: (
            MAIN,
            "AnyRevoluteJoint &Jnt = ..Jnts.Elbow;",
            "AnyRevoluteJoint Jnt = ..Jnts.Elbow;",
        ),
        expect: &[(MAIN, "AnyRevoluteJoint Jnt", "folder-assignment-expected")],
    },
];

#[test]
fn class_and_member_errors() {
    insta::assert_snapshot!("classes_and_members", run_group(CLASSES_AND_MEMBERS, false));
}

const VALUES: &[Case] = &[
    Case {
        name: "sRel of length 2",
        edit: (
            "Model/Nodes/ElbowNodes.any",
            "sRel = {-0.2, 0, 0};",
            "sRel = {-0.2, 0};",
        ),
        expect: &[(
            "Model/Nodes/ElbowNodes.any",
            "sRel = {-0.2, 0}",
            "wrong-dimension",
        )],
    },
    Case {
        name: "Jii of length 2",
        edit: (
            "Model/Segments.any",
            "Jii = {0.005, 0.01, 0.01};",
            "Jii = {0.005, 0.01};",
        ),
        expect: &[(
            "Model/Segments.any",
            "Jii = {0.005, 0.01}",
            "wrong-dimension",
        )],
    },
    Case {
        name: "Gravity of length 2",
        edit: (
            MAIN,
            "Gravity = {0.0, -9.81, 0.0};",
            "Gravity = {0.0, -9.81};",
        ),
        expect: &[(MAIN, "Gravity", "wrong-dimension")],
    },
    Case {
        name: "string in an AnyVar",
        edit: (
            "Model/Segments.any",
            "AnyVar Length = 0.4;",
            "AnyVar Length = \"0.4\";",
        ),
        expect: &[("Model/Segments.any", "AnyVar Length", "wrong-type")],
    },
    Case {
        name: "vector in an AnyVar",
        edit: (
            "Model/Segments.any",
            "AnyVar Length = 0.4;",
            "AnyVar Length = {0.4, 0.5};",
        ),
        expect: &[("Model/Segments.any", "AnyVar Length", "wrong-type")],
    },
    Case {
        name: "number in an AnyString",
        edit: (
            MAIN,
            "AnyString Description = \"Planar arm, shoulder and elbow\";",
            "AnyString Description = 1;",
        ),
        expect: &[(MAIN, "AnyString Description", "wrong-type")],
    },
    Case {
        name: "string in a built-in member of type AnyVar",
        edit: (MAIN, "tEnd = 1.0;", "tEnd = \"abc\";"),
        expect: &[(MAIN, "tEnd", "wrong-type")],
    },
    Case {
        name: "vector in a study's end time, a member of one number",
        edit: (MAIN, "tEnd = 1.0;", "tEnd = {1.0, 2.0};"),
        expect: &[(MAIN, "tEnd", "wrong-type")],
    },
    Case {
        name: "vector in a segment's mass",
        edit: (
            "Model/Segments.any",
            "    Mass = 2;\n",
            "    Mass = {2, 1};\n",
        ),
        expect: &[("Model/Segments.any", "Mass = {2, 1}", "wrong-type")],
    },
    Case {
        name: "number joined to a string",
        edit: (
            MAIN,
            "AnyString Description = \"Planar arm, shoulder and elbow\";",
            "AnyString Description = \"Planar arm, \" + 2;",
        ),
        expect: &[(MAIN, "AnyString Description", "wrong-type")],
    },
    Case {
        name: "fraction in an AnyInt",
        edit: (
            MAIN,
            "nStep = 10;",
            "nStep = 10;\n    AnyInt nFrames = 2.5;",
        ),
        expect: &[(MAIN, "AnyInt nFrames", "int-fraction")],
    },
    Case {
        name: "division by zero",
        edit: (MAIN, "tEnd = 1.0;", "tEnd = 1.0/0;"),
        expect: &[(MAIN, "tEnd", "division-by-zero")],
    },
    Case {
        name: "value that depends on itself through another object",
        edit: (
            "Model/Segments.any",
            "AnyVar Length = 0.4;",
            "AnyVar Length = 2*ElbowNode.sRel[0];",
        ),
        expect: &[("Model/Segments.any", "AnyVar Length", "eval-cycle")],
    },
    Case {
        name: "index past the end",
        edit: (MAIN, "tEnd = 1.0;", "tEnd = {1.0, 2.0}[2];"),
        expect: &[(MAIN, "tEnd", "index-out-of-range")],
    },
    Case {
        name: "sum of vectors of two sizes",
        edit: (
            MAIN,
            "Gravity = {0.0, -9.81, 0.0};",
            "Gravity = {0.0, -9.81, 0.0} + {1, 2};",
        ),
        expect: &[(MAIN, "Gravity", "wrong-dimension")],
    },
    Case {
        name: "folder where a number belongs",
        edit: (MAIN, "tEnd = 1.0;", "tEnd = .ArmModel;"),
        expect: &[(MAIN, "tEnd", "wrong-type")],
    },
    Case {
        name: "sin with two arguments",
        edit: (MAIN, "tEnd = 1.0;", "tEnd = sin(1, 2);"),
        expect: &[(MAIN, "tEnd", "function-arguments")],
    },
];

#[test]
fn value_errors() {
    insta::assert_snapshot!("values", run_group(VALUES, false));
}

const PREPROCESSOR: &[Case] = &[
    Case {
        name: "missing include",
        edit: (
            "Model/Model.any",
            "\"<MODEL_DIR>/Muscles.any\"",
            "\"<MODEL_DIR>/Muscle.any\"",
        ),
        expect: &[("Model/Model.any", "Muscle.any", "include-not-found")],
    },
    Case {
        name: "file that includes the file that includes it",
        edit: (
            "Model/Nodes/ElbowNodes.any",
            "// The nodes of the forearm near the elbow.\n",
            "// The nodes of the forearm near the elbow.\n#include \"../Segments.any\"\n",
        ),
        expect: &[("Model/Nodes/ElbowNodes.any", "#include", "include-cycle")],
    },
    Case {
        name: "#endif forgotten",
        edit: ("Model/Model.any", "#endif\n", ""),
        expect: &[("Model/Model.any", "#if", "unterminated-conditional")],
    },
    Case {
        name: "#endif without #if",
        edit: (
            "Model/Joints.any",
            "ForeArm.ElbowNode;\n  };\n};\n",
            "ForeArm.ElbowNode;\n  };\n};\n#endif\n",
        ),
        expect: &[("Model/Joints.any", "#endif", "unbalanced-conditional")],
    },
    Case {
        name: "#else without #if",
        edit: (
            "Model/Muscles.any",
            "AnyFolder Muscles = {\n",
            "#else\nAnyFolder Muscles = {\n",
        ),
        expect: &[("Model/Muscles.any", "#else", "unbalanced-conditional")],
    },
    Case {
        name: "misspelled directive",
        edit: (
            "Model/Model.any",
            "#include \"<MODEL_DIR>",
            "#inlcude \"<MODEL_DIR>",
        ),
        expect: &[("Model/Model.any", "#inlcude", "unknown-directive")],
    },
    Case {
        name: "#if expression cut short",
        edit: ("Model/Model.any", "#if USE_MUSCLES", "#if USE_MUSCLES =="),
        expect: &[("Model/Model.any", "#if", "preprocessor-expression")],
    },
    Case {
        name: "macro given two arguments",
        edit: (MAIN, "DEG2RAD(-100)", "DEG2RAD(-100, 2)"),
        expect: &[(MAIN, "DEG2RAD(-100, 2)", "macro-arguments")],
    },
    Case {
        name: "class template instance with an argument it does not have",
        edit: (
            "Model/Segments.any",
            "AxisNode HandNode(DX = 0.2)",
            "AxisNode HandNode(DX = 0.2, DY = 0.1)",
        ),
        expect: &[(
            "Model/Segments.any",
            "AxisNode HandNode",
            "template-argument-unknown",
        )],
    },
    Case {
        name: "include of a misspelled path name",
        edit: (
            "Model/Model.any",
            "\"<MODEL_DIR>/Muscles.any\"",
            "\"<MODEL_DIRS>/Muscles.any\"",
        ),
        expect: &[("Model/Model.any", "MODEL_DIRS", "unknown-path-macro")],
    },
    Case {
        name: "#include without quotes",
        edit: (
            "Model/Model.any",
            "#include \"<MODEL_DIR>/Muscles.any\"",
            "#include <MODEL_DIR>/Muscles.any",
        ),
        expect: &[(
            "Model/Model.any",
            "#include <MODEL_DIR>",
            "preprocessor-syntax",
        )],
    },
    Case {
        name: "class template instance without its required argument",
        edit: (
            "Model/Segments.any",
            "AxisNode HandNode(DX = 0.2)",
            "AxisNode HandNode()",
        ),
        expect: &[(
            "Model/Segments.any",
            "AxisNode HandNode",
            "template-argument-missing",
        )],
    },
    Case {
        name: "class template that instantiates itself",
        edit: (
            "Model/Templates.any",
            "  sRel = {DX, 0, 0};\n",
            "  sRel = {DX, 0, 0};\n  AxisNode Tip(DX = DX) = {};\n",
        ),
        expect: &[("Model/Templates.any", "AxisNode Tip", "template-syntax")],
    },
    Case {
        name: "class template defined twice",
        edit: (
            "Model/Templates.any",
            "  sRel = {DX, 0, 0};\n};\n",
            "  sRel = {DX, 0, 0};\n};\n#class_template AxisNode(DX) {\n  sRel = {0, DX, 0};\n};\n",
        ),
        expect: &[(
            "Model/Templates.any",
            "AxisNode(DX) {",
            "template-redefined",
        )],
    },
    Case {
        name: "class template whose body is not opened",
        edit: (
            "Model/Templates.any",
            "__CLASS__ = AnyRefNode) {",
            "__CLASS__ = AnyRefNode)",
        ),
        expect: &[("Model/Templates.any", "AxisNode", "template-syntax")],
    },
    Case {
        name: "'=' for '==' in an #if",
        edit: ("Model/Model.any", "#if USE_MUSCLES", "#if USE_MUSCLES = 1"),
        expect: &[(
            "Model/Model.any",
            "#if USE_MUSCLES",
            "preprocessor-expression",
        )],
    },
];

#[test]
fn preprocessor_errors() {
    insta::assert_snapshot!("preprocessor", run_group(PREPROCESSOR, false));
}

const CONDITIONALS: &[Case] = &[
    Case {
        name: "mistake in the inactive #else branch is not reported",
        edit: ("Model/Model.any", "AnyVar Count = 0;", "Anyvar Count = 0"),
        expect: &[],
    },
    Case {
        name: "mistake in the active #if branch is reported",
        edit: (
            "Model/Model.any",
            "#include \"<MODEL_DIR>/Muscles.any\"\n",
            "#include \"<MODEL_DIR>/Muscles.any\"\nAnyVar MuscleCount = 1\n",
        ),
        expect: &[("Model/Model.any", "MuscleCount", "syntax-error")],
    },
    Case {
        name: "missing include in the inactive #else branch is not reported",
        edit: (
            "Model/Model.any",
            "AnyFolder Muscles = {\n",
            "#include \"NoMuscles.any\"\nAnyFolder Muscles = {\n",
        ),
        expect: &[],
    },
    Case {
        name: "misspelled macro in a #define nothing reads",
        edit: (
            MAIN,
            "#define USE_MUSCLES 1",
            "#define USE_MUSCLES 1\n#define USE_MUSCLE 0",
        ),
        expect: &[(MAIN, "#define USE_MUSCLE 0", "possible-typo")],
    },
    Case {
        name: "misspelled macro in an #if condition",
        edit: ("Model/Model.any", "#if USE_MUSCLES", "#if USE_MUSCLE"),
        expect: &[("Model/Model.any", "#if USE_MUSCLE", "possible-typo")],
    },
];

#[test]
fn conditional_branches() {
    insta::assert_snapshot!("conditionals", run_group(CONDITIONALS, false));
}

/// Valid variants of the model: each must stay free of diagnostics.
const VALID: &[Case] = &[
    Case {
        name: "a reference frame reference to a node (AnyRefNode derives from AnyRefFrame)",
        edit: (
            "Model/Joints.any",
            "AnyRefNode &UpperArmNode = ..Segs.UpperArm.ShoulderNode;",
            "AnyRefFrame &UpperArmNode = ..Segs.UpperArm.ShoulderNode;",
        ),
        expect: &[],
    },
    Case {
        name: "a kinematic measure reference to a joint",
        edit: (
            MAIN,
            "AnyRevoluteJoint &Jnt = ..Jnts.Shoulder;",
            "AnyKinMeasure &Jnt = ..Jnts.Shoulder;",
        ),
        expect: &[],
    },
    Case {
        name: "a kinematic measure reference to a muscle",
        edit: (
            MAIN,
            "    AnyFolder Drivers = {\n",
            "    AnyFolder Drivers = {\n      AnyKinMeasure &Mus = .Muscles.Biceps;\n",
        ),
        expect: &[],
    },
    Case {
        name: "values their classes hold: an integer in an AnyVar, a vector in an AnyFloat",
        edit: (
            MAIN,
            "    tEnd = 1.0;",
            "    AnyVar Whole = 2;\n    AnyFloat Many = {1, 2};\n    AnyInt Count = 3;\n    AnyString Text = \"t\";\n    tEnd = 1.0;",
        ),
        expect: &[],
    },
    Case {
        name: "an AnyVar computed from a name of unknown type",
        edit: (
            "Model/Segments.any",
            "AnyVar Length = 0.4;",
            "AnyVar Length = 0.4*Mass;",
        ),
        expect: &[],
    },
    Case {
        name: "include in the wrong case is found, as on Windows",
        edit: (
            "Model/Model.any",
            "#include \"Segments.any\"",
            "#include \"segments.ANY\"",
        ),
        expect: &[],
    },
    Case {
        name: "include with backslashes",
        edit: (
            "Model/Segments.any",
            "#include \"Nodes/ElbowNodes.any\"",
            "#include \"Nodes\\ElbowNodes.any\"",
        ),
        expect: &[],
    },
    Case {
        name: "optional assignment overridden by a plain one",
        edit: (
            "Model/Muscles.any",
            "F0 = 300;",
            "F0 ??= 200;\n    F0 = 300;",
        ),
        expect: &[],
    },
    Case {
        name: "use before the declaration",
        edit: (
            "Model/Segments.any",
            "    AnyVar Length = 0.4;\n    Mass = 2;\n",
            "    Mass = 5*Length;\n    AnyVar Length = 0.4;\n",
        ),
        expect: &[],
    },
    Case {
        name: "folder re-opened from another file",
        edit: (
            MAIN,
            "}; // Main\n",
            "}; // Main\nMain.ArmModel.Segs.ForeArm = {\n  AnyRefNode Marker = {\n    sRel = {0.1, 0.02, 0};\n  };\n};\n",
        ),
        expect: &[],
    },
];

#[test]
fn valid_variants() {
    insta::assert_snapshot!("valid", run_group(VALID, true));
}

/// Mistakes the load-time mechanics finds (docs/mechanics.md §3.4).
const MECHANICS: &[Case] = &[
    Case {
        name: "elbow driver forgotten: too few constraints",
        edit: (
            MAIN,
            "      AnyKinEqSimpleDriver ElbowMotion = {\n        AnyRevoluteJoint &Jnt = ..Jnts.Elbow;\n        DriverPos = {DEG2RAD(90)};\n        DriverVel = {DEG2RAD(45)};\n        Reaction.Type = {Off};\n      };\n",
            "",
        ),
        expect: &[(MAIN, "AnyBodyStudy ArmStudy", "kinematically-indeterminate")],
    },
    Case {
        name: "reaction forces on joints whose drivers carry reactions",
        edit: (
            MAIN,
            "        DriverVel = {DEG2RAD(45)};\n        Reaction.Type = {Off};\n      };\n",
            "        DriverVel = {DEG2RAD(45)};\n        Reaction.Type = {On};\n      };\n      AnyReacForce JointSupport = {\n        AnyRevoluteJoint &Shoulder = ..Jnts.Shoulder;\n        AnyRevoluteJoint &Elbow = ..Jnts.Elbow;\n      };\n",
        ),
        expect: &[(MAIN, "AnyBodyStudy ArmStudy", "statically-indeterminate")],
    },
];

#[test]
fn mechanics_warnings() {
    insta::assert_snapshot!("mechanics", run_group(MECHANICS, true));
}

/// Codes of the registry that no case seeds, each for a reason: `expansion-limit` and
/// `nesting-too-deep` need models made to hit a limit (a runaway macro, 4,000 levels of nesting),
/// which `anyscript-model`'s `limits` tests build; the arm
/// model has no fatal `AnyMessage`, no landmark-fitted transformation and no data, table, C3D or BVH file,
/// so those codes are triggered by the registry's examples instead (the front end's
/// `diagnostic_codes` test loads each one); `study-run` comes from running a study, and the
/// last two from `lsp-check`'s test files, neither of which this test does.
const NOT_SEEDED: &[&str] = &[
    "expansion-limit",
    "nesting-too-deep",
    "fatal-message",
    "transform-fit",
    "data-file-not-found",
    "data-file-malformed",
    "c3d-unreadable",
    "bvh-unreadable",
    "study-run",
    "expected-error-not-found",
    "test-header",
];

#[test]
fn every_code_is_seeded_at_least_once() {
    let groups = [
        SYNTAX,
        RESOLUTION,
        CLASSES_AND_MEMBERS,
        VALUES,
        PREPROCESSOR,
        CONDITIONALS,
        VALID,
        MECHANICS,
    ];
    let seeded: std::collections::BTreeSet<&str> = groups
        .iter()
        .flat_map(|cases| cases.iter())
        .flat_map(|case| case.expect.iter().map(|&(_, _, code)| code))
        .collect();
    for code in seeded.iter().chain(NOT_SEEDED) {
        assert!(codes::is_registered(code), "{code} is no registered code");
    }
    for code in NOT_SEEDED {
        assert!(
            !seeded.contains(code),
            "{code} is seeded: take it off NOT_SEEDED"
        );
    }
    let missing: Vec<&str> = codes::CODES
        .iter()
        .map(|code| code.name)
        .filter(|code| !seeded.contains(code) && !NOT_SEEDED.contains(code))
        .collect();
    assert!(missing.is_empty(), "no case seeds {missing:?}");
    let cases: usize = groups.iter().map(|cases| cases.len()).sum();
    assert!(cases >= 45, "only {cases} cases");
}
