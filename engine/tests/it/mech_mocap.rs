//! Motion capture on a model written for these tests (`tests/fixtures/mech/mocap.any`): a bar
//! hinged to the ground and driven by two markers of a C3D file that the tests write with a
//! known motion, so that the marker-driven kinematics and the parameter identification have
//! exact answers. The mistakes a user makes with C3D input are errors at their lines.

use std::sync::atomic::AtomicBool;

use engine::analysis::{Analysis, AnalysisOptions, analyze};
use engine::c3d::{C3d, Processor};
use engine::diagnostics::Severity;
use engine::eval::{Evaluator, Value};
use engine::mech::{self, Operation, RunResult, RunStatus};
use engine::source::MemoryFiles;

const MODEL: &str = include_str!("../../../tests/fixtures/mech/mocap.any");

/// Where the hinge really is on the bar (the model says 0.45).
const HINGE: [f64; 3] = [0.0, 0.4, 0.0];
const TIP: [f64; 3] = [0.02, -0.3, 0.01];
const MID: [f64; 3] = [-0.03, 0.1, -0.02];
const RATE: f64 = 100.0;
const FRAMES: u32 = 300;

/// The bar's angle about the global z axis.
fn angle(t: f64) -> f64 {
    0.6 * (1.5 * t).sin() + 0.1
}

/// A node's global position: the bar turned by the angle about the hinge at the origin.
fn marker(node: [f64; 3], t: f64) -> [f64; 3] {
    let (s, c) = angle(t).sin_cos();
    let d = [node[0] - HINGE[0], node[1] - HINGE[1], node[2] - HINGE[2]];
    [c * d[0] - s * d[1], s * d[0] + c * d[1], d[2]]
}

/// The C3D file of the swinging bar: frame k at time k / RATE.
fn swing() -> Vec<u8> {
    let track = |node: [f64; 3]| {
        (1..=FRAMES)
            .map(|k| Some(marker(node, k as f64 / RATE)))
            .collect()
    };
    C3d {
        processor: Processor::Intel,
        first_frame: 1,
        last_frame: FRAMES,
        frame_rate: RATE,
        analog_per_frame: 0,
        max_gap: 0,
        labels: vec!["Tip".into(), "Mid".into()],
        descriptions: Vec::new(),
        units: Some("m".into()),
        points: vec![track(TIP), track(MID)],
        analog_labels: Vec::new(),
        analog: Vec::new(),
        parameters: Vec::new(),
    }
    .to_bytes()
}

fn analysis_with(text: &str, c3d: Option<&[u8]>) -> Analysis {
    let mut files = MemoryFiles::new();
    files.insert("/m/mocap.any", text);
    if let Some(bytes) = c3d {
        files.insert_bytes("/m/swing.c3d", bytes);
    }
    analyze(&files, "/m/mocap.any", &AnalysisOptions::default())
}

fn analysis_of(text: &str) -> Analysis {
    let analysis = analysis_with(text, Some(&swing()));
    assert_eq!(analysis.error_count(), 0, "{:#?}", analysis.diagnostics);
    analysis
}

fn run(text: &str, operation: &str) -> RunResult {
    let (study, operation) = operation.rsplit_once('.').expect("STUDY.OPERATION");
    let operation = Operation::from_name(operation).expect("an operation");
    mech::run(
        &analysis_of(text),
        study,
        operation,
        &AtomicBool::new(false),
        &mut |_, _| {},
    )
}

fn rendered(result: &RunResult) -> Vec<&str> {
    result.messages.iter().map(|m| m.rendered()).collect()
}

fn value_of(analysis: &Analysis, path: &str) -> Value {
    let catalog = engine::catalog::catalog();
    let id = mech::find_object(&analysis.model, catalog, path).expect(path);
    Evaluator::new(&analysis.model, catalog).object_value(id)
}

#[test]
fn the_header_and_the_markers_are_objects_of_the_model() {
    let analysis = analysis_of(MODEL);
    let number = |path| value_of(&analysis, path).as_number().expect("a number");
    assert_eq!(number("Main.Model.C3D.Header.FirstFrameNo"), 1.0);
    assert_eq!(number("Main.Model.C3D.Header.LastFrameNo"), 300.0);
    assert_eq!(number("Main.Model.C3D.Header.VideoFrameRate"), 100.0);
    // tStart reads the header (and the over-determinate solver's perturbation).
    let t_start = number("Main.Study.tStart");
    assert!((t_start - 0.01).abs() < 1e-4, "{t_start}");
    let times = value_of(&analysis, "Main.Model.C3D.Points.Markers.Tip.PosInterpol.T");
    assert_eq!(times.shape(), Some(vec![300]));
    let data = value_of(
        &analysis,
        "Main.Model.C3D.Points.Markers.Mid.PosInterpol.Data",
    );
    assert_eq!(data.shape(), Some(vec![3, 300]));
}

