//! When an unresolved name is an error and when only a warning (docs/diagnostics.md, "When an
//! unresolved name is an error"), and which reference kinds AnyBody accepts.
//!
//! Some cases need a class the catalog marks `never_builtin` or `name_only`, or a class whose
//! member list is marked complete: they run against a copy of the catalog with those flags
//! set here, so that they hold whatever the catalog data says today.

use anyscript_model::catalog::{CATALOG_JSON, Catalog, catalog};
use anyscript_model::check::check;
use anyscript_model::model::Model;
use anyscript_model::preprocess::{self, Options};
use anyscript_syntax::diagnostics::Severity;
use anyscript_syntax::source::MemoryFiles;

/// The catalog with `never_builtin` set on `never_builtin`, `complete` on `complete` and
/// `name_only` on `name_only`.
fn marked(never_builtin: &[&str], complete: &[&str], name_only: &[&str]) -> Catalog {
    let mut flags = Vec::new();
    flags.extend(
        never_builtin
            .iter()
            .map(|&class| (class, "never_builtin", true)),
    );
    flags.extend(complete.iter().map(|&class| (class, "complete", true)));
    flags.extend(name_only.iter().map(|&class| (class, "name_only", true)));
    with_flags(&flags)
}

/// The catalog with each (class, flag, value) of `flags` set.
fn with_flags(flags: &[(&str, &str, bool)]) -> Catalog {
    let mut data: serde_json::Value = serde_json::from_str(CATALOG_JSON).expect("catalog JSON");
    let classes = data["classes"].as_array_mut().expect("a class list");
    for class in classes {
        let name = class["name"].as_str().unwrap_or_default().to_owned();
        for &(flagged, flag, value) in flags {
            if flagged == name {
                class[flag] = serde_json::Value::Bool(value);
            }
        }
    }
    Catalog::from_json(&data.to_string()).expect("the marked catalog loads")
}

/// The catalog with `never_builtin` on the declared-only kinds, and the fixed frame's member
/// list not complete (so that its unknown names are decided by the reference's class).
fn partial_frame() -> Catalog {
    let mut flags: Vec<(&str, &str, bool)> = [
        "AnyRefNode",
        "AnySeg",
        "AnyMuscle",
        "AnyJoint",
        "AnyKinMeasure",
    ]
    .iter()
    .map(|&class| (class, "never_builtin", true))
    .collect();
    flags.push(("AnyFixedRefFrame", "complete", false));
    with_flags(&flags)
}

/// The catalog as the checks use it once the catalog data marks the classes that no class has
/// as a built-in member.
fn with_never_builtin() -> Catalog {
    marked(
        &[
            "AnyRefNode",
            "AnySeg",
            "AnyMuscle",
            "AnyJoint",
            "AnyKinMeasure",
        ],
        &[],
        &[],
    )
}

/// (severity, code, message) of every diagnostic of the one-file model `text`.
fn diagnostics(catalog: &Catalog, text: &str) -> Vec<(Severity, &'static str, String)> {
    let files = MemoryFiles::from_fixture(&format!("//- /m/main.any\n{text}"));
    let unit = preprocess::preprocess(&files, "/m/main.any", &Options::default());
    let tree = anyscript_syntax::parse::parse(&unit.text);
    let model = Model::build(&tree, &unit.text, catalog);
    let mut found: Vec<_> = unit
        .diagnostics
        .iter()
        .chain(check(&unit, &tree, &model, catalog).iter())
        .map(|d| (d.severity, d.code, d.message.clone()))
        .collect();
    found.sort_by(|a, b| a.1.cmp(b.1).then(a.2.cmp(&b.2)));
    found
}

fn codes(catalog: &Catalog, text: &str) -> Vec<(Severity, &'static str)> {
    diagnostics(catalog, text)
        .into_iter()
        .map(|(severity, code, _)| (severity, code))
        .collect()
}

