//! `AnyInputBVH` on a model written for these tests: a hip and a knee whose poses at each
//! frame are worked out by hand (the same file as `anyscript-formats`' own tests), read as the
//! objects AnyMoCap's inertial examples use: the header, the skeleton's segments posed at the
//! initial frame with their children's nodes, a virtual marker on a node the model adds to a
//! segment, and a malformed or missing file as an error at the `FileName`.

use engine::analysis::{Analysis, AnalysisOptions, analyze};
use engine::diagnostics::Severity;
use engine::eval::{Evaluator, Value};
use engine::mech;
use engine::source::MemoryFiles;

/// The hips move and turn about y then x; the knee turns about z, then x, then y.
const WALK: &str = "HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Yrotation Xrotation Zrotation
  JOINT Knee
  {
    OFFSET 0 -40 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 -30 10
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.01
0 90 0  0 0 0  0 0 0
10 90 5  90 90 0  90 0 0
";

/// A model in AnyMoCap's shape: the BVH object with its settings and a virtual marker in
/// `Markers`, a node the model adds to the knee's segment, and values read from the skeleton;
/// `extra` goes in the BVH object's body.
fn model(extra: &str) -> String {
    format!(
        r#"Main = {{
  AnyInputBVH BVH = {{
    FileName = "walk.bvh";
    TranslationScale = 0.01;
    InitialPos_FrameNo = 1;
    InterPolType = PiecewiseLinear;
    Markers = {{
      AnyDataMarkerVirtual Foot = {{ RefFramePtr = &Main.BVH.Model.Hips.Knee.Seg.Foot; }};
    }};
{extra}  }};
  BVH.Model.Hips.Knee.Seg = {{
    AnyRefNode Foot = {{ sRel = .End_Site.sRel + {{0.1, 0, 0}}; }};
  }};
  AnyVar ThighLength = vnorm(BVH.Model.Hips.Seg.Knee.sRel);
  AnyVar Rate = BVH.Header.VideoFrameRate;
  AnyVector KneeAtStart = BVH.Model.Hips.Knee.Seg.r0;
  AnyVector FootAtEnd = BVH.Markers.Foot.PosInterpol(0.01);
}};
"#
    )
}

fn analysis(main: &str, bvh: Option<&str>) -> Analysis {
    let mut memory = MemoryFiles::new();
    memory.insert("/m/main.any", main);
    if let Some(text) = bvh {
        memory.insert("/m/walk.bvh", text);
    }
    analyze(&memory, "/m/main.any", &AnalysisOptions::default())
}

fn value(analysis: &Analysis, path: &str) -> Value {
    let catalog = engine::catalog::catalog();
    let id = mech::find_object(&analysis.model, catalog, path).expect(path);
    Evaluator::new(&analysis.model, catalog).object_value(id)
}

fn numbers(value: &Value) -> Vec<f64> {
    match value {
        Value::Number(x) => vec![*x],
        Value::Array(items) => items.iter().flat_map(numbers).collect(),
        other => panic!("not numbers: {other:?}"),
    }
}

fn close(analysis: &Analysis, path: &str, expected: &[f64]) {
    let got = numbers(&value(analysis, path));
    assert_eq!(got.len(), expected.len(), "{path}: {got:?}");
    for (g, e) in got.iter().zip(expected) {
        assert!(
            (g - e).abs() < 1e-12,
            "{path}: {got:?} against {expected:?}"
        );
    }
}

#[test]
fn the_header_and_the_skeleton_follow_the_file() {
    let analysis = analysis(&model(""), Some(WALK));
    assert_eq!(analysis.error_count(), 0, "{:#?}", analysis.diagnostics);
    close(&analysis, "Main.BVH.Header.FrameTime", &[0.01]);
    close(&analysis, "Main.BVH.Header.FramesNo", &[2.0]);
    close(&analysis, "Main.BVH.Header.FirstFrameNo", &[0.0]);
    close(&analysis, "Main.BVH.Header.LastFrameNo", &[1.0]);
    close(&analysis, "Main.Rate", &[100.0]);
    close(&analysis, "Main.BVH.Data.Abscissa.Sample", &[0.0, 1.0]);
    close(&analysis, "Main.ThighLength", &[0.4]);
    close(
        &analysis,
        "Main.BVH.Model.Hips.Knee.Seg.End_Site.sRel",
        &[0.0, -0.3, 0.1],
    );
    // At frame 1 the hips are at (0.1, 0.9, 0.05) turned by Ry(90)·Rx(90), which takes the
    // knee's offset (0, -0.4, 0) to (-0.4, 0, 0).
    close(&analysis, "Main.KneeAtStart", &[-0.3, 0.9, 0.05]);
    close(
        &analysis,
        "Main.BVH.Model.Hips.Seg.Axes0",
        &[0.0, 1.0, 0.0, 0.0, 0.0, -1.0, -1.0, 0.0, 0.0],
    );
}