#[test]
fn markers_drive_the_bar_along_the_recorded_motion() {
    let right = MODEL.replace("sRel = {0, 0.45, 0};", "sRel = {0, 0.4, 0};");
    let result = run(&right, "Main.Study.Kinematics");
    assert_eq!(result.status, RunStatus::Ok, "{:#?}", result.messages);
    assert_eq!(result.steps, 50);
    let times = result.numbers("t").expect("t");
    let angles: Vec<f64> = result.series["Main.Model.Hinge.Pos"]
        .iter()
        .map(|pos| pos[0].as_f64().expect("one angle"))
        .collect();
    // The filter starts from rest at the first sample of a moving marker: the ends of the
    // recording lag a little (the lesson: "each end of the curves is influenced by the initial
    // conditions of the filter"); inside, the bar follows the motion.
    for (t, a) in times.iter().zip(&angles) {
        let tolerance = if (0.2..2.8).contains(t) { 1e-4 } else { 5e-3 };
        assert!(
            (a - angle(*t)).abs() < tolerance,
            "t = {t}: {a} vs {}",
            angle(*t)
        );
    }
    // Data written as 32-bit floats, a B-spline through them and a 20 Hz filter: the markers
    // sit on their nodes to micrometres, as the hinge is where the data put it.
    let worst = result
        .soft_residuals
        .iter()
        .flatten()
        .fold(0.0f64, |m, r| m.max(r.abs()));
    assert!(worst < 1e-4, "{worst}");
    assert_eq!(result.soft_residuals.len(), 50);
    assert!(result.soft_residuals.iter().all(|step| step.len() == 6));
}

#[test]
fn parameter_optimization_finds_the_hinge() {
    let result = run(MODEL, "Main.Fit.ParameterOptimization");
    assert_eq!(result.status, RunStatus::Ok, "{:#?}", result.messages);
    let x = result.numbers("Main.Fit.HingeX.Val").expect("HingeX");
    let y = result.numbers("Main.Fit.HingeY.Val").expect("HingeY");
    assert_eq!((x[0], y[0]), (0.0, 0.45));
    let (x, y) = (x[x.len() - 1], y[y.len() - 1]);
    assert!(
        (x - HINGE[0]).abs() < 1e-4 && (y - HINGE[1]).abs() < 1e-4,
        "{x}, {y}"
    );
    let objective = result.numbers("Main.Fit.Objective").expect("objective");
    assert!(objective.windows(2).all(|w| w[1] < w[0]), "{objective:?}");
    assert!(objective[0] > 0.01 && objective[objective.len() - 1] < 1e-8);
    let notice = result.messages.last().expect("a summary").rendered();
    assert!(
        notice.starts_with("NOTICE: mocap.any(48): Fit.ParameterOptimization: ParameterOptimization converged after"),
        "{notice}"
    );
}

#[test]
fn variables_the_markers_cannot_tell_apart_are_a_warning() {
    // Moving the hinge and both markers along the joint axis together changes nothing.
    let free = MODEL.replace(
        "    AnyDesVar HingeY = { Val = Main.Model.Bar.Hinge.sRel[1]; };",
        "    AnyDesVar HingeZ = { Val = Main.Model.Bar.Hinge.sRel[2]; };
    AnyDesVar TipZ = { Val = Main.Model.Bar.Tip.sRel[2]; };
    AnyDesVar MidZ = { Val = Main.Model.Bar.Mid.sRel[2]; };",
    );
    let result = run(&free, "Main.Fit.ParameterOptimization");
    assert_eq!(result.status, RunStatus::Ok, "{:#?}", result.messages);
    let warning = result
        .messages
        .iter()
        .find(|m| m.severity == Severity::Warning)
        .expect("a warning");
    assert_eq!(
        warning.message,
        "the markers do not determine the design variables: changing HingeZ, TipZ, MidZ together leaves the fit as it is, so the result is one of many (fix some of them)"
    );
}

#[test]
fn markers_with_the_determinate_solver_over_constrain_the_model() {
    let determinate = MODEL
        .replace(
            "    InitialConditions.SolverType = KinSolOverDeterminate;\n",
            "",
        )
        .replace("    Kinematics.SolverType = KinSolOverDeterminate;\n", "");
    let result = run(&determinate, "Main.Study.Kinematics");
    assert_eq!(result.status, RunStatus::Failed);
    assert_eq!(
        rendered(&result),
        [
            "ERROR(OBJ.MCH.KIN2): mocap.any(37): Study.InitialConditions: Model is kinematically over-constrained"
        ]
    );
}