/// A model with a fixed frame holding a node, a segment with a node and a joint, into which
/// `extra` is put inside `Main.Model`.
fn arm(extra: &str) -> String {
    format!(
        "Main = {{
  AnyFolder Model = {{
    AnyFixedRefFrame GlobalRef = {{
      AnyRefNode DeltodeusA = {{ sRel = {{0, 0, 0}}; }};
    }};
    AnyFolder Segs = {{
      AnySeg UpperArm = {{
        Mass = 2; Jii = {{0.01, 0.01, 0.01}};
        AnyRefNode ShoulderNode = {{ sRel = {{0, 0.1, 0}}; }};
      }};
    }};
    AnyFolder Jnts = {{
      AnyRevoluteJoint Shoulder = {{
        Axis = z;
        AnyRefFrame &Ground = ..GlobalRef.DeltodeusA;
        AnyRefNode &Arm = ..Segs.UpperArm.ShoulderNode;
      }};
    }};
    AnyFolder Refs = {{
{extra}
    }};
  }};
}};
"
    )
}

#[test]
fn the_base_model_is_clean_with_either_catalog() {
    assert_eq!(codes(catalog(), &arm("")), []);
    assert_eq!(codes(&with_never_builtin(), &arm("")), []);
}

#[test]
fn a_typo_in_a_reference_of_a_never_builtin_class_is_an_error() {
    let cases = [
        // The last name, in an object of a class known in part (AnyFixedRefFrame, AnySeg).
        "AnyRefNode &Org = .GlobalRef.DeltodeusAx;",
        "AnyRefNode &Node = .Segs.UpperArm.ShoulderNodeX;",
        // After `Main.`.
        "AnyRefNode &Node = Main.Model.Segs.UpperArm.ShoulderNodeX;",
        // The middle name: what follows must be declared too.
        "AnyRefNode &Node = .Segs.UpperArm.ShoulderNod.Sub;",
        // A segment reference whose name is a typo in a folder (complete: an error already).
        "AnySeg &Seg = .Segs.UpperArn;",
    ];
    let strict = with_never_builtin();
    for case in cases {
        let found = diagnostics(&strict, &arm(case));
        assert_eq!(
            found.iter().map(|(s, c, _)| (*s, *c)).collect::<Vec<_>>(),
            [(Severity::Error, "unresolved-object")],
            "{case}: {found:?}"
        );
        assert!(found[0].2.contains("Unresolved object."), "{found:?}");
    }
    let found = diagnostics(&strict, &arm("AnyRefNode &Org = .GlobalRef.DeltodeusAx;"));
    assert!(
        found[0]
            .2
            .starts_with(".GlobalRef.DeltodeusAx : Unresolved object. Did you mean 'DeltodeusA'?"),
        "{found:?}"
    );
}

#[test]
fn without_the_flag_a_near_miss_stays_a_warning_that_says_why() {
    let catalog = with_flags(&[
        ("AnyRefNode", "never_builtin", false),
        ("AnyFixedRefFrame", "complete", false),
    ]);
    let found = diagnostics(&catalog, &arm("AnyRefNode &Org = .GlobalRef.DeltodeusAx;"));
    assert_eq!(found.len(), 1, "{found:?}");
    assert_eq!(
        (found[0].0, found[0].1),
        (Severity::Warning, "possible-typo")
    );
    assert!(found[0].2.contains("Not an error"), "{found:?}");
}

#[test]
fn with_todays_catalog_the_typos_of_the_issue_are_errors() {
    // AnyRefNode is never built in and AnyFixedRefFrame's list is complete in the catalog.
    for case in [
        "AnyRefNode &Org = .GlobalRef.DeltodeusAx;",
        "AnyRefNode &Node = .Segs.UpperArm.ShoulderNodeX;",
    ] {
        let found = codes(catalog(), &arm(case));
        assert_eq!(found, [(Severity::Error, "unresolved-object")], "{case}");
    }
}

#[test]
fn a_reference_of_a_class_that_can_be_built_in_stays_a_warning() {
    // AnyRefFrame is not marked: a frame may be a built-in member of a class known in part.
    let found = diagnostics(
        &partial_frame(),
        &arm("AnyRefFrame &Org = .GlobalRef.DeltodeusAx;"),
    );
    assert_eq!(
        found.iter().map(|(s, c, _)| (*s, *c)).collect::<Vec<_>>(),
        [(Severity::Warning, "possible-typo")],
        "{found:?}"
    );
}

