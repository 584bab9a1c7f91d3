//! The real tutorial models through `anyscript_model::analysis` and `anyscript_mech`, when
//! `ANYSCRIPT_CORPUS` points at a folder holding the AnyBody tutorials (as laid out by
//! `shared/tools/corpus`: `<root>/AnyBody+tutorials/...`). Without it the test prints that it
//! was skipped.
//!
//! `demo.arm2d.any` (docs/mechanics.md §6 G-5) is checked against the reference numbers to 0.5 %; the
//! other arm files of the tutorials (S-1 with `AnyKinMotion` and F0 = 600, R-2 with F0 = 600)
//! must give the same forces; the printout lists every number for the record.

use std::path::{Path, PathBuf};

use anyscript_mech::{self as mech, Operation, RunResult, RunStatus};
use anyscript_model::analysis::{AnalysisOptions, analyze};
use anyscript_syntax::source::MemoryFiles;

use crate::common::{self, ARM_MUSCLES};

/// The corpus folder of `ANYSCRIPT_CORPUS`; `None`, saying the test is skipped, without it.
fn corpus_root() -> Option<PathBuf> {
    let root = std::env::var_os("ANYSCRIPT_CORPUS");
    if root.is_none() {
        println!("ANYSCRIPT_CORPUS is not set: mechanics corpus test skipped");
    }
    root.map(PathBuf::from)
}

fn find(root: &Path, tail: &str) -> Option<PathBuf> {
    let mut stack = vec![root.to_path_buf()];
    while let Some(dir) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for entry in entries.flatten() {
            let path = entry.path();
            if path.is_dir() {
                stack.push(path);
            } else if path.to_string_lossy().replace('\\', "/").ends_with(tail) {
                return Some(path);
            }
        }
    }
    None
}

/// Reads every `.any` file of the main file's folder into memory (the engine does no IO)
/// and analyses the model.
fn analyse_file(main: &Path) -> anyscript_model::analysis::Analysis {
    let mut files = MemoryFiles::new();
    let dir = main.parent().expect("a folder");
    for entry in std::fs::read_dir(dir).expect("readable").flatten() {
        let path = entry.path();
        if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("any"))
        {
            let bytes = std::fs::read(&path).expect("readable");
            files.insert(
                &path.to_string_lossy(),
                &anyscript_syntax::text::decode(&bytes),
            );
        } else if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("c3d") || e.eq_ignore_ascii_case("stl"))
        {
            let bytes = std::fs::read(&path).expect("readable");
            files.insert_bytes(&path.to_string_lossy(), &bytes);
        }
    }
    let analysis = analyze(&files, &main.to_string_lossy(), &AnalysisOptions::default());
    for diagnostic in &analysis.diagnostics {
        println!(
            "  {} {}: {}",
            diagnostic.severity.as_str(),
            diagnostic.code,
            diagnostic.message
        );
    }
    analysis
}

fn run_file(main: &Path, study: &str, operation: Operation) -> RunResult {
    run_analysis(&analyse_file(main), study, operation)
}

fn run_analysis(
    analysis: &anyscript_model::analysis::Analysis,
    study: &str,
    operation: Operation,
) -> RunResult {
    let result = common::run_analysis(analysis, study, operation);
    for message in &result.messages {
        println!("  {}", message.rendered());
    }
    result
}

/// Prints and returns `BicepsLong.Fm`, `MaxMuscleActivity` at the first and last steps and
/// the full muscle table at the steps nearest to t = 0, 0.5, 1.
fn report(result: &RunResult) -> (Vec<f64>, Vec<f64>) {
    let times = result.numbers("t").expect("t");
    // The steps nearest to those times (the default 100 steps have none at 0.5).
    let steps = [0.0, 0.5, 1.0].map(|t| step_at(result, t));
    println!(
        "  steps {} in {:.1} ms; columns at t = {:.4} {:.4} {:.4}",
        result.steps, result.elapsed_ms, times[steps[0]], times[steps[1]], times[steps[2]]
    );
    for muscle in ARM_MUSCLES {
        let fm = result
            .numbers(&format!("Main.ArmModel.Muscles.{muscle}.Fm"))
            .expect("Fm");
        println!(
            "  {muscle:16} Fm {:8.2} {:8.2} {:8.2}",
            fm[steps[0]], fm[steps[1]], fm[steps[2]]
        );
    }
    let max = result
        .numbers("Main.ArmStudy.MaxMuscleActivity")
        .expect("max");
    println!(
        "  MaxMuscleActivity {:.4} {:.4} {:.4}",
        max[steps[0]], max[steps[1]], max[steps[2]]
    );
    let biceps = result
        .numbers("Main.ArmModel.Muscles.BicepsLong.Fm")
        .expect("Fm");
    (
        steps.iter().map(|&s| biceps[s]).collect(),
        steps.iter().map(|&s| max[s]).collect(),
    )
}

/// Within 0.5 % of the reference.
fn near(actual: f64, reference: f64, what: &str) {
    common::near(actual, reference, 0.0, what);
}

#[test]
fn tutorial_arm_models_reproduce_the_reference() {
    let Some(root) = corpus_root() else {
        return;
    };
    let demo = find(
        &root,
        "A_Getting_started_anyscript/Downloads/demo.arm2d.any",
    )
    .expect("demo.arm2d.any in the corpus");
    println!("{}", demo.display());
    let result = run_file(&demo, "Main.ArmStudy", Operation::InverseDynamics);
    assert_eq!(result.status, RunStatus::Ok);
    let info = result.model_information.as_ref().expect("information");
    assert_eq!(
        (info.dof, info.constraints.total, info.reactions.active),
        (12, 12, 10)
    );
    let (biceps, max) = report(&result);
    near(biceps[0], 338.2, "BicepsLong.Fm t=0");
    near(biceps[2], 295.7, "BicepsLong.Fm t=1");
    near(max[0], 0.845, "MaxMuscleActivity t=0");
    near(max[2], 0.739, "MaxMuscleActivity t=1");
    let palm = &result.series["Main.ArmModel.Segs.ForeArm.PalmNode.r"];
    let last = palm.len() - 1;
    println!("  PalmNode.r t=0 {} t=1 {}", palm[0], palm[last]);
    near(palm[0][0].as_f64().expect("x"), 0.3934, "PalmNode x");
    near(palm[last][1].as_f64().expect("y"), 0.0501, "PalmNode y");

    // The same arm elsewhere in the tutorials, with F0 = 600: the same forces.
    for tail in [
        "A_study_of_studies/Downloads/arm2d/arm2d/arm2d.any",
        "MuscleRecruitment/Downloads/arm2d.any",
    ] {
        let Some(path) = find(&root, tail) else {
            println!("{tail}: not in the corpus");
            continue;
        };
        println!("{}", path.display());
        let result = run_file(&path, "Main.ArmStudy", Operation::InverseDynamics);
        assert_eq!(result.status, RunStatus::Ok, "{tail}");
        let (biceps, _) = report(&result);
        near(biceps[0], 338.2, tail);
        near(biceps[2], 295.7, tail);
    }
}

