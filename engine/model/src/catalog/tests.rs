//! Tests of the catalog data against itself and against the names the public models use.

use super::*;
use std::collections::HashSet;

/// The names the public AnyBody models use (`names_in_use.json`, gathered once from their
/// declarations: classes with the members assigned in them, the classes the mechanics relies on,
/// the functions called).
fn names_in_use() -> serde_json::Value {
    serde_json::from_str(include_str!("names_in_use.json")).expect("names_in_use.json parses")
}

/// The built-in classes declared in the public models, each with the member paths assigned in
/// its bodies.
fn builtin_corpus_classes() -> Vec<(String, Vec<String>)> {
    let names = names_in_use();
    let classes = names["classes_in_use"]
        .as_object()
        .expect("classes_in_use is an object");
    classes
        .iter()
        .map(|(name, members)| {
            let members = members
                .as_array()
                .expect("a class's members are a list")
                .iter()
                .filter_map(|member| member.as_str().map(str::to_owned))
                .collect();
            (name.clone(), members)
        })
        .collect()
}

/// One list of names of `names_in_use.json`.
fn name_list(key: &str) -> Vec<String> {
    names_in_use()[key]
        .as_array()
        .unwrap_or_else(|| panic!("{key} is a list"))
        .iter()
        .filter_map(|name| name.as_str().map(str::to_owned))
        .collect()
}

#[test]
fn the_data_file_parses() {
    let parsed = Catalog::from_json(CATALOG_JSON).expect("classes.json parses");
    assert!(parsed.classes().count() > 150);
    assert!(catalog().class("AnySeg").is_some());
}

#[test]
fn from_json_rejects_bad_data() {
    assert!(Catalog::from_json("{}").is_err());
    let twice = r#"{"classes": [
        {"name": "A", "base": null, "description": "", "folder_like": true},
        {"name": "A", "base": null, "description": "", "folder_like": true}],
        "enumerations": {}, "functions": [], "constants": []}"#;
    let error = Catalog::from_json(twice).expect_err("a duplicate class is rejected");
    assert!(error.to_string().contains("`A` is listed twice"), "{error}");
}

#[test]
fn every_base_exists_and_there_are_no_cycles() {
    let cat = catalog();
    for class in cat.classes() {
        for base in class.base.iter().chain(&class.extra_bases) {
            assert!(
                cat.class(base).is_some(),
                "{}: unknown base `{base}`",
                class.name
            );
        }
        // Depth-first walk over base and extra bases; a class met again on the current path
        // is a cycle.
        fn walk<'a>(cat: &'a Catalog, name: &'a str, path: &mut Vec<&'a str>) {
            assert!(
                !path.contains(&name),
                "inheritance cycle: {} -> {name}",
                path.join(" -> ")
            );
            path.push(name);
            if let Some(class) = cat.class(name) {
                for base in class.base.iter().chain(&class.extra_bases) {
                    walk(cat, base, path);
                }
            }
            path.pop();
        }
        walk(cat, &class.name, &mut Vec::new());
    }
    let roots: Vec<&str> = cat
        .classes()
        .filter(|c| c.base.is_none() && c.deprecated_alias_of.is_none())
        .map(|c| c.name.as_str())
        .collect();
    assert_eq!(roots, ["AnyObject"], "AnyObject is the one root");
    let children: Vec<&str> = cat
        .classes()
        .filter(|c| c.base.as_deref() == Some("AnyObject"))
        .map(|c| c.name.as_str())
        .collect();
    assert_eq!(
        children,
        ["AnyFolder", "AnyValue"],
        "folders and values are the two families under the root"
    );
}