#[test]
fn a_study_past_the_recording_is_an_invalid_interpolation_time() {
    let long = MODEL.replace(
        "tEnd = Main.Model.C3D.Header.LastFrameNo/Rate - 2*Kinematics.ApproxVelAccPerturb;",
        "tEnd = 3.5;",
    );
    let result = run(&long, "Main.Study.Kinematics");
    assert_eq!(result.status, RunStatus::Failed);
    assert!(
        result.messages.iter().any(|m| m
            .message
            .contains("Time, 't', has an invalid value for this interpolation")),
        "{:#?}",
        rendered(&result)
    );
}

#[test]
fn a_missing_or_broken_file_is_an_error_at_its_file_name() {
    for (bytes, code, text) in [
        (
            None,
            "data-file-not-found",
            "'swing.c3d' : cannot open the data file /m/swing.c3d",
        ),
        (
            Some(&b"no C3D here"[..]),
            "c3d-unreadable",
            "'swing.c3d' : not a readable C3D file: 11 bytes: too short for a C3D file (the header alone is 512)",
        ),
    ] {
        let analysis = analysis_with(MODEL, bytes);
        let errors: Vec<_> = analysis
            .diagnostics
            .iter()
            .filter(|d| d.code == code)
            .collect();
        assert_eq!(errors.len(), 1, "{:#?}", analysis.diagnostics);
        assert_eq!(errors[0].message, text);
        let line = engine::text::LineIndex::new(&analysis.file(errors[0].file).text)
            .line_col(errors[0].range.start)
            .line;
        assert_eq!(line, 22, "FileName's line");
    }
}

#[test]
fn a_marker_the_file_does_not_have_is_a_load_error() {
    let toe = MODEL.replace("Markers.Mid.PosInterpol", "Markers.Toe.PosInterpol");
    let analysis = analysis_with(&toe, Some(&swing()));
    let messages: Vec<&str> = analysis
        .diagnostics
        .iter()
        .map(|d| d.message.as_str())
        .collect();
    assert_eq!(
        messages,
        [
            "Main.Model.C3D.Points.Markers.Toe : Unresolved object. Did you mean 'Tip'? (looked in Main.Model.C3D.Points.Markers, AnyFolder)"
        ]
    );
}

#[test]
fn a_trajectory_reference_that_leads_nowhere_fails_the_run() {
    // Without `Points`, the path ends in the C3D object itself, whose members the load
    // checks cannot list in full: the run says what is wrong instead of driving the marker
    // without its trajectory.
    let wrong = MODEL.replace(
        "C3D.Points.Markers.Mid.PosInterpol",
        "C3D.Markers.Mid.PosInterpol",
    );
    let result = run(&wrong, "Main.Study.Kinematics");
    assert_eq!(result.status, RunStatus::Failed);
    assert_eq!(
        rendered(&result),
        [
            "ERROR: mocap.any(33): Study.Kinematics: Main.Model.MidMarker.Trajectory : the reference Main.Model.C3D.Markers.Mid.PosInterpol leads to no object of the model"
        ]
    );
}

#[test]
fn an_edit_of_what_shaped_the_markers_makes_them_again() {
    use engine::analysis::{Reuse, analyze_after};
    let mut files = MemoryFiles::new();
    files.insert("/m/mocap.any", MODEL);
    files.insert_bytes("/m/swing.c3d", &swing());
    let options = AnalysisOptions::default();
    let first = analyze(&files, "/m/mocap.any", &options);
    let data = |analysis: &Analysis| {
        value_of(
            analysis,
            "Main.Model.C3D.Points.Markers.Tip.PosInterpol.Data",
        )
    };
    // An edit elsewhere patches the model and keeps the markers.
    files.insert("/m/mocap.any", &MODEL.replace("Mass = 1;", "Mass = 2;"));
    let mass = analyze_after(&files, "/m/mocap.any", &options, Some(&first));
    assert_eq!(mass.reuse(), Reuse::PatchedValue);
    assert_eq!(data(&mass), data(&first));
    // The filter's cutoff shapes the trajectories: they are made again.
    files.insert(
        "/m/mocap.any",
        &MODEL
            .replace("Mass = 1;", "Mass = 2;")
            .replace("Fc = {20};", "Fc = {2};"),
    );
    let cutoff = analyze_after(&files, "/m/mocap.any", &options, Some(&mass));
    assert_ne!(cutoff.reuse(), Reuse::PatchedValue);
    assert_ne!(data(&cutoff), data(&mass));
    let fresh = analysis_with(
        &MODEL
            .replace("Mass = 1;", "Mass = 2;")
            .replace("Fc = {20};", "Fc = {2};"),
        Some(&swing()),
    );
    assert_eq!(data(&cutoff), data(&fresh));
}