/// The tutorials' own texts and numbers for the small models (docs/mechanics.md §3.4 and §6):
/// messages line by line (file and line included), muscle forces to 0.5 %, the 3-D slider
/// crank's accelerations to the chart's resolution.
#[test]
fn tutorial_models_give_the_lessons_messages_and_numbers() {
    let Some(root) = corpus_root() else {
        return;
    };
    let cases: [(&str, &str, &[&str]); 3] = [
        (
            "Muscle_modeling/Downloads/MuscleDemo.Ini.any",
            "Main.MyStudy",
            &[
                "NOTICE(OBJ1): MuscleDemo.Ini.any(43): MyStudy.InverseDynamics: No muscles or other recruited actuators in the model.",
                "ERROR(OBJ1): MuscleDemo.Ini.any(43): MyStudy.InverseDynamics: No solution found: There are fewer unknown forces (muscles and reactions) than dynamic equations.",
            ],
        ),
        (
            "Posture_and_movement/Downloads/Kick1.any",
            "Main.MyStudy",
            &[
                "WARNING(OBJ.MCH.MUS1): Kick1.any(74): MyStudy: The muscles in the model are not loaded due to kinetically over-constrained mechanical system.",
                "NOTICE(OBJ1): Kick1.any(74): MyStudy.InverseDynamics: No muscles or other recruited actuators in the model.",
            ],
        ),
        (
            // The generic muscles of lesson 6 with their default Type (NonPositive); the
            // lesson's file is MuscleDemo.6.any, whose study is on the same line 125.
            "Muscle_modeling/Snippets/lesson6/snip.Muscles.main-3.any",
            "Main.ArmStudy",
            &[
                // The notice names the segment nothing can hold up (docs/mechanics.md §5). Its
                // figures are the least change of the loads in the reduced problem's row
                // scaling, which depends on the basis the reactions' elimination gives: the
                // sparse LU's basis moved the force from 9.587 to 9.597 N (the moment and the
                // error are the same). The notice is ours, not AnyBody's.
                "NOTICE: snip.Muscles.main-3.any(125): ArmStudy.InverseDynamics: No muscle, actuator or reaction can balance the loads on Main.ArmModel.Segs.LowerArm (force 9.597e0 N, moment 4.802e1 Nm): a degree of freedom without an actuator in the direction the loads need.",
                "ERROR(OBJ.MCH.MUS4): snip.Muscles.main-3.any(125): ArmStudy.InverseDynamics: Muscle recruitment solver: infeasible problem with upper bounds",
            ],
        ),
    ];
    for (tail, study, expected) in cases {
        let Some(path) = find(&root, tail) else {
            println!("{tail}: not in the corpus");
            continue;
        };
        println!("{}", path.display());
        let result = run_file(&path, study, Operation::InverseDynamics);
        assert_eq!(common::rendered(&result), expected, "{tail}");
    }

    // One muscle holding a 1 kg arm (M-2), and the first recruitment lesson's arm (R-1).
    let forces = [
        (
            "Muscle_modeling/Downloads/MuscleDemo.1.any",
            "Main.MyStudy",
            "Main.MyModel.Muscle1.Fm",
            49.025,
            49.930,
        ),
        (
            "MuscleRecruitment/Downloads/Recruitment.any",
            "Main.MyStudy",
            "Main.MyModel.M1.Fm",
            44.96,
            31.13,
        ),
    ];
    for (tail, study, name, first, last) in forces {
        let Some(path) = find(&root, tail) else {
            println!("{tail}: not in the corpus");
            continue;
        };
        println!("{}", path.display());
        let result = run_file(&path, study, Operation::InverseDynamics);
        assert_eq!(result.status, RunStatus::Ok, "{tail}");
        let fm = result.numbers(name).expect("Fm");
        println!("  {name} {:.3} -> {:.3}", fm[0], fm[fm.len() - 1]);
        near(fm[0], first, name);
        near(fm[fm.len() - 1], last, name);
    }

    // The motion-capture pendulum (C-1): a driver function (AnyFunPolynomial {0, 5, -0.4}).
    if let Some(path) = find(&root, "Motion_Capture_Movement/Downloads/pendulum.any") {
        println!("{}", path.display());
        let result = run_file(&path, "Main.MyStudy", Operation::Kinematics);
        assert_eq!(result.status, RunStatus::Ok);
        let angle = &result.series["Main.MyModel.Joint.Pos"];
        let last = angle.len() - 1;
        let actual = angle[last][0].as_f64().expect("angle");
        println!("  Joint.Pos at t = 1: {actual} (5 - 0.4 = 4.6 rad)");
        assert!((actual - 4.6).abs() < 1e-9);
    }

    // The 3-D slider crank (S-2): revolute, universal, spherical and a prismatic joint in a
    // skewed fixed frame; the slider's acceleration spans x [-24.1, 16.0], y [-96.6, 64.2].
    if let Some(path) = find(&root, "A_study_of_studies/Downloads/Demo.SliderCrank3D.any") {
        println!("{}", path.display());
        let result = run_file(&path, "Main.MechStudy", Operation::Kinematics);
        assert_eq!(result.status, RunStatus::Ok);
        let info = result.model_information.as_ref().expect("information");
        assert_eq!(
            (info.dof, info.constraints.joints, info.constraints.drivers),
            (18, 17, 1)
        );
        let acc = &result.series["Main.SliderCrank.Segs.Slider.rDDot"];
        let range = |k: usize| {
            let values = acc.iter().map(|v| v[k].as_f64().expect("number"));
            values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
                (lo.min(x), hi.max(x))
            })
        };
        let (x, y, z) = (range(0), range(1), range(2));
        println!("  Slider.rDDot x {x:?} y {y:?} z {z:?}");
        for (actual, reference) in [(x.0, -24.1), (x.1, 16.0), (y.0, -96.6), (y.1, 64.2)] {
            assert!((actual - reference).abs() < 0.06, "{actual} vs {reference}");
        }
        assert!(z.0.abs() < 1e-9 && z.1.abs() < 1e-9);
    }
}

/// Runs `text` as if it were the file at `path` (the tutorial file with a lesson's edit made in
/// memory; nothing of it is stored).
fn run_text(path: &Path, text: &str, study: &str, operation: Operation) -> RunResult {
    let mut files = MemoryFiles::new();
    files.insert(&path.to_string_lossy(), text);
    let analysis = analyze(&files, &path.to_string_lossy(), &AnalysisOptions::default());
    assert_eq!(analysis.error_count(), 0, "{:#?}", analysis.diagnostics);
    let result = common::run_analysis(&analysis, study, operation);
    for message in &result.messages {
        println!("  {}", message.rendered());
    }
    result
}

/// The step of `result` nearest to time `t`.
fn step_at(result: &RunResult, t: f64) -> usize {
    let times = result.numbers("t").expect("t");
    (0..times.len())
        .min_by(|&a, &b| (times[a] - t).abs().total_cmp(&(times[b] - t).abs()))
        .unwrap_or(0)
}

