use super::*;
use anyscript_model::analysis::{AnalysisOptions, analyze};
use anyscript_syntax::source::MemoryFiles;

/// The cursor in a fixture.
const CURSOR: &str = "$0";

/// A model in rust-analyzer's fixture form; the first file is the main file, one file holds
/// `$0`. Returns the files (cursor removed), the cursor's file, its text and the offset.
fn load(fixture: &str) -> (MemoryFiles, String, String, usize) {
    let at = fixture.find(CURSOR).expect("the fixture has a cursor");
    let header = fixture[..at]
        .rfind("//- ")
        .expect("the cursor is in a file");
    let line_end = header + fixture[header..].find('\n').expect("a header line");
    let path = fixture[header + 4..line_end].trim().to_owned();
    let offset = at - (line_end + 1);
    let files = MemoryFiles::from_fixture(&fixture.replacen(CURSOR, "", 1));
    let text = files.read(&path).expect("the file is there").to_string();
    (files, path, text, offset)
}

fn main_path(fixture: &str) -> String {
    fixture
        .lines()
        .find_map(|line| line.trim_start().strip_prefix("//- "))
        .expect("a fixture has files")
        .trim()
        .to_owned()
}

fn complete(fixture: &str) -> Completions {
    let (files, path, text, offset) = load(fixture);
    let analysis = analyze(&files, &main_path(fixture), &AnalysisOptions::default());
    let file = analysis.unit.file_by_path(&path);
    completions(&CompletionInput {
        analysis: Some(&analysis),
        file,
        text: &text,
        path: &path,
        offset,
        files: Some(&files),
    })
}

/// Completions in a buffer edited since the analysis: the model is analysed from `before`, the
/// buffer is `after` (with the cursor).
fn complete_stale(before: &str, after: &str) -> Completions {
    let files = MemoryFiles::from_fixture(before);
    let analysis = analyze(&files, &main_path(before), &AnalysisOptions::default());
    let (_, path, text, offset) = load(after);
    let file = analysis.unit.file_by_path(&path);
    completions(&CompletionInput {
        analysis: Some(&analysis),
        file,
        text: &text,
        path: &path,
        offset,
        files: Some(&files),
    })
}

fn complete_without_model(text_with_cursor: &str) -> Completions {
    let offset = text_with_cursor.find(CURSOR).expect("a cursor");
    let text = text_with_cursor.replacen(CURSOR, "", 1);
    completions(&CompletionInput {
        analysis: None,
        file: None,
        text: &text,
        path: "/m/x.any",
        offset,
        files: None,
    })
}

fn labels(completions: &Completions) -> Vec<&str> {
    completions
        .items
        .iter()
        .map(|item| item.label.as_str())
        .collect()
}

/// The first `count` items as `label  (kind) detail`, for snapshots.
fn listing(completions: &Completions, count: usize) -> String {
    completions
        .items
        .iter()
        .take(count)
        .map(|item| {
            format!(
                "{} ({:?}) {}",
                item.label,
                item.kind,
                item.detail.as_deref().unwrap_or("")
            )
            .trim_end()
            .to_owned()
        })
        .collect::<Vec<_>>()
        .join("\n")
}

const ARM: &str = r#"//- /arm/Arm.main.any
#include "Parts.any"
Main = {
  AnyFolder ArmModel = {
    AnyFixedRefFrame GlobalRef = {
      AnyRefNode Shoulder = { sRel = {0, 0, 0}; };
    };
    AnyFolder Segs = {
      AnySeg UpperArm = {
        Mass = 2; Jii = {0.1, 0.1, 0.1};
        AnyRefNode ShoulderNode = { sRel = {-0.2, 0, 0}; };
        AnyRefNode ElbowNode = { sRel = {0.2, 0, 0}; };
      };
      AnySeg ForeArm = {
        Mass = ARM_MASS; Jii = {0.1, 0.1, 0.1};
        AnyRefNode ElbowNode = { sRel = {-0.2, 0, 0}; };
        AnyRefNode PalmNode = { sRel = {0.2, 0, 0}; };
      };
    };
    AnyFolder Jnts = {
      AnyRevoluteJoint Shoulder = {
        Axis = z;
        AnyRefFrame &GroundNode = ..GlobalRef.Shoulder;
        AnyRefNode &UpperArmNode = ..Segs.UpperArm.ShoulderNode;
      };
    };
  };
  AnyBodyStudy Study = {
    AnyFolder &Model = .ArmModel;
    nStep = 10;
  };
};
//- /arm/Parts.any
#define ARM_MASS 1.5
#path DATA_DIR "Data"
"#;

fn arm_with(cursor_line: &str, replacing: &str) -> String {
    assert!(ARM.contains(replacing), "{replacing:?} is in the model");
    ARM.replacen(replacing, cursor_line, 1)
}

