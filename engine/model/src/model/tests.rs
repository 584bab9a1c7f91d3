use super::*;
use crate::catalog::catalog;

fn build(source: &str) -> (Model, Tree) {
    let tree = anyscript_syntax::parse::parse(source);
    (Model::build(&tree, source, catalog()), tree)
}

fn find(model: &Model, path: &str) -> ObjectId {
    let mut current = model.root();
    for name in path.split('.').skip(1) {
        current = model
            .child(current, name)
            .unwrap_or_else(|| panic!("no {name} in {}", model.absolute_name(current)));
    }
    current
}

fn resolve_at(model: &Model, object: ObjectId, path: &str) -> Resolution {
    let frame = model
        .object(object)
        .frame
        .unwrap_or_else(|| panic!("{} has no frame", model.absolute_name(object)));
    let (dots, segments) = ast::split_path(path, 0);
    model.resolve(frame, dots, &segments, catalog())
}

#[test]
fn declarations_reopens_and_absolute_names() {
    let (model, _) = build(
        "Main = {
           AnyFolder F1 = { AnyVar v2 = 2.0; };
           F1 = { AnyVar v4 = 4.0; F2 = { AnyVar v5 = 5.0; }; };
           AnyFolder &refF1 = F1;
           refF1 = { AnyVar v7 = 7.0; };
           F1.F2 = { AnyVar v6 = 10; };
           F1 = { AnyFolder F2 = {}; };
         };",
    );
    assert!(model.findings.is_empty(), "{:?}", model.findings);
    let f1 = find(&model, "Main.F1");
    let names: Vec<_> = model
        .object(f1)
        .children
        .iter()
        .map(|&c| &*model.object(c).name)
        .collect();
    let mut names = names;
    names.sort();
    assert_eq!(names, ["F2", "v2", "v4", "v7"]);
    let f2 = find(&model, "Main.F1.F2");
    assert_eq!(model.object(f2).kind, ObjectKind::Declared);
    assert_eq!(
        model.absolute_name(find(&model, "Main.F1.F2.v6")),
        "Main.F1.F2.v6"
    );
}

#[test]
fn dots_climb_the_way_the_text_went() {
    let (model, _) = build(
        "Main = {
           AnyVar v1 = 1;
           AnyFolder F1 = {};
           AnyFolder F3 = { AnyFolder &refF1 = .F1; refF1 = { AnyVar v12 = ..v1; }; };
           AnyFolder Model = { AnyFolder Drivers = {}; };
           AnyFolder HipFlexion = {
             AnyVar Range = 3;
             AnyFolder &Model = .Model;
             Model.Drivers = { AnyFolder LegDriver = { AnyVar D = ...Range; }; };
           };
         };",
    );
    let v12 = find(&model, "Main.F1.v12");
    assert_eq!(model.object(v12).values.len(), 1);
    let site = &model.object(v12).values[0];
    let ExprKind::Path { dots, segments } = &site.expr_unplaced().kind else {
        panic!("not a path")
    };
    assert_eq!(
        model.resolve(site.frame, *dots, segments, catalog()),
        Resolution::Object(find(&model, "Main.v1"))
    );
    let d = find(&model, "Main.Model.Drivers.LegDriver.D");
    let site = &model.object(d).values[0];
    let ExprKind::Path { dots, segments } = &site.expr_unplaced().kind else {
        panic!("not a path")
    };
    assert_eq!(
        model.resolve(site.frame, *dots, segments, catalog()),
        Resolution::Object(find(&model, "Main.HipFlexion.Range"))
    );
}