#[test]
fn every_member_type_and_slot_class_is_known() {
    let cat = catalog();
    for class in cat.classes() {
        let mut names = HashSet::new();
        for member in &class.members {
            assert!(
                names.insert(member.name.as_str()),
                "{}: member {} twice",
                class.name,
                member.name
            );
            for alias in &member.aliases {
                assert!(
                    names.insert(alias.name.as_str()),
                    "{}: alias {} clashes",
                    class.name,
                    alias.name
                );
            }
            match member.enumeration() {
                Some(enumeration) => assert!(
                    cat.enumeration(enumeration).is_some(),
                    "{}.{}: unknown enumeration `{enumeration}`",
                    class.name,
                    member.name
                ),
                None => assert!(
                    cat.class(&member.ty)
                        .is_some_and(|c| c.deprecated_alias_of.is_none()),
                    "{}.{}: unknown type `{}`",
                    class.name,
                    member.name,
                    member.ty
                ),
            }
            assert!(
                !member.description.is_empty(),
                "{}.{} has no description",
                class.name,
                member.name
            );
            if member.kind == MemberKind::Subobject {
                assert!(
                    member.class_name().is_some(),
                    "{}.{}: a sub-object has a class",
                    class.name,
                    member.name
                );
            }
            if matches!(member.kind, MemberKind::Subobject | MemberKind::Output) {
                // AnyFolder's member list is complete (it has none), so a built-in folder typed
                // AnyFolder would make every member assigned or read in it an error.
                assert_ne!(
                    member.ty, "AnyFolder",
                    "{}.{}: give built-in folders their own class",
                    class.name, member.name
                );
            }
        }
        for slot in &class.reference_slots {
            assert!(
                cat.class(&slot.class).is_some(),
                "{}: slot class `{}`",
                class.name,
                slot.class
            );
            assert!(
                slot.max.is_none_or(|max| slot.min <= max),
                "{}: slot {} min > max",
                class.name,
                slot.name
            );
        }
        if let Some(ValueShape::Enum(enumeration)) = &class.value_class {
            assert!(
                cat.enumeration(enumeration).is_some(),
                "{}: unknown enumeration",
                class.name
            );
        }
        assert!(
            !class.description.is_empty(),
            "{} has no description",
            class.name
        );
        if class.value_class.is_some() {
            assert!(
                !class.folder_like,
                "{}: a value class holds no declarations",
                class.name
            );
        }
    }
}

#[test]
fn deprecated_aliases_point_to_current_classes() {
    let cat = catalog();
    let mut aliases = 0;
    for class in cat.classes() {
        if let Some(target) = &class.deprecated_alias_of {
            aliases += 1;
            let new = cat
                .class(target)
                .unwrap_or_else(|| panic!("{} -> unknown {target}", class.name));
            assert!(
                new.deprecated_alias_of.is_none(),
                "{} -> {target} is itself an alias",
                class.name
            );
            assert!(
                class.members.is_empty() && class.base.is_none(),
                "{}: an alias holds nothing",
                class.name
            );
        }
    }
    assert!(aliases >= 3);
    for (old, new) in [
        ("AnyViaPointMuscle", "AnyMuscleViaPoint"),
        ("AnyGeneralMuscle", "AnyMuscleGeneric"),
        ("AnyShortestPathMuscle", "AnyMuscleShortestPath"),
    ] {
        let (class, used) = cat.canonical_class(old).expect("old name resolves");
        assert_eq!((class.name.as_str(), used), (new, Some(old)));
        let (class, used) = cat.canonical_class(new).expect("new name resolves");
        assert_eq!((class.name.as_str(), used), (new, None));
    }
}

#[test]
fn every_builtin_class_of_the_corpus_is_in_the_catalog() {
    let cat = catalog();
    let corpus = builtin_corpus_classes();
    assert!(
        corpus.len() >= 160,
        "names_in_use.json lists {} built-in classes",
        corpus.len()
    );
    let missing: Vec<&str> = corpus
        .iter()
        .map(|(name, _)| name.as_str())
        .filter(|name| cat.class(name).is_none())
        .collect();
    assert!(
        missing.is_empty(),
        "classes missing from the catalog: {missing:?}"
    );
    assert!(cat.class("AnyComponentDefinition").is_some());
}

#[test]
fn the_classes_the_mechanics_relies_on_are_in_the_catalog() {
    let names = name_list("mechanics_classes");
    assert!(names.len() > 50, "only {} mechanics classes", names.len());
    let missing: Vec<&String> = names
        .iter()
        .filter(|name| catalog().class(name).is_none())
        .collect();
    assert!(missing.is_empty(), "mechanics classes missing: {missing:?}");
}

