use super::fixture::{analyse, at, show};
use super::*;
use anyscript_model::analysis::Analysis;

/// A small arm over three files, with a macro, a path macro and a class template.
const ARM: &str = r#"
//- /main.any
#include "Parameters.any"
#path MODEL_DIR "Model"
#define SHOULDER ShoulderNode
Main = {
  AnyFolder ArmModel = {
    #include "<MODEL_DIR>/Segs.any"
    AnyFolder Jnts = {
      AnyRevoluteJoint Elbow = {
        Axis = z;
        AnyRefNode &UpperArmNode = ..Segs.UpperArm.ElbowNode;
        AnyRefNode &ForeArmNode = ..Segs.ForeArm.ElbowNode;
      };
    };
    AnyFolder Refs = {
      AnyRefNode &Node = .Jnts.Elbow.UpperArmNode;
      AnyVar X = Node.sRel[0];
      AnyRefNode &Shoulder = .Segs.UpperArm.SHOULDER;
      AnyRefNode &Hand = .Segs.ForeArm.Hand.Node;
    };
    Segs.UpperArm.ElbowNode = { AnyVar Extra = 1; };
    Segs.UpperArm.Scale = 2;
  };
};
//- /Parameters.any
#define MASS 2
#class_template Marker(POS) {
  AnyRefNode Node = { sRel = POS; };
};
//- /Model/Segs.any
AnyFolder Segs = {
  AnySeg UpperArm = {
    Mass = MASS; Jii = {0.01, 0.01, 0.01};
    AnyVar Scale ??= 1;
    AnyRefNode ShoulderNode = { sRel = {-0.2, 0, 0}; };
    AnyRefNode ElbowNode = { sRel = {0.2, 0, 0}; };
  };
  AnySeg ForeArm = {
    Mass = 1; Jii = {0.01, 0.01, 0.01};
    AnyRefNode ElbowNode = { sRel = {-0.2, 0, 0}; };
    Marker Hand(POS = {0.2, 0, 0});
  };
};
"#;

fn arm() -> Analysis {
    let analysis = analyse(ARM);
    assert_eq!(analysis.error_count(), 0, "{:#?}", analysis.diagnostics);
    analysis
}

fn goto(analysis: &Analysis, path: &str, needle: &str, shift: usize, follow: bool) -> String {
    let (file, offset) = at(analysis, path, needle, shift);
    definition(analysis, file, offset, follow)
        .map_or("none".to_owned(), |location| show(analysis, &location))
}

#[test]
fn definition_follows_references_and_declaration_stops_at_them() {
    let analysis = arm();
    let lines = [
        // `ElbowNode` in `..Segs.UpperArm.ElbowNode`, across the include.
        goto(&analysis, "/main.any", "UpperArm.ElbowNode;", 9, true),
        // `Node` is a reference to a reference: definition goes to the end of the chain,
        // declaration stops at the reference.
        goto(&analysis, "/main.any", "Node.sRel", 0, true),
        goto(&analysis, "/main.any", "Node.sRel", 0, false),
        // A step of a re-open's left side.
        goto(&analysis, "/main.any", "UpperArm.ElbowNode = {", 0, true),
        // The include path leads to the file, the path macro in it to its `#path`.
        goto(&analysis, "/main.any", "Segs.any\"", 2, true),
        goto(&analysis, "/main.any", "<MODEL_DIR>", 3, true),
        // A macro use leads to its `#define`, a class template instance to the template.
        goto(&analysis, "/Model/Segs.any", "MASS", 1, true),
        goto(&analysis, "/Model/Segs.any", "Marker", 2, true),
        // An assignment out of place leads to the declaration of what it assigns.
        goto(&analysis, "/main.any", "Scale = 2", 1, true),
        // A member the model assigns has no declaration of its own: its first assignment.
        goto(&analysis, "/Model/Segs.any", "Jii", 1, true),
    ];
    insta::assert_snapshot!(lines.join("\n"));
}

#[test]
fn references_are_the_uses_of_the_object_as_written() {
    let analysis = arm();
    let (file, offset) = at(&analysis, "/Model/Segs.any", "ElbowNode = { sRel = {0.2", 1);
    let with: Vec<String> = references(&analysis, file, offset, true)
        .iter()
        .map(|l| show(&analysis, l))
        .collect();
    let without = references(&analysis, file, offset, false).len();
    // Uses through the references `UpperArmNode` and `Node` are uses of those references.
    insta::assert_snapshot!(format!(
        "{}\nwithout the declaration: {without}",
        with.join("\n")
    ));
    let (file, offset) = at(&analysis, "/Parameters.any", "MASS", 1);
    let lines: Vec<String> = references(&analysis, file, offset, true)
        .iter()
        .map(|l| show(&analysis, l))
        .collect();
    insta::assert_snapshot!(lines.join("\n"));
}

#[test]
fn rename_edits_every_use_across_files() {
    let analysis = arm();
    let (file, offset) = at(&analysis, "/main.any", "UpperArm.ElbowNode;", 9);
    let edits: Vec<String> = rename(&analysis, file, offset, "Elbow")
        .unwrap_or_else(|reason| panic!("{reason}"))
        .iter()
        .map(|l| show(&analysis, l))
        .collect();
    insta::assert_snapshot!(edits.join("\n"));
}

#[test]
fn rename_refuses_with_a_reason() {
    let analysis = arm();
    let attempt = |path: &str, needle: &str, shift: usize, name: &str| {
        let (file, offset) = at(&analysis, path, needle, shift);
        match rename(&analysis, file, offset, name) {
            Ok(edits) => format!("{name}: {} edits", edits.len()),
            Err(reason) => format!("{name}: {reason}"),
        }
    };
    let lines = [
        // Used inside the expansion of a macro.
        attempt("/Model/Segs.any", "ShoulderNode", 1, "Shoulder"),
        // Declared inside a class template's body.
        attempt("/main.any", "Hand.Node", 6, "Point"),
        attempt("/main.any", "UpperArm.ElbowNode;", 9, "9lives"),
        attempt("/main.any", "UpperArm.ElbowNode;", 9, "ShoulderNode"),
        attempt("/main.any", "UpperArm.ElbowNode;", 9, "Mass"),
        attempt("/Model/Segs.any", "Jii", 1, "Inertia"),
        attempt("/main.any", "Main", 1, "Root"),
    ];
    insta::assert_snapshot!(lines.join("\n"));
}

#[test]
fn include_paths_link_to_the_files() {
    let analysis = arm();
    let main = analysis.unit.main;
    let links: Vec<String> = document_links(&analysis, main)
        .iter()
        .map(|link| {
            let text = &analysis.file(main).text[link.range.clone()];
            format!("{text} -> {}", analysis.file(link.target).path)
        })
        .collect();
    insta::assert_snapshot!(links.join("\n"));
}