#[test]
fn after_two_dots_and_segs_the_segments_and_nothing_else() {
    let fixture = arm_with(
        "AnyRefNode &UpperArmNode = ..Segs.$0;",
        "AnyRefNode &UpperArmNode = ..Segs.UpperArm.ShoulderNode;",
    );
    let found = complete(&fixture);
    assert_eq!(labels(&found), ["ForeArm", "UpperArm"]);
    // The name replaces only what is typed after the last dot.
    let item = &found.items[0];
    assert_eq!(item.replace.start, item.replace.end);
}

#[test]
fn dots_climb_frames_and_plain_names_stay_in_the_current_object() {
    let fixture = arm_with(
        "AnyRefNode &UpperArmNode = ..Segs.UpperArm.$0;",
        "AnyRefNode &UpperArmNode = ..Segs.UpperArm.ShoulderNode;",
    );
    let found = labels(&complete(&fixture)).join(" ");
    assert!(
        found.starts_with("ElbowNode ShoulderNode Axes Axes0"),
        "{found}"
    );
    assert!(found.contains("Axes0") && found.contains("r0"), "{found}");
    // One dot from the joint is the Jnts folder: the joint itself.
    let fixture = arm_with(
        "AnyRefNode &UpperArmNode = .$0;",
        "AnyRefNode &UpperArmNode = ..Segs.UpperArm.ShoulderNode;",
    );
    assert_eq!(labels(&complete(&fixture)), ["Shoulder"]);
    // Three dots from the joint is Main.
    let fixture = arm_with(
        "AnyRefNode &UpperArmNode = ...$0;",
        "AnyRefNode &UpperArmNode = ..Segs.UpperArm.ShoulderNode;",
    );
    assert_eq!(labels(&complete(&fixture)), ["ArmModel", "Study"]);
    // Too many dots: nothing.
    let fixture = arm_with(
        "AnyRefNode &UpperArmNode = ......$0;",
        "AnyRefNode &UpperArmNode = ..Segs.UpperArm.ShoulderNode;",
    );
    assert!(complete(&fixture).items.is_empty());
}

#[test]
fn main_dot_offers_mains_children_and_follows_references() {
    let fixture = arm_with("nStep = Main.$0;", "nStep = 10;");
    assert_eq!(labels(&complete(&fixture)), ["ArmModel", "Study"]);
    // `Model` in the study is a reference to ArmModel: its children.
    let fixture = arm_with("nStep = .Study.Model.$0;", "nStep = 10;");
    assert_eq!(labels(&complete(&fixture)), ["GlobalRef", "Jnts", "Segs"]);
}

#[test]
fn a_class_prefix_offers_the_classes_that_match() {
    let fixture = arm_with("AnyRe$0\n      AnySeg ForeArm = {", "AnySeg ForeArm = {");
    let found = complete(&fixture);
    let names = labels(&found);
    let expected: Vec<&str> = catalog()
        .classes()
        .filter(|class| class.name.starts_with("AnyRe") && !class.synthetic)
        .map(|class| class.name.as_str())
        .collect();
    assert!(expected.contains(&"AnyRefNode") && expected.contains(&"AnyRevoluteJoint"));
    for name in &expected {
        assert!(names.contains(name), "{name} missing in {names:?}");
    }
    let node = found
        .items
        .iter()
        .find(|item| item.label == "AnyRefNode")
        .expect("offered");
    assert!(node.is_snippet);
    insta::assert_snapshot!("snippet_AnyRefNode", node.insert_text);
    let abstract_frame = found
        .items
        .iter()
        .find(|item| item.label == "AnyRefFrame")
        .expect("offered");
    assert!(
        abstract_frame.insert_text.starts_with("AnyRefFrame &"),
        "{}",
        abstract_frame.insert_text
    );
}

#[test]
fn inside_a_joint_its_members_and_reference_slots() {
    let fixture = arm_with(
        "AnyRevoluteJoint Shoulder = {\n        $0\n",
        "AnyRevoluteJoint Shoulder = {\n",
    );
    let found = complete(&fixture);
    insta::assert_snapshot!(listing(&found, 12));
    let axis = found
        .items
        .iter()
        .find(|item| item.label == "Axis")
        .expect("Axis offered");
    // Already assigned in the body: offered after the unassigned members.
    assert!(axis.detail.as_deref().unwrap_or("").contains("assigned"));
    assert!(labels(&found).contains(&"AnyRefFrame &… (frames)"));
}

