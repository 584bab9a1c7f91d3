//! The motion-capture fixture's C3D file: `tests/fixtures/mech/mocap.any` reads `swing.c3d`
//! beside it, the markers of a bar swinging about a hinge 0.4 m above its centre (the model
//! puts the hinge at 0.45 m, which the parameter identification corrects).

use std::path::Path;

use engine::c3d::{C3d, Processor};

/// The bar's angle about the global z axis at time `t`.
pub fn swing_angle(t: f64) -> f64 {
    0.6 * (1.5 * t).sin() + 0.1
}

/// Writes `mocap.any` and its `swing.c3d` (300 frames at 100 Hz: frame k at k / 100 s, the
/// markers Tip and Mid on their nodes) into `dir`; returns the model's path.
pub fn write_mocap_model(dir: &Path) -> std::path::PathBuf {
    let model = dir.join("mocap.any");
    std::fs::copy(
        crate::workspace_root().join("tests/fixtures/mech/mocap.any"),
        &model,
    )
    .expect("fixture copied");
    let hinge = [0.0, 0.4, 0.0];
    let track = |node: [f64; 3]| -> Vec<Option<[f64; 3]>> {
        (1..=300)
            .map(|k| {
                let (s, c) = swing_angle(k as f64 / 100.0).sin_cos();
                let d = [node[0] - hinge[0], node[1] - hinge[1], node[2] - hinge[2]];
                Some([c * d[0] - s * d[1], s * d[0] + c * d[1], d[2]])
            })
            .collect()
    };
    let c3d = C3d {
        processor: Processor::Intel,
        first_frame: 1,
        last_frame: 300,
        frame_rate: 100.0,
        analog_per_frame: 0,
        max_gap: 0,
        labels: vec!["Tip".into(), "Mid".into()],
        descriptions: Vec::new(),
        units: None,
        points: vec![track([0.02, -0.3, 0.01]), track([-0.03, 0.1, -0.02])],
        analog_labels: Vec::new(),
        analog: Vec::new(),
        parameters: Vec::new(),
    };
    std::fs::write(dir.join("swing.c3d"), c3d.to_bytes()).expect("C3D written");
    model
}
