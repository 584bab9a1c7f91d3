//! The preprocessor over an include graph in a virtual file system: the input's files (see
//! `anyscript_fuzz::Files`), preprocessed from the first. The unit's source map must point
//! inside the files and the unit, in order, and every diagnostic inside its file.
#![no_main]

use anyscript_fuzz::Files;
use engine::preprocess::preprocess;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let files = Files::from_bytes(data);
    anyscript_fuzz::on_big_stack(|| check(&files));
});

fn check(files: &Files) {
    let memory = files.memory();
    let options = files.options();
    let unit = preprocess(&memory, &files.main_path(), &options.preprocess);
    let mut previous_end = 0usize;
    for entry in unit.map.iter() {
        let unit_start = entry.unit_start as usize;
        let unit_end = unit_start + entry.unit_len as usize;
        assert!(
            unit_start >= previous_end,
            "source map out of order: {entry:?}"
        );
        assert!(
            unit_end <= unit.text.len(),
            "source map past the unit: {entry:?}"
        );
        previous_end = unit_end;
        let file = unit.file(entry.file);
        let source_end = (entry.source_start + entry.source_len) as usize;
        assert!(
            source_end <= file.text.len(),
            "source map past {}: {entry:?}",
            file.path
        );
    }
    for diagnostic in &unit.diagnostics {
        let file = unit.file(diagnostic.file);
        assert!(diagnostic.range.start <= diagnostic.range.end);
        assert!(
            diagnostic.range.end <= file.text.len(),
            "{diagnostic:?} past {}",
            file.path
        );
    }
    // Every range of the unit maps back into a file.
    let len = unit.text.len();
    for (start, end) in [(0, len), (len / 3, len / 2), (len / 2, len / 2), (len, len)] {
        if let Some(location) = unit.source_location(start..end) {
            let file = unit.file(location.file);
            assert!(location.range.start <= location.range.end);
            assert!(
                location.range.end <= file.text.len(),
                "{location:?} past {}",
                file.path
            );
        }
    }
}