/// The recruitment and muscle lessons (docs/mechanics.md §6 R-1, M-1, M-2, M-6, P-1) on the real files,
/// with the lessons' own edits applied in memory where a lesson changes the file.
#[test]
fn recruitment_and_muscle_lessons_reproduce_the_reference() {
    let Some(root) = corpus_root() else {
        return;
    };
    let read =
        |path: &Path| anyscript_syntax::text::decode(&std::fs::read(path).expect("readable"));

    // R-1: lesson 1 adds a second, weaker muscle M2 (origin 0.03 m above the hinge, F0 50);
    // the default criterion shares the load, lesson 2's MR_Linear leaves M2 idle.
    if let Some(path) = find(&root, "MuscleRecruitment/Downloads/Recruitment.any") {
        println!("{}", path.display());
        let text = read(&path);
        let node = "      AnyRefNode M1 = {";
        let muscle = "    AnyMuscleViaPoint M1 = {";
        let two = text
            .replacen(
                node,
                &format!("      AnyRefNode M2 = {{ sRel = {{0, 0.03, 0}}; }};\n{node}"),
                1,
            )
            .replacen(
                muscle,
                &format!(
                    "    AnyMuscleViaPoint M2 = {{ AnyMuscleModel Model = {{ F0 = 50; }}; AnyRefFrame &Ori = .GlobalRef.M2; AnyRefFrame &Ins = .Seg.M; }};\n{muscle}"
                ),
                1,
            );
        assert!(
            two.contains("AnyMuscleViaPoint M2"),
            "the lesson's edit applies"
        );
        let result = run_text(&path, &two, "Main.MyStudy", Operation::InverseDynamics);
        assert_eq!(result.status, RunStatus::Ok);
        let m1 = result.numbers("Main.MyModel.M1.Fm").expect("M1");
        let m2 = result.numbers("Main.MyModel.M2.Fm").expect("M2");
        for (t, first, second) in [(0.0, 38.14, 10.74), (0.5, 32.60, 8.90), (1.0, 27.26, 7.11)] {
            let step = step_at(&result, t);
            println!("  t = {t}: M1.Fm {:.3} M2.Fm {:.3}", m1[step], m2[step]);
            near(m1[step], first, "M1.Fm, two muscles");
            near(m2[step], second, "M2.Fm, two muscles");
        }
        let linear = two.replacen(
            "    nStep = 1000;",
            "    nStep = 1000;\n    InverseDynamics.Criterion = { Type = MR_Linear; };",
            1,
        );
        let result = run_text(&path, &linear, "Main.MyStudy", Operation::InverseDynamics);
        assert_eq!(result.status, RunStatus::Ok);
        let m1 = result.numbers("Main.MyModel.M1.Fm").expect("M1");
        let m2 = result.numbers("Main.MyModel.M2.Fm").expect("M2");
        for (t, first) in [(0.0, 44.96), (0.5, 37.90), (1.0, 31.13)] {
            let step = step_at(&result, t);
            println!(
                "  MR_Linear t = {t}: M1.Fm {:.3} M2.Fm {:.3}",
                m1[step], m2[step]
            );
            near(m1[step], first, "M1.Fm, MR_Linear");
            assert!(m2[step].abs() < 1e-6, "M2.Fm {}", m2[step]);
        }
    }

    // M-2: the muscle's length.
    if let Some(path) = find(&root, "Muscle_modeling/Downloads/MuscleDemo.1.any") {
        let result = run_file(&path, "Main.MyStudy", Operation::InverseDynamics);
        let lmt = result.numbers("Main.MyModel.Muscle1.Lmt").expect("Lmt");
        println!("  Muscle1.Lmt {:.4} -> {:.4}", lmt[0], lmt[lmt.len() - 1]);
        near(lmt[0], 0.5174, "Muscle1.Lmt t=0");
        near(lmt[lmt.len() - 1], 0.4502, "Muscle1.Lmt t=1");
    }

    // M-6: the arm without actuators, then with generic joint muscles acting the right way.
    if let Some(path) = find(&root, "Muscle_modeling/Downloads/MuscleDemo.6.any") {
        println!("{}", path.display());
        let result = run_file(&path, "Main.ArmStudy", Operation::InverseDynamics);
        let messages: Vec<&str> = result.messages.iter().map(|m| m.rendered()).collect();
        assert_eq!(
            messages,
            [
                "NOTICE(OBJ1): MuscleDemo.6.any(103): ArmStudy.InverseDynamics: No muscles or other recruited actuators in the model.",
                "ERROR(OBJ1): MuscleDemo.6.any(103): ArmStudy.InverseDynamics: No solution found: There are fewer unknown forces (muscles and reactions) than dynamic equations.",
            ]
        );
    }
    if let Some(path) = find(
        &root,
        "Muscle_modeling/Snippets/lesson6/snip.Muscles.main-3.any",
    ) {
        println!("{} with Type = NonNegative", path.display());
        let text = read(&path).replace("//Type = NonPositive;", "Type = NonNegative;");
        let result = run_text(&path, &text, "Main.ArmStudy", Operation::InverseDynamics);
        assert_eq!(result.status, RunStatus::Ok);
        let shoulder = result
            .numbers("Main.ArmModel.ShoulderTorque.Fm")
            .expect("shoulder");
        let elbow = result
            .numbers("Main.ArmModel.ElbowTorque.Fm")
            .expect("elbow");
        for (t, s, e) in [
            (0.0, 43.07, 49.93),
            (0.5, 51.34, 47.86),
            (1.0, 45.37, 31.68),
        ] {
            let step = step_at(&result, t);
            println!(
                "  t = {t}: ShoulderTorque.Fm {:.2} ElbowTorque.Fm {:.2}",
                shoulder[step], elbow[step]
            );
            // The default 100 steps have no point at 0.5: the nearest is 0.4949.
            let tolerance = if t == 0.5 { 0.01 } else { 0.005 };
            assert!(
                (shoulder[step] - s).abs() <= tolerance * s,
                "shoulder {}",
                shoulder[step]
            );
            assert!(
                (elbow[step] - e).abs() <= tolerance * e,
                "elbow {}",
                elbow[step]
            );
        }
    }
    if let Some(path) = find(&root, "Muscle_modeling/Downloads/MuscleDemo.6.final.any") {
        println!("{}", path.display());
        let result = run_file(&path, "Main.ArmStudy", Operation::InverseDynamics);
        assert_eq!(result.status, RunStatus::Ok);
        let info = result.model_information.as_ref().expect("information");
        assert_eq!(
            (info.dof, info.constraints.joints, info.constraints.drivers),
            (12, 10, 2)
        );
    }

    // P-1: the kick's counts.
    if let Some(path) = find(&root, "Posture_and_movement/Downloads/Kick1.any") {
        let result = run_file(&path, "Main.MyStudy", Operation::InverseDynamics);
        assert_eq!(result.status, RunStatus::Ok);
        let info = result.model_information.as_ref().expect("information");
        assert_eq!(
            (
                info.dof,
                info.constraints.joints,
                info.constraints.drivers,
                info.reactions.active
            ),
            (12, 10, 2, 12)
        );
    }
}