/// Members that `names_in_use.json` lists for a class but that are child objects the
/// instances re-open (`Seg = { AnyRefNode X = {...}; };`), declared in an included file, a
/// template or through a reference: they are not built-in members.
const CHILD_REOPENS: &[(&str, &[&str])] = &[
    (
        "AnyFolder",
        &[
            "Model",
            "Seg",
            "Pelvis",
            "TargetObject",
            "IndividualMasses",
            "Environment",
            "Sacrum",
            "ShankR",
            "ShankL",
            "FootRight",
            "FootLeft",
            "ref_ForcePlate",
            "Seat",
            "Thorax",
            "FootRest",
            "ThighR",
            "ThighL",
        ],
    ),
    (
        "AnyRefNode",
        &[
            "cyl",
            "Via1_Extensor_Pollicis_Longus",
            "Via1_Extensor_Pollicis_Brevis",
            "I_Extensor_Carpi_Ulnaris",
            "Via_Extensor_Carpi_Radialis_Brevis",
            "I_Extensor_Carpi_Radialis_Longus",
            "Via_Extensor_Digitorum_Digit5",
            "Via_Extensor_Digitorum_Digit4",
            "Via_Extensor_Digitorum_Digit3",
            "Via_Extensor_Digitorum_Digit2",
            "I_Extensor_Digiti_Minimi",
            "Via_Extensor_Digiti_Minimi",
        ],
    ),
    ("AnyMuscleViaPoint", &["Org"]),
    ("AnyKinLinear", &["SeatRef", "ref1", "ref2"]),
    ("AnyKinRotational", &["PelvisNode", "ThighNode"]),
    (
        "AnyKinMeasureOrg",
        &[
            "Thigh",
            "HipJointRef",
            "ref1",
            "ref2",
            "Shank",
            "ThighNodeRef",
            "Talus",
            "Foot",
            "Patella",
            "Scapula",
            "ulna",
            "radius",
            "WristJointSeg",
            "thorax",
            "clavicula",
            "ThoraxShoulderISB",
            "HumerusISB",
            "ShoulderNodeRef",
            "gh",
            "humerus",
            "HandSeg",
            "Flex",
            "HipNodeRef",
            "lin",
            "rot",
        ],
    ),
    (
        "AnyKinMeasureLinComb",
        &["thorax", "Calvicula", "Scapula", "Humerus", "Shank", "Foot"],
    ),
    ("AnyDrawWidgetRot", &["node"]),
];

#[test]
fn every_member_the_corpus_assigns_resolves() {
    let cat = catalog();
    let mut checked = 0;
    let mut unresolved = Vec::new();
    for (class, members) in builtin_corpus_classes() {
        let reopens: &[&str] = CHILD_REOPENS
            .iter()
            .find(|(c, _)| *c == class)
            .map_or(&[], |(_, names)| names);
        for path in &members {
            if path.starts_with("#var") {
                continue;
            }
            let first = path.split('.').next().unwrap_or(path);
            if first == "Main" || reopens.contains(&first) {
                continue;
            }
            checked += 1;
            if cat.member_path(&class, path).is_err() {
                unresolved.push(format!("{class}.{path}"));
            }
        }
    }
    assert!(checked > 600, "only {checked} members checked");
    assert!(
        unresolved.is_empty(),
        "members the corpus assigns but the catalog lacks: {unresolved:?}"
    );
    // The exclusions must stay exclusions: a name that became a real member should leave the list.
    for (class, names) in CHILD_REOPENS {
        for name in *names {
            assert!(
                cat.member(class, name).is_none(),
                "{class}.{name} is a member now; drop it from CHILD_REOPENS"
            );
        }
    }
}