#[test]
fn a_virtual_marker_follows_its_node_through_the_frames() {
    let analysis = analysis(&model(""), Some(WALK));
    assert_eq!(analysis.error_count(), 0, "{:#?}", analysis.diagnostics);
    // The foot is (0.1, -0.3, 0.1) on the knee. Frame 0: the knee at (0, 0.5, 0), unturned.
    // Frame 1: the knee at (-0.3, 0.9, 0.05) with axes [[1,0,0],[0,0,-1],[0,1,0]], which take
    // the foot to (0.1, -0.1, -0.3) from it.
    close(
        &analysis,
        "Main.BVH.Markers.Foot.Pos",
        &[0.1, 0.2, 0.1, -0.2, 0.8, -0.25],
    );
    close(
        &analysis,
        "Main.BVH.Markers.Foot.PosInterpol.T",
        &[0.0, 0.01],
    );
    close(&analysis, "Main.FootAtEnd", &[-0.2, 0.8, -0.25]);
}

#[test]
fn the_skeleton_stands_in_the_frame_the_model_gives_it() {
    let main = model("").replace(
        "  AnyVar ThighLength",
        "  BVH.Model.GlobalRef = { Origin = {1, 2, 3}; Axes = RotMat(pi/2, z); };\n  AnyVar ThighLength",
    );
    let analysis = analysis(&main, Some(WALK));
    assert_eq!(analysis.error_count(), 0, "{:#?}", analysis.diagnostics);
    // Rz(90) takes the hips' (0.1, 0.9, 0.05) to (-0.9, 0.1, 0.05).
    close(&analysis, "Main.BVH.Model.Hips.Seg.r0", &[0.1, 2.1, 3.05]);
    // And the foot's last position (-0.2, 0.8, -0.25) to (-0.8, -0.2, -0.25).
    close(&analysis, "Main.FootAtEnd", &[0.2, 1.8, 2.75]);
}

#[test]
fn frames_read_can_be_limited() {
    let analysis = analysis(&model("    StartFrame = 1;\n"), Some(WALK));
    assert!(
        errors(&analysis)
            .iter()
            .all(|(code, _)| code != "bvh-unreadable")
    );
    close(&analysis, "Main.BVH.Header.FirstFrameNo", &[1.0]);
    close(&analysis, "Main.BVH.Header.FramesNo", &[2.0]);
    close(&analysis, "Main.BVH.Markers.Foot.PosInterpol.T", &[0.01]);
}

fn errors(analysis: &Analysis) -> Vec<(String, String)> {
    analysis
        .diagnostics
        .iter()
        .filter(|d| d.severity == Severity::Error)
        .map(|d| (d.code.to_string(), d.message.clone()))
        .collect()
}

#[test]
fn a_malformed_or_missing_file_is_an_error_at_its_name() {
    let broken = "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 zero 0\n}\n";
    let found = errors(&analysis(&model(""), Some(broken)));
    assert!(
        found.iter().any(|(code, message)| code == "bvh-unreadable"
            && message.contains("walk.bvh(4)")
            && message.contains("OFFSET's y")),
        "{found:#?}"
    );
    let found = errors(&analysis(&model(""), None));
    assert!(
        found
            .iter()
            .any(|(code, message)| code == "data-file-not-found" && message.contains("walk.bvh")),
        "{found:#?}"
    );
    let found = errors(&analysis(
        &model("").replace("InitialPos_FrameNo = 1;", "InitialPos_FrameNo = 2;"),
        Some(WALK),
    ));
    assert!(
        found.iter().any(|(code, message)| code == "bvh-unreadable"
            && message.contains("InitialPos_FrameNo = 2 is not a frame of the file (0 to 1)")),
        "{found:#?}"
    );
    let found = errors(&analysis(&model("    StartFrame = 5;\n"), Some(WALK)));
    assert!(
        found
            .iter()
            .any(|(code, message)| code == "bvh-unreadable" && message.contains("StartFrame = 5")),
        "{found:#?}"
    );
}

/// An arm turning about z by one degree per frame, 31 frames at 100 Hz.
fn turning_arm() -> String {
    let mut text = String::from(
        "HIERARCHY\nROOT Arm\n{\n  OFFSET 0 0 0\n  CHANNELS 1 Zrotation\n  End Site\n  {\n    OFFSET 0 -30 0\n  }\n}\nMOTION\nFrames: 31\nFrame Time: 0.01\n",
    );
    for k in 0..31 {
        text.push_str(&format!("{k}\n"));
    }
    text
}