/// The ligament lesson (docs/mechanics.md §6 M-7, M-8) on the real files: the messages, the force at
/// the end of the motion, the calibrated slack length and the force after the calibration.
#[test]
fn ligament_lesson_reproduces_the_reference() {
    let Some(root) = corpus_root() else {
        return;
    };
    if let Some(path) = find(&root, "Muscle_modeling/Downloads/Demo.Ligament.any") {
        println!("{}", path.display());
        let result = run_file(&path, "Main.LigStudy", Operation::InverseDynamics);
        assert_eq!(result.status, RunStatus::Ok);
        let messages: Vec<&str> = result.messages.iter().map(|m| m.rendered()).collect();
        assert_eq!(
            messages,
            [
                "WARNING(OBJ.MCH.MUS1): Demo.Ligament.any(53): LigStudy: The muscles in the model are not loaded due to kinetically over-constrained mechanical system.",
                "NOTICE(OBJ1): Demo.Ligament.any(53): LigStudy.InverseDynamics: No muscles or other recruited actuators in the model.",
            ]
        );
        let fin = result.numbers("Main.LigModel.Lig.Fin").expect("Fin");
        let pos = result.numbers("Main.LigModel.Lig.Pos").expect("Pos");
        let last = fin.len() - 1;
        println!(
            "  Lig.Pos {:.4} -> {:.4}, Lig.Fin {:.1} -> {:.1}",
            pos[0], pos[last], fin[0], fin[last]
        );
        assert_eq!(fin[0], 0.0);
        near(pos[last], 1.8251, "Lig.Pos t=1");
        near(fin[last], -2019.8, "Lig.Fin t=1");
    }
    if let Some(path) = find(&root, "Muscle_modeling/Downloads/Demo.Ligament.final.any") {
        println!("{}", path.display());
        let calibrated = run_file(&path, "Main.LigCali", Operation::LigamentLengthAdjustment);
        assert_eq!(calibrated.status, RunStatus::Ok);
        let l0 = calibrated.calibration["Main.LigModel.LigModel.L0"];
        println!("  L0 1.300000 -> {l0:.6}");
        assert!((l0 - 1.573132).abs() < 5e-7, "{l0}");
        let mut files = MemoryFiles::new();
        let text = anyscript_syntax::text::decode(&std::fs::read(&path).expect("readable"));
        files.insert(&path.to_string_lossy(), &text);
        let analysis = analyze(&files, &path.to_string_lossy(), &AnalysisOptions::default());
        let after = common::run_calibrated(
            &analysis,
            "Main.LigStudy",
            Operation::InverseDynamics,
            &calibrated.calibration,
        );
        assert_eq!(after.status, RunStatus::Ok);
        let pos = after.numbers("Main.LigModel.Lig.Pos").expect("Pos");
        let fin = after.numbers("Main.LigModel.Lig.Fin").expect("Fin");
        let at = common::interpolated(&pos, &fin, 1.775);
        println!(
            "  after calibration: Lig.Fin at Pos 1.775 = {at:.1} (reference about -580, D -588)"
        );
        assert!((at + 588.0).abs() < 0.005 * 588.0, "{at}");
    }
}

/// The slider cranks (docs/mechanics.md §6 S-2, E-1): 18 DOF, 17 joint and 1 driver constraints, 18
/// reactions; the inverse dynamics of the AnyMechStudy solve for the reactions alone.
#[test]
fn slider_cranks_are_determinate_and_solve_their_reactions() {
    let Some(root) = corpus_root() else {
        return;
    };
    for tail in [
        "A_study_of_studies/Downloads/Demo.SliderCrank3D.any",
        "The_mechanical_elements/Downloads/Demo.SliderCrank2D.any",
    ] {
        let Some(path) = find(&root, tail) else {
            println!("{tail}: not in the corpus");
            continue;
        };
        println!("{}", path.display());
        let result = run_file(&path, "Main.MechStudy", Operation::InverseDynamics);
        assert_eq!(result.status, RunStatus::Ok, "{tail}");
        assert!(result.messages.is_empty(), "{tail}");
        let info = result.model_information.as_ref().expect("information");
        assert_eq!(
            (
                info.dof,
                info.constraints.joints,
                info.constraints.drivers,
                info.constraints.total,
                info.reactions.active
            ),
            (18, 17, 1, 18, 18),
            "{tail}"
        );
        let torque = &result.series["Main.SliderCrank.Actuator.Reaction.Fout"];
        println!(
            "  {} steps in {:.1} ms; Actuator torque at t = 0: {}",
            result.steps, result.elapsed_ms, torque[0][0]
        );
    }
}

/// The drivers lesson (docs/mechanics.md §6 E-2): the B-spline driver the study uses, then each of the
/// other drivers of the file in its place (the lesson's commented lines, swapped in memory).
#[test]
// The file writes 3.14 and 6.28, not π and 2π; the formulas use them as written.
#[allow(clippy::approx_constant)]
fn drivers_lesson_runs_every_driver() {
    let Some(root) = corpus_root() else {
        return;
    };
    let Some(path) = find(&root, "The_mechanical_elements/Downloads/Demo.Drivers.any") else {
        println!("Demo.Drivers.any: not in the corpus");
        return;
    };
    println!("{}", path.display());
    let result = run_file(&path, "Main.ArmModelStudy", Operation::Kinematics);
    assert_eq!(result.status, RunStatus::Ok);
    let info = result.model_information.as_ref().expect("information");
    assert_eq!(
        (info.dof, info.constraints.joints, info.constraints.drivers),
        (6, 5, 1)
    );
    let angle = &result.series["Main.ModelDef.Jnts.Shoulder.Pos"];
    println!(
        "  InterPolDriver: Shoulder.Pos at t = 1: {}",
        angle[angle.len() - 1][0]
    );
    let result = run_file(&path, "Main.ArmModelStudy", Operation::InverseDynamics);
    let messages: Vec<&str> = result.messages.iter().map(|m| m.rendered()).collect();
    assert_eq!(messages.len(), 2, "{messages:#?}");
    assert!(
        messages[0].starts_with("NOTICE(OBJ1): Demo.Drivers.any("),
        "{}",
        messages[0]
    );
    assert!(messages[0].ends_with(
        "ArmModelStudy.InverseDynamics: No muscles or other recruited actuators in the model."
    ));
    assert!(
        messages[1].starts_with("ERROR(OBJ1): Demo.Drivers.any("),
        "{}",
        messages[1]
    );
    assert!(messages[1].ends_with(
        "There are fewer unknown forces (muscles and reactions) than dynamic equations."
    ));

    let text = anyscript_syntax::text::decode(&std::fs::read(&path).expect("readable"));
    let used = "  AnyKinEqInterPolDriver& Driver = .Drivers.InterPolDriver;";
    assert!(text.contains(used), "the study line");
    for (class, name, at_one) in [
        ("AnyKinEqSimpleDriver", "SimpleDriver", 13.0),
        ("AnyKinEqPolynomialDriver", "PolyDriver", -6.0),
        (
            "AnyKinEqFourierDriver",
            "CosSinDriver",
            3.14 * (std::f64::consts::TAU).sin(),
        ),
        (
            "AnyKinEqFourierDriver",
            "CosDriver",
            6.28 * (std::f64::consts::TAU - 1.57).cos(),
        ),
        (
            "AnyKinEqFourierDriver",
            "SinDriver",
            -3.14 * (std::f64::consts::TAU).sin(),
        ),
    ] {
        let swapped = text.replace(used, &format!("  {class}& Driver = .Drivers.{name};"));
        let result = run_text(&path, &swapped, "Main.ArmModelStudy", Operation::Kinematics);
        assert_eq!(result.status, RunStatus::Ok, "{name}");
        let angle = &result.series["Main.ModelDef.Jnts.Shoulder.Pos"];
        let last = angle[angle.len() - 1][0].as_f64().expect("number");
        println!("  {name}: Shoulder.Pos at t = 1: {last:.6} (formula {at_one:.6})");
        assert!((last - at_one).abs() < 1e-9, "{name}");
    }
}