#[test]
fn obligatory_and_output_members() {
    let cat = catalog();
    let mass = cat.member("AnySeg", "Mass").expect("AnySeg.Mass");
    assert_eq!(mass.member.kind, MemberKind::Obligatory);
    let jii = cat.member("AnySeg", "Jii").expect("AnySeg.Jii");
    assert_eq!(
        (jii.member.kind, jii.member.ty.as_str()),
        (MemberKind::Obligatory, "AnyVec3")
    );
    assert_eq!(
        cat.member("AnySeg", "r0").map(|m| m.member.kind),
        Some(MemberKind::Optional)
    );
    let t = cat.member("AnyBodyStudy", "t").expect("study t");
    assert_eq!(t.member.kind, MemberKind::Output);
    assert_eq!(t.declared_in.name, "AnyTimeStudy");
    let kinematics = cat
        .member("AnyBodyStudy", "Kinematics")
        .expect("study Kinematics");
    assert_eq!(kinematics.member.kind, MemberKind::Subobject);
    assert!(cat.member("AnyBodyStudy", "InverseDynamics").is_some());
    assert_eq!(
        cat.member("AnyBodyStudy", "nStep")
            .and_then(|m| m.member.default.as_deref()),
        Some("100")
    );
    // Inherited through the frame base, and through the extra base of muscles.
    assert_eq!(
        cat.member("AnySeg", "viewRefFrame")
            .map(|m| m.declared_in.name.as_str()),
        Some("AnyRefFrame")
    );
    assert_eq!(
        cat.member("AnyMuscleViaPoint", "Pos")
            .map(|m| m.declared_in.name.as_str()),
        Some("AnyKinMeasure")
    );
    assert_eq!(
        cat.member("AnyRevoluteJoint", "Axis")
            .and_then(|m| m.member.enumeration()),
        Some("Axis")
    );
    assert!(cat.member("AnySeg", "NoSuchMember").is_none());
    let path = cat.member_path(
        "AnyBodyStudy",
        "InverseDynamics.Criterion.AuxLinearTerm.Weight",
    );
    let names: Vec<&str> = path
        .expect("resolves")
        .iter()
        .map(|m| m.member.name.as_str())
        .collect();
    assert_eq!(
        names,
        ["InverseDynamics", "Criterion", "AuxLinearTerm", "Weight"]
    );
    assert_eq!(
        cat.member_path("AnyRevoluteJoint", "Constraints.Reaction.Type")
            .map(|p| p.len()),
        Ok(3)
    );
    assert_eq!(
        cat.member_path("AnySeg", "viewRefFrame.NoSuch").err(),
        Some(1)
    );
    assert_eq!(
        cat.member_path("AnyRevoluteJoint", "Axis.x").err(),
        Some(1),
        "an enum has no members"
    );
    assert!(cat.member("NoSuchClass", "Mass").is_none());
}

#[test]
fn old_spellings_resolve_with_a_deprecation() {
    let cat = catalog();
    let old = cat
        .member("AnyMuscleModel3E", "Lfbar")
        .expect("Lfbar resolves");
    assert_eq!(old.member.name, "Lf0");
    assert!(old.is_deprecated());
    let new = cat.member("AnyMuscleModel3E", "Lf0").expect("Lf0 resolves");
    assert!(!new.is_deprecated() && new.alias_used.is_none());
    for (class, old, new) in [
        ("AnyMuscleModel3E", "Gammabar", "Gamma0"),
        ("AnyMuscleModel2ELin", "Epsilonbar", "Epsilon0"),
        ("AnyBodyStudy", "InverseDynamicAnalysis", "InverseDynamics"),
        ("AnyBodyStudy", "SetInitialConditions", "InitialConditions"),
        ("AnyViaPointMuscle", "viewMuscle", "viewMuscle"),
    ] {
        assert_eq!(
            cat.member(class, old).map(|m| m.member.name.as_str()),
            Some(new),
            "{class}.{old}"
        );
    }
    let (via, old_name) = cat.canonical_class("AnyViaPointMuscle").expect("old class");
    assert_eq!(
        (via.name.as_str(), old_name),
        ("AnyMuscleViaPoint", Some("AnyViaPointMuscle"))
    );
    assert!(
        cat.member("AnyMuscleGeneric", "ForceDirection")
            .is_some_and(|m| m.is_deprecated())
    );
}

