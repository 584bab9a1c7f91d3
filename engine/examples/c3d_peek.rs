//! Prints what the C3D reader makes of files: `cargo run -p engine --example c3d_peek -- FILE...`.

fn main() {
    for path in std::env::args().skip(1) {
        let bytes = match std::fs::read(&path) {
            Ok(bytes) => bytes,
            Err(e) => {
                println!("{path}: cannot read: {e}");
                continue;
            }
        };
        match engine::c3d::C3d::parse(&bytes) {
            Ok(c3d) => println!(
                "{path}: {:?}, frames {}..{} at {} Hz, {} points ({:?}), {} analog channels x {} per frame",
                c3d.processor,
                c3d.first_frame,
                c3d.last_frame,
                c3d.frame_rate,
                c3d.points.len(),
                &c3d.labels[..c3d.labels.len().min(4)],
                c3d.analog.len(),
                c3d.analog_per_frame,
            ),
            Err(e) => println!("{path}: {e}"),
        }
    }
}