/// Shortest-path muscles over cylinders (docs/mechanics.md §6 M-4, M-5, F-1): the lesson-4 arm runs; with
/// its first muscle's origin moved inside the cylinder (the lesson's mistake, made in memory)
/// AnyBody's penetration warning; the knee of the force-dependent-kinematics lesson has 12
/// DOF, 10 + 2 constraints and 11 reactions, and its quadriceps runs over the condyle (its
/// length changes by the condyle's radius times the knee's rate).
#[test]
fn wrapping_lessons_run() {
    let Some(root) = corpus_root() else {
        return;
    };
    if let Some(path) = find(&root, "Muscle_modeling/Downloads/MuscleDemo.5.any") {
        println!("{}", path.display());
        let result = run_file(&path, "Main.MyStudy", Operation::InverseDynamics);
        assert_eq!(result.status, RunStatus::Ok);
        assert!(result.messages.is_empty());
        let text = anyscript_syntax::text::decode(&std::fs::read(&path).expect("readable"));
        let inside = text.replacen("sRel = {0.0, 0.15, 0};", "sRel = {0.0, 0.1, 0};", 1);
        let result = run_text(&path, &inside, "Main.MyStudy", Operation::Kinematics);
        let first = result
            .messages
            .first()
            .map(|m| m.rendered().to_owned())
            .unwrap_or_default();
        assert!(
            first.starts_with("WARNING(OBJ.MCH.KIN7): MuscleDemo.5.any(")
                && first.ends_with("Muscle1.SPLine: Penetration of surface: WrapSurf: Via-point 'M1Origin' on 'SPLine' is located below the wrapping surface'WrapSurf"),
            "{first}"
        );
    }
    // M-5: the two-element muscle over the cylinder with the lesson's values (Lt0 0.5,
    // V0 −8, no load; edits in memory): the chart's Lmt 0.835 → 0.665, Lm 0.333 → 0.160,
    // LmDot −0.245 → −0.045 (read off the chart), and the strength of the reference's
    // formula (about 450 N at t = 0; the chart's 355 is version-dependent, docs/mechanics.md §4.2).
    if let Some(path) = find(&root, "Muscle_modeling/Downloads/MuscleDemo.5-2.any") {
        println!("{}", path.display());
        let text = anyscript_syntax::text::decode(&std::fs::read(&path).expect("readable"))
            .replace("Lt0 = 0.3;", "Lt0 = 0.5;")
            .replace("V0 = -0.3;", "V0 = -8;")
            .replace("F = {-100, -100, 0};", "F = {0, 0, 0};");
        let result = run_text(&path, &text, "Main.MyStudy", Operation::InverseDynamics);
        assert_eq!(result.status, RunStatus::Ok);
        let get = |member: &str| -> (f64, f64) {
            let values = result
                .numbers(&format!("Main.MyModel.Muscle1.{member}"))
                .expect("series");
            (values[0], values[values.len() - 1])
        };
        for (member, start, end) in [
            ("Lmt", 0.835, 0.665),
            ("Lm", 0.333, 0.160),
            ("LmDot", -0.245, -0.045),
        ] {
            let (first, last) = get(member);
            println!("  Muscle1.{member} {first:.4} -> {last:.4} (chart {start} -> {end})");
            // 1 %, and half the chart's last printed digit.
            let within = |x: f64, chart: f64| (x - chart).abs() <= 0.01 * chart.abs() + 5e-4;
            assert!(within(first, start), "{member} {first}");
            assert!(within(last, end), "{member} {last}");
        }
        let (strength, _) = get("Strength");
        println!("  Muscle1.Strength at t = 0: {strength:.1} N");
        assert!((strength - 450.0).abs() < 10.0, "{strength}");
        // The second muscle, over the cylinder on the side its InitWrapPosVectors give:
        // "Lmt rises 0.7 → 1.0 m" (T), 0.71 → 1.02 on the chart.
        let lmt = result.numbers("Main.MyModel.Muscle2.Lmt").expect("Lmt");
        let (first, last) = (lmt[0], lmt[lmt.len() - 1]);
        println!("  Muscle2.Lmt {first:.4} -> {last:.4} (chart 0.71 -> 1.02)");
        assert!((first - 0.71).abs() < 0.005 && (last - 1.02).abs() < 0.005);
    }
    if let Some(path) = find(
        &root,
        "ForceDependentKinematics/Downloads/DemoSimpleKnee.any",
    ) {
        println!("{}", path.display());
        let result = run_file(&path, "Main.Study", Operation::InverseDynamics);
        assert_eq!(result.status, RunStatus::Ok);
        let info = result.model_information.as_ref().expect("information");
        assert_eq!(
            (
                info.dof,
                info.constraints.joints,
                info.constraints.drivers,
                info.reactions.active
            ),
            (12, 10, 2, 11)
        );
        let rate = result
            .numbers("Main.MyModel.Quadriceps.LmtDot")
            .expect("LmtDot");
        let fm = result.numbers("Main.MyModel.Quadriceps.Fm").expect("Fm");
        println!("  Quadriceps.Fm {:.1} -> {:.1} N", fm[0], fm[fm.len() - 1]);
        let expected = -0.06 * std::f64::consts::PI / 30.0;
        assert!(rate.iter().all(|r| (r - expected).abs() < 1e-9), "{rate:?}");
    }
}