#[test]
fn a_name_in_an_object_of_a_name_only_class_is_accepted() {
    let catalog = with_flags(&[
        ("AnyRefNode", "never_builtin", true),
        ("AnyFixedRefFrame", "name_only", true),
        ("AnyFixedRefFrame", "complete", false),
    ]);
    assert_eq!(
        codes(&catalog, &arm("AnyRefNode &Org = .GlobalRef.DeltodeusAx;")),
        []
    );
}

#[test]
fn an_unknown_name_on_the_right_of_a_built_in_member_of_a_complete_class_is_an_error() {
    let study = |catalog: &Catalog| {
        codes(
            catalog,
            "Main = { AnyBodyStudy Study = { AnyFolder &M = Main; tEnd = NoSuchValue; Gravity = {0, -9.81, 0}; }; };",
        )
    };
    let complete = marked(
        &[],
        &["AnyBodyStudy", "AnyKinStudy", "AnyTimeStudy", "AnyStudy"],
        &[],
    );
    assert!(complete.member_list_complete("AnyBodyStudy"));
    assert_eq!(study(&complete), [(Severity::Error, "unresolved-object")]);
}

#[test]
fn a_misspelt_member_near_a_known_one_is_an_error() {
    let found = diagnostics(
        catalog(),
        "Main = { AnyFolder J = { AnyRevoluteJoint Shoulder = { Axisq = z; }; }; };",
    );
    let misspelt: Vec<_> = found
        .iter()
        .filter(|(_, _, message)| message.contains("Axisq"))
        .collect();
    assert_eq!(misspelt.len(), 1, "{found:?}");
    assert_eq!(
        (misspelt[0].0, misspelt[0].1),
        (Severity::Error, "unknown-member")
    );
    assert!(misspelt[0].2.contains("Did you mean 'Axis'?"), "{found:?}");
}

#[test]
fn a_misspelt_member_near_a_declared_sibling_is_an_error() {
    let found = diagnostics(
        catalog(),
        "Main = { AnySeg S = { Mass = 1; Jii = {1, 1, 1}; AnyVar Lenght0 = 1; Lenght1 = 2; }; };",
    );
    assert!(
        found.iter().any(|(s, c, m)| *s == Severity::Error
            && *c == "unknown-member"
            && m.contains("'Lenght0'")),
        "{found:?}"
    );
}

#[test]
fn a_member_far_from_every_known_name_stays_a_warning() {
    // On a class the catalog knows only in part (the joint's list is complete in the data).
    let partial = with_flags(&[("AnyRevoluteJoint", "complete", false)]);
    let found = diagnostics(
        &partial,
        "Main = { AnyFolder J = { AnyRevoluteJoint Shoulder = { Axis = z; CompletelyOther = 1; }; }; };",
    );
    let other: Vec<_> = found
        .iter()
        .filter(|(_, _, message)| message.contains("CompletelyOther"))
        .collect();
    assert_eq!(other.len(), 1, "{found:?}");
    assert_eq!(
        (other[0].0, other[0].1),
        (Severity::Warning, "unknown-member-unverified")
    );
}

#[test]
fn a_member_of_a_name_only_class_is_accepted() {
    let catalog = with_flags(&[
        ("AnyRevoluteJoint", "name_only", true),
        ("AnyRevoluteJoint", "complete", false),
    ]);
    let found = diagnostics(
        &catalog,
        "Main = { AnyFolder J = { AnyRevoluteJoint Shoulder = { Axisq = z; }; }; };",
    );
    assert!(
        !found
            .iter()
            .any(|(_, _, message)| message.contains("Axisq")),
        "{found:?}"
    );
}

/// The reference kinds of item 4: the target's class must be the declared class or derive
/// from it.
mod reference_kinds {
    use super::*;

    fn reference_class_errors(catalog: &Catalog, extra: &str) -> Vec<String> {
        diagnostics(catalog, &arm(extra))
            .into_iter()
            .filter(|(_, code, _)| *code == "reference-class")
            .map(|(_, _, message)| message)
            .collect()
    }