#[test]
fn a_new_joint_typed_since_the_analysis_still_gets_its_members() {
    let after = arm_with(
        "AnyRevoluteJoint Elbow = {\n        $0\n      };\n      AnyRevoluteJoint Shoulder = {\n",
        "AnyRevoluteJoint Shoulder = {\n",
    );
    let found = complete_stale(ARM, &after);
    let names = labels(&found);
    assert_eq!(names.first(), Some(&"Axis"), "{names:?}");
    assert!(names.contains(&"AnyRefFrame &… (frames)"));
    // The scope is still found by name: `..Segs.` from inside the new joint.
    let after = arm_with(
        "AnyRevoluteJoint Elbow = {\n        AnyRefNode &A = ..Segs.$0\n      };\n      AnyRevoluteJoint Shoulder = {\n",
        "AnyRevoluteJoint Shoulder = {\n",
    );
    assert_eq!(
        labels(&complete_stale(ARM, &after)),
        ["ForeArm", "UpperArm"]
    );
}

#[test]
fn axis_offers_the_axes_first() {
    let fixture = arm_with("Axis = $0", "Axis = z;");
    let found = complete(&fixture);
    assert_eq!(&labels(&found)[..3], ["x", "y", "z"]);
    assert!(labels(&found).contains(&"RotMat"));
    let rot = found
        .items
        .iter()
        .find(|item| item.label == "RotMat")
        .expect("functions are offered");
    assert_eq!(
        rot.detail.as_deref(),
        Some("RotMat(angle, axis) or RotMat(p0, p1, p2)")
    );
    assert_eq!(rot.insert_text, "RotMat(${1:angle}, ${2:axis})");
    // After the value: nothing fits until an operator.
    let fixture = arm_with("Axis = z $0;", "Axis = z;");
    assert!(complete(&fixture).items.is_empty());
}

#[test]
fn a_reference_offers_absolute_names_of_compatible_objects() {
    let fixture = arm_with(
        "AnyRefNode &UpperArmNode = $0;",
        "AnyRefNode &UpperArmNode = ..Segs.UpperArm.ShoulderNode;",
    );
    let found = complete(&fixture);
    let absolute: Vec<&str> = labels(&found)
        .into_iter()
        .filter(|label| label.starts_with("Main."))
        .collect();
    insta::assert_snapshot!(absolute.join("\n"));
    // Typing a part of the name narrows them.
    let fixture = arm_with(
        "AnyRefNode &UpperArmNode = Palm$0;",
        "AnyRefNode &UpperArmNode = ..Segs.UpperArm.ShoulderNode;",
    );
    let found = complete(&fixture);
    assert!(labels(&found).contains(&"Main.ArmModel.Segs.ForeArm.PalmNode"));
    let palm = found
        .items
        .iter()
        .find(|item| item.label == "Main.ArmModel.Segs.ForeArm.PalmNode")
        .expect("offered");
    assert_eq!(palm.replace.end - palm.replace.start, "Palm".len());
}

#[test]
fn defines_and_path_names_are_offered() {
    let fixture = arm_with("nStep = ARM$0;", "nStep = 10;");
    let found = complete(&fixture);
    assert!(labels(&found).contains(&"ARM_MASS"), "{:?}", labels(&found));
    let fixture = arm_with("nStep = DATA$0;", "nStep = 10;");
    assert!(labels(&complete(&fixture)).contains(&"DATA_DIR"));
    // In `#ifdef`.
    let fixture = arm_with("#ifdef ARM$0\n    nStep = 10;", "nStep = 10;");
    assert_eq!(labels(&complete(&fixture)), ["ARM_MASS"]);
}

#[test]
fn include_strings_offer_files_folders_and_path_names() {
    let fixture = r#"//- /m/Main.any
#path MODELS "Model"
#include "$0"
Main = {};
//- /m/Model/Seg.any
AnyVar a = 1;
//- /m/Model/Sub/Deep.any
AnyVar b = 1;
//- /m/Readme.txt
text
"#;
    let found = complete(fixture);
    insta::assert_snapshot!(listing(&found, 20));
    let fixture = r#"//- /m/Main.any
#path MODELS "Model"
#include "<MODELS>/$0"
Main = {};
//- /m/Model/Seg.any
AnyVar a = 1;
//- /m/Model/Sub/Deep.any
AnyVar b = 1;
"#;
    assert_eq!(labels(&complete(fixture)), ["Sub", "Seg.any"]);
    let fixture = r#"//- /m/Main.any
#path MODELS "Model"
#include "<MO$0"
Main = {};
"#;
    let found = complete(fixture);
    assert_eq!(labels(&found), ["<MODELS>"]);
    assert_eq!(found.items[0].replace.end - found.items[0].replace.start, 3);
}

#[test]
fn an_included_file_resolves_at_its_include_site() {
    let fixture = r#"//- /m/Main.any
Main = {
  AnyFolder Model = {
    AnyFolder Segs = { AnySeg Arm = { Mass = 1; Jii = {1, 1, 1}; }; };
    #include "Muscles.any"
  };
};
//- /m/Muscles.any
AnyFolder Muscles = {
  AnyRefNode &Org = .Segs.$0;
  AnyMuscleViaPoint M = {
    AnyRefNode &Ins = ..Segs.$0;
  };
};
"#;
    assert_eq!(labels(&complete(fixture)), ["Arm"]);
    // The second cursor: one body deeper, one dot more.
    let second = fixture.replacen("$0", "", 1);
    assert_eq!(labels(&complete(&second)), ["Arm"]);
}