/// The 2-D bike of the recruitment lessons (docs/mechanics.md §6 R-4): 10 segments, 16 via-point
/// muscles, Fourier pedal drivers, AnyKinEq saddle constraints. Its counts, and the lessons'
/// stated maxima with their edits made in memory: MR_Quadratic without bounds at 250 W about
/// 0.47 (lesson 3); MR_MinMaxStrict at 650 W 88.2 % with SaddleHeight 0.63 and 83.5 % with
/// 0.65 (lesson 5); MR_Polynomial at 550 W below the bounds, at 650 W on them (lesson 4); the
/// overload warning MUS3 at 800 W (lesson 3).
#[test]
fn bike_lessons_reproduce_the_stated_maxima() {
    let Some(root) = corpus_root() else {
        return;
    };
    let Some(main) = find(&root, "MuscleRecruitment/material/Bike2D/Bike2D.main.any") else {
        println!("Bike2D.main.any: not in the corpus");
        return;
    };
    println!("{}", main.display());
    let dir = main.parent().expect("folder");
    let mut texts = Vec::new();
    for entry in std::fs::read_dir(dir).expect("readable").flatten() {
        let path = entry.path();
        if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("any"))
        {
            let text = anyscript_syntax::text::decode(&std::fs::read(&path).expect("readable"));
            texts.push((path, text));
        }
    }
    let run = |criterion: &str, power: &str, saddle: &str| -> (RunResult, f64) {
        let mut files = MemoryFiles::new();
        for (path, text) in &texts {
            let text = if *path == main {
                let edited = text
                    .replacen("Type = MR_MinMaxStrict;", criterion, 1)
                    .replacen(
                        "AnyVar MechOutput = 250;",
                        &format!("AnyVar MechOutput = {power};"),
                        1,
                    )
                    .replacen(
                        "AnyVar SaddleHeight = 0.63;",
                        &format!("AnyVar SaddleHeight = {saddle};"),
                        1,
                    );
                assert!(
                    edited.contains(criterion) && edited.contains(power),
                    "edits apply"
                );
                edited
            } else {
                text.clone()
            };
            files.insert(&path.to_string_lossy(), &text);
        }
        let analysis = analyze(&files, &main.to_string_lossy(), &AnalysisOptions::default());
        let result =
            common::run_analysis(&analysis, "Main.Bike2D.Study", Operation::InverseDynamics);
        assert_eq!(result.status, RunStatus::Ok, "{:#?}", result.messages);
        let max = result
            .numbers("Main.Bike2D.Study.MaxMuscleActivity")
            .expect("MaxMuscleActivity")
            .into_iter()
            .fold(0.0, f64::max);
        println!(
            "  {criterion} {power} W saddle {saddle}: max activity {max:.4} ({:.0} ms)",
            result.elapsed_ms
        );
        (result, max)
    };
    let (result, max) = run("Type = MR_Quadratic; UpperBoundOnOff = Off;", "250", "0.63");
    let info = result.model_information.as_ref().expect("information");
    assert_eq!(
        (
            info.dof,
            info.constraints.joints,
            info.constraints.drivers,
            info.constraints.other,
            info.reactions.active
        ),
        (60, 45, 8, 7, 57)
    );
    assert!((max - 0.47).abs() < 0.005, "{max}");
    let (_, max) = run("Type = MR_MinMaxStrict;", "650", "0.63");
    assert!((max - 0.882).abs() < 0.0005 * 2.0, "{max}");
    let (_, max) = run("Type = MR_MinMaxStrict;", "650", "0.65");
    assert!((max - 0.835).abs() < 0.001, "{max}");
    let (_, max) = run("Type = MR_Polynomial;", "550", "0.63");
    assert!(max < 1.0, "{max}");
    let (_, max) = run("Type = MR_Polynomial;", "650", "0.63");
    assert!((max - 1.0).abs() < 1e-6, "{max}");
    // Lesson 3: at 800 W the bounded quadratic criterion is overloaded (MUS3).
    let (result, _) = run("Type = MR_Quadratic;", "800", "0.63");
    let overloaded = result
        .messages
        .iter()
        .filter(|m| m.rendered().starts_with("WARNING(OBJ.MCH.MUS3): Bike2D.main.any(77): Study.InverseDynamics: Overloaded muscle configuration."))
        .count();
    println!("  800 W: {overloaded} overloaded steps");
    assert!(overloaded > 0);
}

/// The kick with muscles (docs/mechanics.md §6 P-2, `Kick6.main.any`): four generic joint muscles,
/// B-spline interpolation drivers of order 4 whose repeated first value starts the leg at
/// rest, MR_MinMaxStrict. The lesson's objective, KickVel = −max(BallVel) with
/// BallVel = 1.5·m·ẋ/(0.2 + m) of the shank, is "about −9" before optimisation.
#[test]
fn kick_with_muscles_reaches_the_lessons_ball_speed() {
    let Some(root) = corpus_root() else {
        return;
    };
    let Some(path) = find(&root, "Posture_and_movement/Snippets/Intro/Kick6.main.any") else {
        println!("Kick6.main.any: not in the corpus");
        return;
    };
    println!("{}", path.display());
    let result = run_file(&path, "Main.MyStudy", Operation::InverseDynamics);
    assert_eq!(result.status, RunStatus::Ok);
    let speed: Vec<f64> = result.series["Main.MyModel.Shank.rDot"]
        .iter()
        .map(|v| v[0].as_f64().expect("number"))
        .collect();
    let mass = 3.5;
    let ball: Vec<f64> = speed
        .iter()
        .map(|v| 1.5 * mass * v / (0.2 + mass))
        .collect();
    let kick = -ball.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    println!("  KickVel {kick:.3} (lesson: about -9)");
    assert!((kick + 9.0).abs() < 0.3, "{kick}");
    assert!(ball[0].abs() < 1e-9, "the leg starts at rest");
    // The lesson's own AnyOutputFun BallVel gives the same series.
    let own = result.numbers("Main.MyStudy.BallVel").expect("BallVel");
    assert!(own.iter().zip(&ball).all(|(a, b)| (a - b).abs() < 1e-12));
    let max = result.numbers("Main.MyStudy.MaxAct").expect("MaxAct");
    let study = result
        .numbers("Main.MyStudy.MaxMuscleActivity")
        .expect("max");
    assert_eq!(max, study);
}

/// The kick's optimisation (docs/mechanics.md §6 P-2, intro.md:282-288 and 331-346): with the one
/// design variable Knee4 the ball speed goes from about 9 to about 12.4 m/s; with four, to
/// "a little over 13". Every iterate keeps the largest activity at or below 1 (the lesson's
/// constraint) within the optimiser's tolerance.
#[test]
fn kick_optimisation_reaches_the_lessons_ball_speed() {
    let Some(root) = corpus_root() else {
        return;
    };
    for (file, lower, upper) in [
        ("Kick5.main.any", -12.4 * 1.005, -12.4 * 0.995),
        ("Kick6.main.any", f64::NEG_INFINITY, -13.0),
    ] {
        let Some(path) = find(
            &root,
            &format!("Posture_and_movement/Snippets/Intro/{file}"),
        ) else {
            println!("{file}: not in the corpus");
            continue;
        };
        println!("{}", path.display());
        let result = run_file(&path, "Main.OptStudy", Operation::Optimization);
        assert_eq!(result.status, RunStatus::Ok);
        let kick = result
            .numbers("Main.OptStudy.KickVel.Val")
            .expect("KickVel");
        let activity = result
            .numbers("Main.OptStudy.MaxActivity.Val")
            .expect("MaxActivity");
        let (first, last) = (kick[0], kick[kick.len() - 1]);
        println!(
            "  KickVel {first:.3} -> {last:.3} in {} designs",
            kick.len()
        );
        assert!((first + 9.1).abs() < 0.1, "{first}");
        assert!(
            (lower..=upper).contains(&last),
            "{last} not in {lower}..={upper}"
        );
        assert!(activity[activity.len() - 1] <= 1e-5, "{activity:?}");
    }
}

/// Within `tolerance` (relative) of a value read off a lesson chart.
fn near_chart(actual: f64, chart: f64, tolerance: f64, what: &str) {
    println!("  {what}: {actual:.4} (chart {chart})");
    assert!(
        (actual - chart).abs() <= tolerance * chart.abs(),
        "{what}: {actual} vs chart {chart}"
    );
}