    #[test]
    fn a_base_class_reference_to_a_subclass_is_fine() {
        for case in [
            // AnyRefNode derives from AnyRefFrame.
            "AnyRefFrame &f = .Segs.UpperArm.ShoulderNode;",
            "AnyRefFrame &g = .GlobalRef;",
            "AnyRefFrame &s = .Segs.UpperArm;",
            // A joint is a kinematic measure.
            "AnyKinMeasure &m = .Jnts.Shoulder;",
            "AnyJoint &j = .Jnts.Shoulder;",
            "AnyFolder &any = .Segs;",
            "AnyFolder &seg = .Segs.UpperArm;",
        ] {
            assert_eq!(
                reference_class_errors(catalog(), case),
                Vec::<String>::new(),
                "{case}"
            );
        }
    }

    #[test]
    fn a_muscle_is_a_kinematic_measure() {
        let text = "Main = {
  AnyFolder M = {
    AnyFixedRefFrame G = { AnyRefNode A = { sRel = {0, 0, 0}; }; AnyRefNode B = { sRel = {1, 0, 0}; }; };
    AnyMuscleModel Model = { F0 = 100; };
    AnyViaPointMuscle Mus = { AnyMuscleModel &Mdl = .Model; AnyRefNode &O = .G.A; AnyRefNode &I = .G.B; };
    AnyKinMeasure &m = .Mus;
  };
};";
        let found: Vec<_> = diagnostics(catalog(), text)
            .into_iter()
            .filter(|(_, code, _)| *code == "reference-class")
            .collect();
        assert!(found.is_empty(), "{found:?}");
    }

    #[test]
    fn a_subclass_reference_to_a_base_class_object_is_an_error() {
        assert_eq!(
            reference_class_errors(catalog(), "AnyRefNode &n = .GlobalRef;"),
            [
                "Reference of class 'AnyRefNode' cannot refer to an object of class 'AnyFixedRefFrame'"
            ]
        );
        assert_eq!(
            reference_class_errors(catalog(), "AnySeg &s = .Segs;"),
            ["Reference of class 'AnySeg' cannot refer to an object of class 'AnyFolder'"]
        );
        assert_eq!(
            reference_class_errors(catalog(), "AnyRefNode &n = .Segs.UpperArm;"),
            ["Reference of class 'AnyRefNode' cannot refer to an object of class 'AnySeg'"]
        );
        assert_eq!(
            reference_class_errors(
                catalog(),
                "AnyRevoluteJoint &j = .Segs.UpperArm.ShoulderNode;"
            ),
            [
                "Reference of class 'AnyRevoluteJoint' cannot refer to an object of class 'AnyRefNode'"
            ]
        );
    }

    #[test]
    fn references_to_value_classes() {
        let text = |reference: &str| {
            format!(
                "Main = {{ AnyFolder F = {{ AnyVar x = 1; AnyVec3 v = {{1, 2, 3}}; AnyString s = \"a\"; {reference} }}; }};"
            )
        };
        let errors = |reference: &str| -> Vec<String> {
            diagnostics(catalog(), &text(reference))
                .into_iter()
                .filter(|(_, code, _)| *code == "reference-class")
                .map(|(_, _, message)| message)
                .collect()
        };
        assert_eq!(errors("AnyVar &r = x;"), Vec::<String>::new());
        assert_eq!(errors("AnyVec3 &r = v;"), Vec::<String>::new());
        assert_eq!(errors("AnyString &r = s;"), Vec::<String>::new());
        assert_eq!(
            errors("AnyString &r = x;"),
            ["Reference of class 'AnyString' cannot refer to an object of class 'AnyVar'"]
        );
        assert_eq!(
            errors("AnySeg &r = x;"),
            ["Reference of class 'AnySeg' cannot refer to an object of class 'AnyVar'"]
        );
    }

    #[test]
    fn never_an_error_when_a_class_is_unknown_or_name_only() {
        assert_eq!(
            reference_class_errors(catalog(), "AnyNoSuchClass &n = .GlobalRef;"),
            Vec::<String>::new()
        );
        let name_only = marked(&[], &[], &["AnyRefNode"]);
        assert_eq!(
            reference_class_errors(&name_only, "AnyRefNode &n = .GlobalRef;"),
            Vec::<String>::new()
        );
        let name_only_target = marked(&[], &[], &["AnyFixedRefFrame"]);
        assert_eq!(
            reference_class_errors(&name_only_target, "AnyRefNode &n = .GlobalRef;"),
            Vec::<String>::new()
        );
    }
}