#[test]
fn without_a_model_or_with_a_broken_buffer_the_catalog_still_answers() {
    let found = complete_without_model("AnySeg S = {\n  Ma$0\n");
    assert_eq!(labels(&found).first(), Some(&"Mass"));
    let found = complete_without_model("AnyRevoluteJoint J = {\n  Axis = $0");
    assert_eq!(&labels(&found)[..3], ["x", "y", "z"]);
    let found = complete_without_model("#define TWO 2\nMain = { AnyVar v = T$0 }}}};;");
    assert!(labels(&found).contains(&"TWO"), "{:?}", labels(&found));
    assert!(labels(&found).contains(&"tan"));
    let found = complete_without_model("}}} AnyRe$0");
    assert!(labels(&found).contains(&"AnyRevoluteJoint"));
}

#[test]
fn nothing_in_comments_plain_strings_and_declared_names() {
    assert!(complete_without_model("// AnyRe$0").items.is_empty());
    assert!(complete_without_model("/* a\n AnyRe$0").items.is_empty());
    assert!(
        complete_without_model("AnyString s = \"An$0\";")
            .items
            .is_empty()
    );
    assert!(complete_without_model("AnySeg $0").items.is_empty());
    assert!(complete_without_model("AnySeg &$0").items.is_empty());
    assert!(complete_without_model("x = 12$0").items.is_empty());
}

#[test]
fn members_in_a_study_and_a_reopened_member() {
    let fixture = arm_with("nStep = 10;\n    $0", "nStep = 10;");
    let found = complete(&fixture);
    let names = labels(&found);
    let position = |name: &str| names.iter().position(|label| *label == name);
    // nStep is assigned: after tEnd, which is not.
    assert!(position("tEnd") < position("nStep"), "{names:?}");
    // Outputs are not offered for assignment.
    assert!(position("MaxMuscleActivity").is_none(), "{names:?}");
    // Re-opening a sub-object by a dotted name: the members of its class.
    let fixture = r#"//- /m/Main.any
Main = {
  AnyFolder F = {
    AnyKinEqSimpleDriver D = {
      Reaction.Type = $0;
    };
  };
};
"#;
    let found = complete(fixture);
    assert_eq!(
        &labels(&found)[..4],
        ["On", "Off", "NonNegative", "NonPositive"]
    );
}

#[test]
fn class_snippets_follow_the_class_inserter() {
    let catalog = catalog();
    let mut out = String::new();
    for name in [
        "AnySeg",
        "AnyRevoluteJoint",
        "AnyVar",
        "AnyFolder",
        "AnyKinEqSimpleDriver",
    ] {
        let class = catalog.class(name).expect("a catalog class");
        let snippet = class_snippet(class, catalog);
        out.push_str(&format!(
            "--- {name}\n{snippet}\n--- plain\n{}\n",
            snippet_to_plain(&snippet)
        ));
    }
    insta::assert_snapshot!(out);
}

#[test]
fn plain_text_of_snippets() {
    assert_eq!(
        snippet_to_plain("a ${1:b} $2 ${3|x,y|} \\$ ${4:{0\\}} $0"),
        "a b  x $ {0} "
    );
    assert_eq!(snippet_to_plain("${1:outer ${2:inner}}"), "outer inner");
}

#[test]
fn documentation_of_keys() {
    let class = documentation("class:AnyRevoluteJoint").expect("a class");
    assert!(class.contains("A hinge"), "{class}");
    let member = documentation("member:AnyRevoluteJoint:Axis").expect("a member");
    assert!(member.contains("Values: x, y, z"), "{member}");
    assert!(documentation("function:RotMat").is_some());
    assert!(documentation("constant:pi").is_some());
    assert!(documentation("slot:AnyJoint:frames").is_some());
    assert!(documentation("nonsense").is_none());
}

#[test]
fn directive_keywords() {
    let found = complete_without_model("#inc$0");
    assert_eq!(labels(&found), ["#include"]);
    assert_eq!(found.items[0].replace, 0..4);
}

#[test]
fn fuzzy_matching_is_by_word_starts() {
    assert!(fuzzy_match("", "x"));
    assert!(fuzzy_match("are", "AnyRefNode"));
    assert!(fuzzy_match("Palm", "Main.ArmModel.Segs.ForeArm.PalmNode"));
    assert!(!fuzzy_match("nyr", "AnyRefNode"));
    assert!(!fuzzy_match("zz", "AnyRefNode"));
}