/// A bar hinged at the origin, driven over-determinately by two virtual markers of the BVH
/// arm, as AnyMoCap's marker tracking drives a body.
const TRACKING: &str = r#"Main = {
  AnyInputBVH BVH = {
    FileName = "walk.bvh";
    TranslationScale = 0.01;
    InterPolType = PiecewiseLinear;
    Markers = {
      AnyDataMarkerVirtual Tip = { RefFramePtr = &Main.BVH.Model.Arm.Seg.End_Site; };
      AnyDataMarkerVirtual Side = { RefFramePtr = &Main.BVH.Model.Arm.Seg.Side; };
    };
  };
  BVH.Model.Arm.Seg = { AnyRefNode Side = { sRel = {0.1, 0, 0}; }; };
  AnyFolder Model = {
    AnyFixedRefFrame Ground = {};
    AnySeg Bar = {
      Mass = 1;
      Jii = {0.1, 0.01, 0.1};
      AnyRefNode Tip = { sRel = {0, -0.3, 0}; };
      AnyRefNode Side = { sRel = {0.1, 0, 0}; };
    };
    AnyRevoluteJoint Hinge = {
      AnyRefFrame &Ground = .Ground;
      AnyRefFrame &Bar = .Bar;
    };
    AnyKinDriverMarker TipMarker = {
      AnyRefFrame &Marker = .Bar.Tip;
      AnyParamFun &Trajectory = Main.BVH.Markers.Tip.PosInterpol;
    };
    AnyKinDriverMarker SideMarker = {
      AnyRefFrame &Marker = .Bar.Side;
      AnyParamFun &Trajectory = Main.BVH.Markers.Side.PosInterpol;
    };
  };
  AnyBodyStudy Study = {
    AnyFolder &Model = .Model;
    Gravity = {0, -9.81, 0};
    tStart = Main.BVH.Header.FirstFrameNo*Main.BVH.Header.FrameTime;
    tEnd = Main.BVH.Header.LastFrameNo*Main.BVH.Header.FrameTime;
    nStep = 31;
    InitialConditions.SolverType = KinSolOverDeterminate;
    Kinematics.SolverType = KinSolOverDeterminate;
  };
};
"#;

#[test]
fn virtual_markers_drive_a_body_along_the_file() {
    let analysis = analysis(TRACKING, Some(&turning_arm()));
    assert_eq!(analysis.error_count(), 0, "{:#?}", analysis.diagnostics);
    let result = mech::run(
        &analysis,
        "Main.Study",
        mech::Operation::Kinematics,
        &std::sync::atomic::AtomicBool::new(false),
        &mut |_, _| {},
    );
    assert_eq!(result.status, mech::RunStatus::Ok, "{:#?}", result.messages);
    assert_eq!(result.steps, 31);
    let angles: Vec<f64> = result.series["Main.Model.Hinge.Pos"]
        .iter()
        .map(|pos| pos[0].as_f64().expect("one angle"))
        .collect();
    // At the frames' times the markers are where the arm turned by k degrees puts them.
    for (k, angle) in angles.iter().enumerate() {
        let expected = (k as f64).to_radians();
        assert!(
            (angle - expected).abs() < 1e-6,
            "frame {k}: {angle} vs {expected}"
        );
    }
}

#[test]
fn an_edit_of_a_marker_node_makes_its_trajectory_again() {
    use engine::analysis::{Reuse, analyze_after};
    let main = model("");
    let mut files = MemoryFiles::new();
    files.insert("/m/main.any", &main);
    files.insert("/m/walk.bvh", WALK);
    let options = AnalysisOptions::default();
    let first = analyze(&files, "/m/main.any", &options);
    let pos = |analysis: &Analysis| numbers(&value(analysis, "Main.BVH.Markers.Foot.Pos"));
    // The node the marker sits on is read when the trajectory is made: moving it makes the
    // trajectory again, as a fresh analysis makes it.
    let moved = main.replace("+ {0.1, 0, 0}", "+ {0.2, 0, 0}");
    files.insert("/m/main.any", &moved);
    let edited = analyze_after(&files, "/m/main.any", &options, Some(&first));
    assert_ne!(edited.reuse(), Reuse::PatchedValue);
    assert_ne!(pos(&edited), pos(&first));
    assert_eq!(pos(&edited), pos(&analysis(&moved, Some(WALK))));
    // At frame 0 the knee is unturned: the foot moved by 0.1 along x.
    assert!((pos(&edited)[0] - 0.2).abs() < 1e-12, "{:?}", pos(&edited));
}