#[test]
fn plain_names_look_only_in_the_current_object() {
    let (model, _) = build(
        "Main = {
           AnyFolder ArmModel = {
             AnyFixedRefFrame GlobalRef = { AnyRefNode Shoulder = { sRel = {0,0,0}; }; };
             AnyFolder Jnts = {
               AnyRevoluteJoint Shoulder = {
                 Axis = z;
                 AnyRefFrame &GroundNode = ..GlobalRef.Shoulder;
                 AnyRefFrame &Wrong = GlobalRef.Shoulder;
               };
             };
           };
         };",
    );
    let shoulder = find(&model, "Main.ArmModel.Jnts.Shoulder");
    let node = find(&model, "Main.ArmModel.GlobalRef.Shoulder");
    assert_eq!(
        resolve_at(
            &model,
            find(&model, "Main.ArmModel.Jnts.Shoulder.GroundNode"),
            "..GlobalRef.Shoulder"
        ),
        Resolution::Object(node)
    );
    let wrong = resolve_at(
        &model,
        find(&model, "Main.ArmModel.Jnts.Shoulder.Wrong"),
        "GlobalRef.Shoulder",
    );
    // AnyRevoluteJoint's member list is complete: no built-in member can have that name.
    assert_eq!(
        wrong,
        Resolution::NotFound {
            segment: 0,
            within: Some(shoulder)
        }
    );
    // Built-in members and constants resolve without declarations.
    assert!(matches!(
        resolve_at(
            &model,
            find(&model, "Main.ArmModel.Jnts.Shoulder.GroundNode"),
            "..GlobalRef.Shoulder.sRel"
        ),
        Resolution::Object(_) | Resolution::Member { .. }
    ));
    assert_eq!(
        resolve_at(&model, shoulder, "pi"),
        Resolution::Global("pi".into())
    );
}

#[test]
fn forward_declarations_and_reference_chains() {
    let (model, _) = build(
        "Main = {
           Later.Opacity = 0.5;
           AnyFolder &B2 = B1;
           AnyFolder &B1 = Body;
           AnyFolder Body = { AnyFolder Later = { AnyVar x = 1; }; };
           B2.Later = { AnyVar y = 2; };
           AnyDrawSurf Later = {};
         };",
    );
    assert!(
        model.findings.is_empty(),
        "{:?}",
        model
            .findings
            .iter()
            .map(|f| format!("{f:?}"))
            .collect::<Vec<_>>()
    );
    assert!(model.child(find(&model, "Main.Body.Later"), "y").is_some());
    let b2 = find(&model, "Main.B2");
    assert_eq!(model.follow(b2, catalog()), Some(find(&model, "Main.Body")));
    assert_eq!(
        model
            .object(find(&model, "Main.Later.Opacity"))
            .values
            .len(),
        1
    );
}

#[test]
fn duplicates_and_unresolved_targets_are_findings() {
    let (model, _) = build(
        "Main = {
           AnyVar a = 1;
           AnyVar a = 2;
           Missing.x = 3;
           AnyFolder F = {};
           F.Sub.y = 4;
         };",
    );
    let kinds: Vec<_> = model
        .findings
        .iter()
        .map(|finding| match finding {
            Finding::Duplicate { .. } => "duplicate".to_owned(),
            Finding::UnresolvedTarget { name, .. } => format!("unresolved {name}"),
            other => format!("{other:?}"),
        })
        .collect();
    assert_eq!(kinds, ["duplicate", "unresolved Missing", "unresolved Sub"]);
}

#[test]
fn reference_cycles_do_not_hang() {
    let (model, _) =
        build("Main = { AnyFolder &A = .B; AnyFolder &B = .A; A = { AnyVar x = 1; }; };");
    assert_eq!(model.follow(find(&model, "Main.A"), catalog()), None);
    // The cycle is the references' fault, reported on them (by the checks), not on each use.
    assert!(model.findings.is_empty(), "{:?}", model.findings);
}

#[test]
fn every_object_has_the_time_member() {
    let (model, _) = build(
        "Main = {
           AnyFixedRefFrame Ground = {
             AnyRefNode Node = {
               sRel = {0, 0, 0};
               AnyDrawRefFrame Draw = { AnyVar Blink = .t; };
             };
           };
         };",
    );
    let draw = find(&model, "Main.Ground.Node.Draw.Blink");
    assert!(matches!(
        resolve_at(&model, draw, ".t"),
        Resolution::Member { ref name, .. } if name == "t"
    ));
    assert!(matches!(
        resolve_at(&model, draw, ".tt"),
        Resolution::NotFound { .. } | Resolution::Unverified { .. }
    ));
}