/// The error of each marker per step (its three components' norm), unweighted.
fn marker_errors(result: &RunResult, marker: usize, weight: f64) -> Vec<f64> {
    result
        .soft_residuals
        .iter()
        .map(|step| {
            let rows = &step[3 * marker..3 * marker + 3];
            rows.iter().map(|r| r * r).sum::<f64>().sqrt() / weight.sqrt()
        })
        .collect()
}

#[test]
fn a_heavier_marker_is_followed_more_closely() {
    // With the middle marker's node 5 cm off its place on the bar, the two markers cannot
    // both sit on their nodes: the angle is a compromise, and a weight of 100 on the tip's
    // pulls it to the tip.
    let off = MODEL
        .replace("sRel = {0, 0.45, 0};", "sRel = {0, 0.4, 0};")
        .replace("sRel = {-0.03, 0.1, -0.02};", "sRel = {0.02, 0.1, -0.02};");
    let plain = run(&off, "Main.Study.Kinematics");
    let weighted = off.replace(
        "    AnyKinDriverMarker TipMarker = {",
        "    AnyFunConst TipWeight = { Value = {100, 100, 100}; };\n    AnyKinDriverMarker TipMarker = {\n      WeightFun = {&.TipWeight};",
    );
    let heavy = run(&weighted, "Main.Study.Kinematics");
    assert_eq!(heavy.status, RunStatus::Ok, "{:#?}", heavy.messages);
    let mean = |errors: Vec<f64>| errors.iter().sum::<f64>() / errors.len() as f64;
    let (tip, tip_heavy) = (
        mean(marker_errors(&plain, 0, 1.0)),
        mean(marker_errors(&heavy, 0, 100.0)),
    );
    let (mid, mid_heavy) = (
        mean(marker_errors(&plain, 1, 1.0)),
        mean(marker_errors(&heavy, 1, 1.0)),
    );
    assert!(tip_heavy < 0.2 * tip, "tip {tip} -> {tip_heavy}");
    assert!(mid_heavy > mid, "mid {mid} -> {mid_heavy}");
}

/// A weight that varies in time (`AnyFunInterpol`, as AnyMoCap's residual weights vary) is
/// taken at each step's time: rising from 1 at the first step to 100 at the last, the fit
/// is the unweighted one at the first step and the one with the constant weight 100 at the
/// last.
#[test]
fn a_weight_that_varies_in_time_is_taken_at_each_step() {
    let off = MODEL
        .replace("sRel = {0, 0.45, 0};", "sRel = {0, 0.4, 0};")
        .replace("sRel = {-0.03, 0.1, -0.02};", "sRel = {0.02, 0.1, -0.02};");
    let weighed = |weight: &str| {
        off.replace(
            "    AnyKinDriverMarker TipMarker = {",
            &format!("    {weight}\n    AnyKinDriverMarker TipMarker = {{\n      WeightFun = {{&.TipWeight}};"),
        )
    };
    let plain = run(&off, "Main.Study.Kinematics");
    let heavy = run(
        &weighed("AnyFunConst TipWeight = { Value = {100, 100, 100}; };"),
        "Main.Study.Kinematics",
    );
    let rising = run(
        &weighed(
            "AnyFunInterpol TipWeight = { Type = PiecewiseLinear; T = {Main.Study.tStart, Main.Study.tEnd}; Data = {{1, 100}, {1, 100}, {1, 100}}; };",
        ),
        "Main.Study.Kinematics",
    );
    for result in [&plain, &heavy, &rising] {
        assert_eq!(result.status, RunStatus::Ok, "{:#?}", rendered(result));
    }
    let last = rising.soft_residuals.len() - 1;
    for marker in [0, 1] {
        let tip_weight = |weight: f64| if marker == 0 { weight } else { 1.0 };
        let first = marker_errors(&rising, marker, tip_weight(1.0))[0];
        let end = marker_errors(&rising, marker, tip_weight(100.0))[last];
        let (expected_first, expected_end) = (
            marker_errors(&plain, marker, 1.0)[0],
            marker_errors(&heavy, marker, tip_weight(100.0))[last],
        );
        assert!(
            (first - expected_first).abs() < 1e-8,
            "marker {marker}: {first} vs {expected_first}"
        );
        assert!(
            (end - expected_end).abs() < 1e-8,
            "marker {marker}: {end} vs {expected_end}"
        );
    }
    // In between, the weight is between: the tip's error too.
    let middle = last / 2;
    let tip = marker_errors(&rising, 0, 1.0 + 99.0 * middle as f64 / last as f64)[middle];
    assert!(
        tip < marker_errors(&plain, 0, 1.0)[middle]
            && tip > marker_errors(&heavy, 0, 100.0)[middle],
        "{tip}"
    );
}