/// The three-element muscle of the muscle-modeling lesson 5 (docs/mechanics.md §6 M-5, Muscle2 with the
/// hand load pointing up) and of the calibration lesson (R-3). The reference reconstructs the
/// model only in part (`anyscript_mech::hill` says which curve comes from where), so the chart
/// tolerances here are what the reconstruction reaches: the statics-fixed tendon force and the
/// lengths to 2 %, the strength and activity to 6 %, the parallel force to 7 %.
#[test]
fn three_element_lessons_follow_the_charts() {
    let Some(root) = corpus_root() else {
        return;
    };
    let read =
        |path: &Path| anyscript_syntax::text::decode(&std::fs::read(path).expect("readable"));
    if let Some(path) = find(
        &root,
        "Muscle_modeling/Snippets/lesson5/snip.Muscles.main-4.any",
    ) {
        println!("{}", path.display());
        // The snippet's markers out, the commented load back in and pointing up.
        let text: String = read(&path)
            .replace('§', "")
            .lines()
            .filter(|line| !matches!(line.trim(), "/*" | "*/"))
            .map(|line| format!("{line}\n"))
            .collect();
        let text = text.replacen("F = {-100, -100, 0};", "F = {0, 10, 0};", 1);
        let result = run_text(&path, &text, "Main.MyStudy", Operation::InverseDynamics);
        assert_eq!(result.status, RunStatus::Ok);
        let get = |member: &str| {
            result
                .numbers(&format!("Main.MyModel.Muscle2.{member}"))
                .expect(member)
        };
        let (first, last) = (0, result.steps - 1);
        let (ft, lt, lm, pennation) = (get("Ft"), get("Lt"), get("Lm"), get("PennationAngle"));
        near_chart(ft[first], 23.0, 0.02, "Ft(0)");
        near_chart(ft[last], 8.9, 0.02, "Ft(1)");
        near_chart(lt[first], 0.5140, 0.001, "Lt(0)");
        near_chart(lt[last], 0.5082, 0.001, "Lt(1)");
        near_chart(lm[first], 0.195, 0.01, "Lm(0)");
        near_chart(lm[last], 0.51, 0.01, "Lm(1)");
        near_chart(pennation[first], 0.655, 0.015, "PennationAngle(0)");
        near_chart(pennation[last], 0.287, 0.015, "PennationAngle(1)");
        let strength = get("Strength");
        let peak = strength.iter().copied().fold(0.0, f64::max);
        near_chart(strength[first], 67.0, 0.06, "Strength(0)");
        near_chart(peak, 110.0, 0.06, "Strength peak");
        near_chart(strength[last], 11.0, 0.06, "Strength(1)");
        let activity = get("Activity");
        let low = activity.iter().copied().fold(f64::INFINITY, f64::min);
        let high = activity.iter().copied().fold(0.0, f64::max);
        near_chart(activity[first], 0.345, 0.06, "Activity(0)");
        near_chart(low, 0.19, 0.06, "Activity min");
        near_chart(high, 0.485, 0.06, "Activity max");
        near_chart(activity[last], 0.44, 0.06, "Activity(1)");
        let fp = get("Fp");
        near_chart(fp[last], 3.93, 0.07, "Fp(1)");
        let onset = fp.iter().position(|&f| f > 0.0).expect("Fp sets in");
        let times = result.numbers("t").expect("t");
        near_chart(times[onset], 0.2, 0.1, "Fp onset");
        let corrected = get("CorrectedActivity");
        println!(
            "  CorrectedActivity {:.4} … {:.4} (chart 0.312 … 0.465)",
            corrected[first], corrected[last]
        );
        // The correction lowers the activity where the fibres are short, raises it where
        // they are long (T).
        assert!(corrected[first] < activity[first] && corrected[last] > activity[last]);
    }
    if let Some(path) = find(&root, "MuscleRecruitment/Downloads/calibration.any") {
        println!("{}", path.display());
        let mut files = MemoryFiles::new();
        files.insert(&path.to_string_lossy(), &read(&path));
        let analysis = analyze(&files, &path.to_string_lossy(), &AnalysisOptions::default());
        assert_eq!(analysis.error_count(), 0, "{:#?}", analysis.diagnostics);
        let run = |study: &str, operation, calibration: &mech::Calibration| {
            common::ok(common::run_calibrated(
                &analysis,
                study,
                operation,
                calibration,
            ))
        };
        let biceps = |result: &RunResult, member: &str| {
            result
                .numbers(&format!("Main.ArmModel.Muscles.BicepsLong.{member}"))
                .expect(member)
        };
        let before = run(
            "Main.ArmStudy",
            Operation::InverseDynamics,
            &mech::Calibration::new(),
        );
        let fp = biceps(&before, "Fp");
        near_chart(fp[0], 0.63, 0.05, "BicepsLong.Fp(0)");
        let times = before.numbers("t").expect("t");
        let slack = fp.iter().position(|&f| f == 0.0).expect("Fp vanishes");
        near_chart(times[slack], 0.24, 0.1, "BicepsLong.Fp = 0 from t");
        let ft_before = biceps(&before, "Ft");
        println!(
            "  BicepsLong.Ft {:.1} … max {:.1} … {:.1} (chart 88, 121, 13: not reproduced)",
            ft_before[0],
            ft_before.iter().copied().fold(0.0, f64::max),
            ft_before[before.steps - 1]
        );
        let calibration = run(
            "Main.CalibrationStudy",
            Operation::TendonLengthAdjustment,
            &mech::Calibration::new(),
        );
        let after = run(
            "Main.ArmStudy",
            Operation::InverseDynamics,
            &calibration.calibration,
        );
        // T: after the calibration the passive force is zero and the tendon force lower.
        let (fp, ft_after) = (biceps(&after, "Fp"), biceps(&after, "Ft"));
        assert!(fp.iter().all(|&f| f == 0.0), "{fp:?}");
        assert!(ft_after.iter().zip(&ft_before).all(|(a, b)| a < b));
    }
}