#[test]
fn hierarchy_queries() {
    let cat = catalog();
    assert!(cat.is_subclass_of("AnySeg", "AnySeg"));
    assert!(cat.is_subclass_of("AnySeg", "AnyRefFrame"));
    assert!(cat.is_subclass_of("AnyRefNode", "AnyRefFrame"));
    assert!(cat.is_subclass_of("AnyFixedRefFrame", "AnyRefFrame"));
    assert!(cat.is_subclass_of("AnyRevoluteJoint", "AnyJoint"));
    assert!(cat.is_subclass_of("AnyRevoluteJoint", "AnyKinMeasure"));
    assert!(cat.is_subclass_of("AnyKinEqSimpleDriver", "AnyKinEq"));
    assert!(cat.is_subclass_of("AnyMuscleViaPoint", "AnyMuscle"));
    assert!(cat.is_subclass_of("AnyMuscleViaPoint", "AnyKinMeasure"));
    assert!(cat.is_subclass_of("AnyMuscleViaPoint", "AnyForceBase"));
    assert!(
        cat.is_subclass_of("AnyViaPointMuscle", "AnyMuscle"),
        "aliases are followed"
    );
    assert!(cat.is_subclass_of("AnyBodyStudy", "AnyStudy"));
    assert!(cat.is_subclass_of("AnyMechOprKinAnl", "AnyOperation"));
    assert!(!cat.is_subclass_of("AnyRefFrame", "AnySeg"));
    assert!(!cat.is_subclass_of("AnySeg", "AnyKinMeasure"));
    assert!(!cat.is_subclass_of("Unknown", "AnyFolder"));
    let chain: Vec<&str> = cat
        .ancestors("AnyRevoluteJoint")
        .map(|c| c.name.as_str())
        .collect();
    assert_eq!(
        chain,
        [
            "AnyRevoluteJoint",
            "AnyJoint",
            "AnyKinMeasureOrg",
            "AnyKinMeasure",
            "AnyFolder",
            "AnyObject"
        ]
    );
    let members = cat.members("AnySeg");
    assert_eq!(
        members
            .first()
            .map(|(c, m)| (c.name.as_str(), m.name.as_str())),
        Some(("AnySeg", "Mass"))
    );
    assert!(
        members
            .iter()
            .any(|(c, m)| c.name == "AnyMovingRefFrame" && m.name == "r")
    );
    for class in [
        "AnyRefFrame",
        "AnyKinMeasure",
        "AnyOperation",
        "AnySurface",
        "AnyForceBase",
        "AnyParamSurf",
        "AnyParamFun",
        "AnyJoint",
        "AnyMuscle",
    ] {
        assert!(
            cat.class(class).is_some_and(|c| c.r#abstract),
            "{class} is abstract"
        );
    }
    assert_eq!(
        cat.class("AnyVar").and_then(|c| c.value_class.clone()),
        Some(ValueShape::Scalar)
    );
    assert_eq!(
        cat.class("AnyKinEqType")
            .and_then(|c| c.value_class.as_ref().map(ToString::to_string)),
        Some("enum:ConstraintType".to_owned())
    );
}

#[test]
fn completeness_follows_the_bases() {
    let cat = catalog();
    assert!(cat.member_list_complete("AnyVar"));
    assert!(cat.member_list_complete("AnyFolder"));
    assert!(cat.member_list_complete("AnyRefNode"));
    assert!(cat.member_list_complete("AnySeg"));
    assert!(
        cat.member_list_complete("AnyRevoluteJoint"),
        "a joint class and its bases AnyJoint, AnyKinMeasureOrg, AnyKinMeasure are complete"
    );
    assert!(cat.member_list_complete("AnyKinEqSimpleDriver"));
    assert!(
        cat.member_path("AnySphericalJoint", "Linear.Pos").is_ok(),
        "every joint has its Linear measure"
    );
    for class in [
        "AnyMuscleViaPoint",
        "AnyMuscleShortestPath",
        "AnyForce3D",
        "AnyReacForce",
        "AnyLigamentViaPoint",
        "AnyOutputFile",
    ] {
        assert!(cat.member_list_complete(class), "{class} and its bases");
    }
    assert!(
        !cat.member_list_complete("AnyDrawPLine"),
        "a complete base (AnyDrawObject) does not make a partial class complete"
    );
    assert!(!cat.member_list_complete("AnyKinMeasureNormComb"));
    assert!(!cat.member_list_complete("AnyBodyStudy"));
    assert!(!cat.member_list_complete("AnyKinEqInterPolDriver"));
    assert!(!cat.member_list_complete("NoSuchClass"));
    // A class marked complete whose base is partial is not complete.
    for class in cat.classes().filter(|c| c.complete) {
        let complete = cat.member_list_complete(&class.name);
        let bases_complete = cat.ancestors(&class.name).all(|c| c.complete);
        assert_eq!(complete, bases_complete, "{}", class.name);
    }
}

#[test]
fn suggestions() {
    let cat = catalog();
    assert_eq!(cat.suggest_class("anyseg"), Some("AnySeg"));
    assert_eq!(
        cat.suggest_class("AnyRevolutJoint"),
        Some("AnyRevoluteJoint")
    );
    assert_eq!(
        cat.suggest_class("AnyViaPointMuscel"),
        Some("AnyMuscleViaPoint"),
        "aliases suggest the new name"
    );
    assert_eq!(cat.suggest_class("AnySeg"), None);
    assert_eq!(cat.suggest_class("Xylophone"), None);
    assert_eq!(
        cat.class_case_insensitive("anybodystudy")
            .map(|c| c.name.as_str()),
        Some("AnyBodyStudy")
    );
    assert_eq!(cat.suggest_member("AnySeg", "Mas"), Some("Mass"));
    assert_eq!(cat.suggest_member("AnySeg", "Mass"), None);
}

#[test]
fn functions_have_consistent_arities() {
    let cat = catalog();
    for function in cat.functions() {
        assert!(
            function.max_args.is_none_or(|max| function.min_args <= max),
            "{}: min_args > max_args",
            function.name
        );
        assert!(
            function.signature.starts_with(&function.name),
            "{}: signature",
            function.name
        );
    }
    let rotmat = cat.function("RotMat").expect("RotMat");
    assert!(rotmat.accepts(2) && rotmat.accepts(3) && !rotmat.accepts(1));
    assert!(cat.function("arrcat").is_some_and(|f| f.max_args.is_none()));
    assert!(
        cat.function("iffun")
            .is_some_and(|f| f.accepts(3) && !f.accepts(2))
    );
}

#[test]
fn every_function_the_public_models_call_is_known() {
    let names = name_list("functions_in_use");
    assert!(names.len() >= 55, "only {} functions", names.len());
    let missing: Vec<&String> = names
        .iter()
        .filter(|name| catalog().function(name).is_none())
        .collect();
    assert!(missing.is_empty(), "functions missing: {missing:?}");
}

#[test]
fn constants_and_enumerations() {
    let cat = catalog();
    for name in [
        "On",
        "Off",
        "pi",
        "x",
        "y",
        "z",
        "t",
        "None",
        "RotAxesAngles",
        "Bspline",
        "PiecewiseLinear",
        "RotVector",
        "KinSolOverDeterminate",
        "MSG_Message",
        "MSG_Warning",
        "MSG_ErrorFatal",
        "NonNegative",
        "NonPositive",
        "Soft",
        "Hard",
        "ForceDep",
        "MR_MinMaxStrict",
        "LowPass",
        "EqualToZero",
    ] {
        assert!(cat.constant(name).is_some(), "constant {name}");
    }
    assert_eq!(
        cat.constant("On").and_then(|c| c.value.as_deref()),
        Some("1")
    );
    assert_eq!(
        cat.constant("Off").and_then(|c| c.value.as_deref()),
        Some("0")
    );
    for (enumeration, values) in cat.enumerations() {
        assert!(!values.is_empty(), "{enumeration} is empty");
        for value in values {
            assert!(
                cat.constant(value).is_some(),
                "{enumeration}: {value} is not a constant"
            );
        }
    }
    for constant in cat.constants() {
        if let Some(enumeration) = &constant.enumeration {
            let values = cat
                .enumeration(enumeration)
                .unwrap_or_else(|| panic!("{}: {enumeration}", constant.name));
            assert!(
                values.contains(&constant.name),
                "{} is not in {enumeration}",
                constant.name
            );
        }
    }
    assert!(
        cat.enumeration("RotationType")
            .is_some_and(|v| v.iter().any(|x| x == "RotAxesAngles"))
    );
    assert!(
        cat.enumeration("RecruitmentCriterion")
            .is_some_and(|v| v.len() == 6)
    );
    assert!(cat.constants().count() >= 140);
}

#[test]
fn snapshot_of_a_few_classes() {
    let cat = catalog();
    for class in ["AnySeg", "AnyRevoluteJoint", "AnyBodyStudy"] {
        let text = cat.describe_class(class).expect("class exists");
        insta::assert_snapshot!(class, text);
    }
    assert!(
        cat.describe_class("AnyViaPointMuscle")
            .is_some_and(|t| t.contains("deprecated name"))
    );
}
