//! Every C3D file of the corpus reads, when `ANYSCRIPT_CORPUS` points at it (the tutorials'
//! motion-capture lessons and AMMR's examples: Intel and DEC files, float and integer data,
//! with and without analog channels). Without it the test prints that it was skipped.

use std::path::PathBuf;

use anyscript_formats::c3d::C3d;

#[test]
fn every_corpus_c3d_file_reads() {
    let Some(root) = std::env::var_os("ANYSCRIPT_CORPUS") else {
        println!("ANYSCRIPT_CORPUS is not set: C3D corpus test skipped");
        return;
    };
    let mut stack = vec![PathBuf::from(root)];
    let mut files = Vec::new();
    while let Some(dir) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for entry in entries.flatten() {
            let path = entry.path();
            if path.is_dir() {
                stack.push(path);
            } else if path
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("c3d"))
            {
                files.push(path);
            }
        }
    }
    files.sort();
    assert!(!files.is_empty(), "no C3D file under ANYSCRIPT_CORPUS");
    for path in &files {
        let bytes = std::fs::read(path).expect("readable");
        let c3d = C3d::parse(&bytes).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(c3d.frame_rate > 0.0 && c3d.last_frame >= c3d.first_frame);
        assert_eq!(c3d.labels.len(), c3d.points.len());
        for samples in &c3d.points {
            assert_eq!(samples.len(), c3d.frame_count(), "{}", path.display());
        }
        for channel in &c3d.analog {
            assert_eq!(channel.len(), c3d.frame_count() * c3d.analog_per_frame);
        }
        println!(
            "{}: {:?}, {} frames at {} Hz, {} points, {} analog channels",
            path.display(),
            c3d.processor,
            c3d.frame_count(),
            c3d.frame_rate,
            c3d.points.len(),
            c3d.analog.len()
        );
    }
    println!("{} C3D files read", files.len());
}