/// Motion capture lessons 2 and 4 (docs/mechanics.md §6 C-2, C-3): markers drive the pendulum with
/// the over-determinate solver, and the parameter identification finds the joint the lesson
/// saved (`Jointx 1.574794116582883e-02`, `Jointy 4.907819352974451e-01`, `Jointz
/// 6.507036792142557e-04`) with the objective going "from about 0.27 to about 0.01"; with a
/// marker's position freed too, "less than 0.001".
#[test]
fn motion_capture_lessons_reproduce_the_reference() {
    let Some(root) = corpus_root() else {
        return;
    };
    let lesson = |name: &str| {
        find(&root, &format!("Motion_Capture_Movement/Snippets/{name}"))
            .unwrap_or_else(|| panic!("{name} in the corpus"))
    };
    let pendulum = run_file(
        &lesson("lesson2/snip.Pendulum.main-8.any"),
        "Main.MyStudy",
        Operation::Kinematics,
    );
    assert_eq!(pendulum.status, RunStatus::Ok);
    assert_eq!(pendulum.steps, 100);
    // One marker, three soft constraints, on a one-degree-of-freedom pendulum.
    assert!(pendulum.soft_residuals.iter().all(|step| step.len() == 3));
    let over = run_file(
        &lesson("lesson2/snip.Pendulum.main-5.any"),
        "Main.MyStudy",
        Operation::Kinematics,
    );
    let kin2: Vec<&str> = over.messages.iter().map(|m| m.rendered()).collect();
    assert!(
        kin2.iter().any(|m| m.starts_with("ERROR(OBJ.MCH.KIN2)")
            && m.ends_with("MyStudy.InitialConditions: Model is kinematically over-constrained")),
        "{kin2:?}"
    );

    let joint = run_file(
        &lesson("lesson4/snip.Multiple.main-6.any"),
        "Main.OptKinStudy",
        Operation::ParameterOptimization,
    );
    assert_eq!(joint.status, RunStatus::Ok);
    let last = |name: &str| {
        let series = joint.numbers(name).unwrap_or_else(|| panic!("{name}"));
        series[series.len() - 1]
    };
    near(
        last("Main.OptKinStudy.Jointx.Val"),
        1.574794116582883e-02,
        "Jointx",
    );
    near(
        last("Main.OptKinStudy.Jointy.Val"),
        4.907819352974451e-01,
        "Jointy",
    );
    near(
        last("Main.OptKinStudy.Jointz.Val"),
        6.507036792142557e-04,
        "Jointz",
    );
    let objective = joint
        .numbers("Main.OptKinStudy.Objective")
        .expect("objective");
    println!("objective {objective:?}");
    assert!((objective[0] - 0.27).abs() < 0.01, "{}", objective[0]);
    assert!((objective[objective.len() - 1] - 0.01).abs() < 0.002);

    let with_marker = run_file(
        &lesson("lesson4/snip.Multiple.main-7.any"),
        "Main.OptKinStudy",
        Operation::ParameterOptimization,
    );
    assert_eq!(with_marker.status, RunStatus::Ok);
    let objective = with_marker
        .numbers("Main.OptKinStudy.Objective")
        .expect("objective");
    assert!(objective[objective.len() - 1] < 0.001, "{objective:?}");
}

/// Force-dependent kinematics (docs/mechanics.md §6 F-1): the FDK knee of lesson 3
/// (`DemoSimpleKnee2.any`). Its chart of `KneeJoint.Linear.Pos`: the normal give (y) from
/// about +0.0025 at t = 1 to "about 3,5 cm" (the chart ends near −0.0365 at t = 10), the
/// sliding (x) about 0.0012 at the start, at most about 0.0018, near 0 at the end. The
/// tolerances are the chart's reading.
#[test]
fn force_dependent_knee_gives_the_lessons_deformation() {
    let Some(root) = corpus_root() else {
        return;
    };
    let main = find(
        &root,
        "ForceDependentKinematics/Downloads/DemoSimpleKnee2.any",
    )
    .expect("DemoSimpleKnee2.any in the corpus");
    let result = run_file(&main, "Main.Study", Operation::InverseDynamics);
    assert_eq!(result.status, RunStatus::Ok);
    assert_eq!(result.steps, 100);
    let give: Vec<Vec<f64>> = result.series["Main.MyModel.KneeJoint.Linear.Pos"]
        .iter()
        .map(common::numbers)
        .collect();
    let (first, last) = (&give[0], &give[give.len() - 1]);
    println!("Linear.Pos at t = 1: {first:?}, at t = 10: {last:?}");
    assert!((first[1] - 0.0025).abs() < 0.0005, "{first:?}");
    assert!((last[1] + 0.0365).abs() < 0.001, "{last:?}");
    assert!((first[0] - 0.0012).abs() < 0.0003, "{first:?}");
    let sliding = give.iter().map(|p| p[0]).fold(f64::MIN, f64::max);
    assert!((sliding - 0.0018).abs() < 0.0003, "{sliding}");
    assert!(last[0].abs() < 0.0005);
}

#[test]
fn output_file_lesson_writes_both_files() {
    let Some(root) = corpus_root() else {
        return;
    };
    let main = find(&root, "Interface_features/Downloads/Demo.OutputFile.any").expect("lesson");
    let analysis = analyse_file(&main);
    let result = run_analysis(&analysis, "Main.ArmStudy", Operation::InverseDynamics);
    assert_eq!(result.status, RunStatus::Ok);
    let made = mech::output_file::output_files(&analysis, &result);
    assert!(made.problems.is_empty(), "{:#?}", made.problems);
    let [first, second] = made.files.as_slice() else {
        panic!("two files: {:#?}", made.files);
    };
    assert!(first.path.ends_with("Downloads/out1.csv"), "{}", first.path);
    assert!(
        second.path.ends_with("Downloads/out2.csv"),
        "{}",
        second.path
    );
    assert_eq!((first.rows, second.rows), (100, 100));
    // out1: t, MaxAct and the 2 x 4 x 3 tensor whose last row is {1, 2, 3} * MaxAct.
    let names = |text: &str, separator: char| -> Vec<String> {
        let line = text.lines().find(|l| !l.starts_with('#')).expect("names");
        line.split(separator).map(str::to_owned).collect()
    };
    assert_eq!(names(&first.text, ',').len(), 2 + 24);
    let row: Vec<f64> = first
        .text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .nth(1)
        .expect("a row")
        .split(',')
        .map(|f| f.trim().parse().expect("a number"))
        .collect();
    assert!((row[1] * 3.0 - row[13]).abs() < 1e-12, "{row:?}");
    // out2 (SepSign ";"): Activity and Ft of the eight muscles.
    let columns = names(&second.text, ';');
    assert_eq!(columns.len(), 1 + 16, "{columns:?}");
    for muscle in ARM_MUSCLES {
        for member in ["Activity", "Ft"] {
            let column = format!("Main.ArmModel.Muscles.{muscle}.{member}");
            assert!(columns.contains(&column), "{column} in {columns:?}");
        }
    }
}

/// FDK lesson 4: the knee's contact between the femoral and tibial STL surfaces. The lesson
/// states no numbers: "the tibial plateau slides along the femoral condyle and the reference
/// frames defined in the knee centers stay close to each other with minimal penetration"
/// (with the springs alone, lesson 3, the knee opens by about 3.5 cm).
#[test]
fn knee_contact_keeps_the_knee_centres_together() {
    let Some(root) = corpus_root() else {
        return;
    };
    let main = find(
        &root,
        "ForceDependentKinematics/Downloads/DemoSimpleKnee4.any",
    )
    .expect("lesson");
    let result = run_file(&main, "Main.Study", Operation::InverseDynamics);
    assert_eq!(result.status, RunStatus::Ok);
    assert_eq!(result.steps, 100);
    let gap = &result.series["Main.MyModel.KneeJoint.Linear.Pos"];
    let widest = gap
        .iter()
        .flat_map(common::numbers)
        .map(f64::abs)
        .fold(0.0, f64::max);
    println!("knee centres at most {widest} m apart");
    assert!(widest < 0.01, "{widest}");
    let volume = result
        .numbers("Main.MyModel.ContactForce.PenetrationVolume")
        .expect("volume");
    assert!(volume.iter().all(|v| *v > 0.0));
    let force = &result.series["Main.MyModel.ContactForce.Fout"][99];
    println!("contact force at t = 10: {force}");
}