#[test]
fn a_typo_in_every_position_of_a_reference_in_a_partly_known_object_is_an_error() {
    // The references are declared inside a joint (a class known in part): a plain first name
    // is looked up in the joint itself.
    let model = |reference: &str| {
        format!(
            "Main = {{
  AnyFolder Model = {{
    AnyFixedRefFrame GlobalRef = {{ AnyRefNode Node = {{ sRel = {{0, 0, 0}}; }}; }};
    AnyRevoluteJoint Hinge = {{
      Axis = z;
      AnyRefNode &Own = Node;
      AnyRefNode Node = {{ sRel = {{0, 0, 0}}; }};
      AnyRefFrame &Ground = .GlobalRef;
      {reference}
    }};
  }};
}};
"
        )
    };
    let strict = with_never_builtin();
    for (case, expected) in [
        // First name, plain: looked up in the joint.
        ("AnyRefNode &First = Nod;", "Nod : Unresolved object."),
        // First name after `.`: looked up in the folder (complete): an error with any catalog.
        (
            "AnyRefNode &Dot = .GlobalRf.Node;",
            ".GlobalRf : Unresolved object.",
        ),
        // Last name after `.`, in the fixed frame (known in part).
        (
            "AnyRefNode &Last = .GlobalRef.Nodee;",
            ".GlobalRef.Nodee : Unresolved object.",
        ),
        // After `Main.`.
        (
            "AnyRefNode &Abs = Main.Model.GlobalRef.Nodee;",
            "Main.Model.GlobalRef.Nodee : Unresolved object.",
        ),
        // Middle name, followed by another.
        (
            "AnyRefNode &Mid = .GlobalRef.Nod.Sub;",
            ".GlobalRef.Nod : Unresolved object.",
        ),
    ] {
        let found = diagnostics(&strict, &model(case));
        assert_eq!(found.len(), 1, "{case}: {found:?}");
        assert_eq!(
            (found[0].0, found[0].1),
            (Severity::Error, "unresolved-object"),
            "{case}: {found:?}"
        );
        assert!(found[0].2.starts_with(expected), "{case}: {found:?}");
    }
    assert_eq!(codes(&strict, &model("")), []);
}

#[test]
fn a_name_read_far_from_every_known_name_is_a_warning() {
    // `tEnd = tFinal;` in a study: AnyBodyStudy is known in part, so `tFinal` may be a
    // built-in member, but nothing says it is.
    let partial = with_flags(&[("AnyBodyStudy", "complete", false)]);
    let found = diagnostics(
        &partial,
        "Main = { AnyFolder M = {}; AnyBodyStudy Study = { AnyFolder &Model = .M; tEnd = tFinal; }; };",
    );
    let read: Vec<_> = found
        .iter()
        .filter(|(_, _, message)| message.contains("'tFinal'"))
        .collect();
    assert_eq!(read.len(), 1, "{found:?}");
    assert_eq!(
        (read[0].0, read[0].1),
        (Severity::Warning, "unknown-name-unverified")
    );
    // A member the catalog knows, and a member of a built-in member, are not in doubt.
    let known = diagnostics(
        &partial,
        "Main = { AnyFolder M = {}; AnyBodyStudy Study = { AnyFolder &Model = .M; tEnd = nStep*0.01 + Kinematics.KinematicTol; }; };",
    );
    assert!(known.is_empty(), "{known:?}");
}

#[test]
fn the_language_constants_are_found_from_every_scope() {
    let found = diagnostics(
        catalog(),
        "Main = { AnyFolder F = { AnyVar Big = AnyScript.Float.MaxVal; AnyVar Small = AnyScript.Float.MinVal; }; };",
    );
    assert!(found.is_empty(), "{found:?}");
}