/// The swing with two analog channels (a force plate's Fx and Fz, 5 samples per frame): a
/// constant plus a ripple at 60 Hz, which a 12 Hz analog filter as AMMR sets it takes out.
fn swing_with_analog() -> (Vec<u8>, Vec<Vec<f64>>) {
    let per_frame = 5;
    let samples = FRAMES as usize * per_frame;
    let rate = RATE * per_frame as f64;
    let channel = |level: f64| -> Vec<f64> {
        (0..samples)
            .map(|k| level + 3.0 * (2.0 * std::f64::consts::PI * 60.0 * k as f64 / rate).sin())
            .collect()
    };
    let analog = vec![channel(10.0), channel(-700.0)];
    let mut c3d = C3d::parse(&swing()).expect("the swing reads");
    c3d.analog_per_frame = per_frame;
    c3d.analog_labels = vec!["Fx1".into(), "Fz 1".into()];
    c3d.analog = analog.clone();
    (c3d.to_bytes(), analog)
}

#[test]
fn analog_channels_are_objects_found_by_name_as_ammrs_force_plates_find_them() {
    let (bytes, analog) = swing_with_analog();
    let text = MODEL.replace(
        "      Filter = { N = 2; Fc = {20}; };\n",
        r#"      Filter = { N = 2; Fc = {20}; };
      AnalogFilter = iffun(gtfun(Header.LastFrameNo*Header.NoAnalogSamplesPer3DFrame, 100), &LowPassFilter, None);
      AnyFunButterworthFilter LowPassFilter = {
        FilterForwardBackwardOnOff = On;
        AutomaticInitialConditionOnOff = On;
        N = 2;
        AnyVar SampleFreq = .Header.VideoFrameRate*.Header.NoAnalogSamplesPer3DFrame;
        W = {1/(SampleFreq*0.5)*12};
        Type = LowPass;
      };
    };
    AnyFolder Plate = {
      AnyString dot = DesignVar(".");
      AnyObjectPtrVar Fz = ObjSearch(CompleteNameOf(&.C3D.Analog.DataFiltered) + dot + .C3D.AnalogLabels[1])[0];
      AnyVector Load = Obj2Num(Fz);
"#,
    );
    let analysis = analysis_with(&text, Some(&bytes));
    assert_eq!(analysis.error_count(), 0, "{:#?}", analysis.diagnostics);
    let numbers = |path: &str| -> Vec<f64> {
        let Value::Array(items) = value_of(&analysis, path) else {
            panic!("{path} is no vector");
        };
        items
            .iter()
            .map(|item| item.as_number().expect("a number"))
            .collect()
    };
    let Value::Array(labels) = value_of(&analysis, "Main.Model.C3D.AnalogLabels") else {
        panic!("no labels");
    };
    assert_eq!(
        labels,
        [Value::Str("Fx1".into()), Value::Str("Fz_1".into())]
    );
    let raw = numbers("Main.Model.C3D.Analog.Data.Fz_1");
    assert_eq!(raw.len(), analog[1].len());
    assert!(
        raw.iter()
            .zip(&analog[1])
            .all(|(a, b)| (a - b).abs() < 1e-4)
    );
    // Filtered as the filter the model points to filters the samples (12 Hz of 500 Hz).
    let mut expected: Vec<f64> = raw.clone();
    engine::filter::Butterworth::new(2, 12.0, 500.0, engine::filter::Pass::Low)
        .expect("a filter")
        .apply(&mut expected, true, true);
    let filtered = numbers("Main.Model.Plate.Load");
    assert_eq!(filtered.len(), expected.len());
    assert!(
        filtered
            .iter()
            .zip(&expected)
            .all(|(a, b)| (a - b).abs() < 1e-9)
    );
    // The ripple is gone, the level stays.
    let middle = &filtered[200..1300];
    assert!(
        middle.iter().all(|x| (x + 700.0).abs() < 0.1),
        "{:?}",
        &middle[..5]
    );
}
