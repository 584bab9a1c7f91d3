//! Tests of the catalog against AnyBody's own list of classes and of the evidence flags
//! (`name_only`, `never_builtin`, `complete` with its `evidence`).

use super::*;
use std::collections::HashSet;

/// The class names of AnyBody's Reference Manual (`reference_manual_classes.txt`, MIT-licensed,
/// see `reference_manual_classes.LICENSE`), one per line.
fn reference_manual_classes() -> Vec<&'static str> {
    include_str!("reference_manual_classes.txt")
        .lines()
        .map(str::trim)
        .filter(|line| !line.is_empty())
        .collect()
}

#[test]
fn every_class_of_the_reference_manual_is_known() {
    let cat = catalog();
    let names = reference_manual_classes();
    assert_eq!(names.len(), 584, "the Reference Manual lists 584 classes");
    let unknown: Vec<&str> = names
        .iter()
        .copied()
        .filter(|name| cat.class(name).is_none())
        .collect();
    assert!(
        unknown.is_empty(),
        "classes unknown to the catalog: {unknown:?}"
    );
    // A known class is never offered a "did you mean" either.
    for name in &names {
        assert_eq!(cat.suggest_class(name), None, "{name}");
    }
}

#[test]
fn the_classes_beyond_the_manual_are_synthetic_or_deprecated() {
    let cat = catalog();
    let listed: HashSet<&str> = reference_manual_classes().into_iter().collect();
    let extra: Vec<&str> = cat
        .classes()
        .filter(|class| !listed.contains(class.name.as_str()))
        .map(|class| class.name.as_str())
        .collect();
    for name in &extra {
        let class = cat.class(name).expect("listed by the catalog");
        assert!(
            class.synthetic || class.deprecated.is_some() || class.deprecated_alias_of.is_some(),
            "{name} is not in the Reference Manual and not marked synthetic or deprecated"
        );
    }
    let mut extra = extra;
    extra.sort_unstable();
    assert_eq!(
        extra,
        [
            "AnyBuiltinFolder",
            "AnyDataMarkerVirtual",
            "AnyRecruitmentCriterionTerm",
            "AnyRefFrameOutput"
        ]
    );
}

#[test]
fn a_class_known_by_name_only_accepts_any_member() {
    let cat = catalog();
    for class in cat.classes().filter(|class| class.name_only) {
        assert!(
            class.members.is_empty() && !class.complete,
            "{}: a name-only class lists no members and is not complete",
            class.name
        );
        assert!(cat.is_name_only(&class.name));
        assert!(!cat.member_list_complete(&class.name), "{}", class.name);
    }
    assert!(cat.is_name_only("AnyKinMeasureNormComb"));
    assert!(
        cat.is_subclass_of("AnyKinMeasureNormComb", "AnyKinMeasure"),
        "a measure fills a measure slot"
    );
    assert!(!cat.is_name_only("AnySeg"));
    assert!(!cat.is_name_only("NoSuchClass"));
}

#[test]
fn every_class_has_the_root_as_its_last_ancestor() {
    let cat = catalog();
    for class in cat.classes().filter(|c| c.deprecated_alias_of.is_none()) {
        let last = cat.ancestors(&class.name).last().map(|c| c.name.as_str());
        assert_eq!(last, Some("AnyObject"), "{}", class.name);
    }
    assert!(cat.is_subclass_of("AnyVar", "AnyObject"));
    assert!(cat.is_subclass_of("AnySeg", "AnyObject"));
}

/// The classes of members that AnyBody builds in: none of them may be (or derive from) a class
/// marked `never_builtin`, or the checker would call a real built-in member unresolved.
#[test]
fn no_builtin_member_has_a_never_builtin_class() {
    let cat = catalog();
    let never: Vec<&ClassInfo> = cat.classes().filter(|c| c.never_builtin).collect();
    for class in cat.classes() {
        for member in &class.members {
            let Some(ty) = member.class_name() else {
                continue;
            };
            for marked in &never {
                assert!(
                    !cat.is_subclass_of(ty, &marked.name),
                    "{}.{} is a built-in {ty}, but {} is marked never_builtin",
                    class.name,
                    member.name,
                    marked.name
                );
            }
        }
    }
    for class in [
        "AnyRefNode",
        "AnySeg",
        "AnyRevoluteJoint",
        "AnyMuscleViaPoint",
    ] {
        assert!(!cat.can_be_builtin_member(class), "{class}");
    }
    // A driver's Reaction, a joint's constraints, a study's operations, a frame's drawing, an
    // output file's header are built in.
    for class in [
        "AnyReacForce",
        "AnyKinEq",
        "AnyKinLinear",
        "AnyMechOprKinAnl",
        "AnyDrawRefFrame",
        "AnyOutputFileHeaderFormat",
        "AnyFunInterpol",
        "NoSuchClass",
    ] {
        assert!(cat.can_be_builtin_member(class), "{class}");
    }
}

#[test]
fn every_complete_class_says_how_it_is_known() {
    let cat = catalog();
    for class in cat.classes().filter(|c| c.complete) {
        assert!(
            class
                .evidence
                .as_deref()
                .is_some_and(|e| !e.trim().is_empty()),
            "{} is complete without evidence",
            class.name
        );
    }
    for class in cat.classes().filter(|c| c.evidence.is_some()) {
        assert!(
            class.complete,
            "{} has evidence but is not complete",
            class.name
        );
    }
}

#[test]
fn the_output_file_header_has_its_column_names_switch() {
    let cat = catalog();
    let found = cat
        .member_path("AnyOutputFile", "Header.ColumnNamesOnOff")
        .expect("Header.ColumnNamesOnOff resolves");
    assert_eq!(found[1].member.ty, "AnySwitch");
}

/// Every class whose member list is complete, with its members (own and inherited): a change
/// to any complete list shows here.
#[test]
fn snapshot_of_the_complete_classes() {
    let cat = catalog();
    let mut text = String::new();
    for class in cat.classes().filter(|c| cat.member_list_complete(&c.name)) {
        text.push_str(&cat.describe_class(&class.name).unwrap_or_default());
        text.push('\n');
    }
    insta::assert_snapshot!("complete_classes", text);
}
