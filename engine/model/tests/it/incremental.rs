//! The incremental re-analysis (`analyze_after`) must give exactly what a fresh analysis gives.
//! Random edits (seeded, so a failure repeats) are applied one after the other to a model we
//! wrote, each re-analysis starting from the previous re-analysis, so that a wrong patch would
//! also spoil every later step; after each edit the two analyses are compared part by part.
//!
//! With `ANYSCRIPT_CORPUS` set, the same is done on AMMR's StandingModel
//! (`INCREMENTAL_CORPUS_EDITS` edits, 6 unless set; a release build makes it quick).

use std::collections::BTreeMap;
use std::path::Path;

use anyscript_model::analysis::{Analysis, AnalysisOptions, Reuse, analyze, analyze_after, merged};
use anyscript_model::catalog::catalog;
use anyscript_model::check::check;
use anyscript_model::model::Model;
use anyscript_syntax::source::{FileProvider, MemoryFiles, normalize_path};

const MODEL: &str = r#"//- /m/main.any
#include "setup.any"
Main = {
  #include "body/segs.any"
  #include "body/joints.any"
  AnyFolder Params = {
    AnyVar Scale = 1.5;   // read by the segments
    AnyVar Half = Scale / 2;
    AnyVector V = {1, 2, 3} * Scale;
    AnyVar Quarter = Half / 2;
  };
  Model.Segs.Upper.Mass = Main.Params.Scale * 2;
  NodeTemplate Extra(SEG = Model.Segs.Fore) = {};
  AnyFolder Right = {
    #include "body/side.any"
  };
  AnyFolder Left = {
    #include "body/side.any"
    Hand.Mass = 0.4;
  };
};
//- /m/setup.any
#define LENGTH 0.3
#path BODY_DIR "body"
#class_template NodeTemplate (SEG) {
  AnyRefNode Tip = { sRel = {0.1, 0, 0}; };
  AnyVar OnSeg = SEG.Mass;
};
//- /m/body/segs.any
AnyFolder Model = {
  AnyFixedRefFrame Ground = {
    AnyRefNode Shoulder = { sRel = {0, 0, 0}; };
  };
  AnyFolder Segs = {
    /// The upper arm.
    AnySeg Upper = {
      Mass = 2; Jii = {0.01, 0.1, 0.1} * ..Params_Missing_Is_Fine_Later;
      AnyRefNode Elbow = { sRel = {LENGTH, 0, 0}; };
      AnyRefNode Mid = { sRel = {0.15, 0.01 , 0}; };
    };
    AnySeg Fore = {
      Mass = 1.5 * Main.Params.Half;
      Jii = {0.01, 0.1, 0.1};
      AnyRefNode Palm = { sRel = {0.25, 0, 0}; };
      AnyVar Ratio = .Mass / 3;
    };
  };
#if 0
  This is not AnyScript { at all
#else
  AnyVar Active = 1;
#endif
};
//- /m/body/side.any
// Included once per side.
AnySeg Hand = {
  Mass = 0.5 * ..Params.Scale;
  Jii = {0.001, 0.001, 0.001};
  AnyVar Width = 0.08;
  AnyRefNode Tip = { sRel = {.Width, 0, 0}; };
};
AnyVar HandMass = Hand.Mass + 0;
//- /m/body/joints.any
AnyFolder Joints = {
  AnyRevoluteJoint Shoulder = {
    Axis = z;
    AnyRefFrame &Ground = ..Model.Ground.Shoulder;
    AnyRefFrame &Seg = ..Model.Segs.Upper;
  };
  AnyRevoluteJoint Elbow = {
    Axis = z;
    AnyRefFrame &A = ..Model.Segs.Upper.Elbow;
    AnyRefFrame &B = ..Model.Segs.Fore;
  };
  AnyVar Sum = Main.Params.Quarter + Main.Params.V[1];
};
"#;

/// The files of [`MODEL`], by path.
fn fixture_files() -> BTreeMap<String, String> {
    let mut files = BTreeMap::new();
    for part in MODEL.split("//- ").filter(|part| !part.is_empty()) {
        let (path, text) = part.split_once('\n').expect("a path line");
        files.insert(path.trim().to_owned(), text.to_owned());
    }
    files
}

/// A small deterministic generator (xorshift), so a failing edit can be replayed.
struct Random(u64);

impl Random {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// One random edit of `text`: mostly the small edits of typing (a digit, a letter, a space, an
/// operator, a deleted character), sometimes the ones that change structure.
fn random_edit(text: &str, random: &mut Random) -> String {
    let mut at = random.below(text.len() + 1);
    while !text.is_char_boundary(at) {
        at -= 1;
    }
    let pieces = [
        "1", "7", "x", "e", " ", ".", "+", "*", "-", "0.", "a", "Mass", "\n", ";", "{", "}", "//",
        "#", "(", ")", ",", "LENGTH", "Scale", "\"", "§",
    ];
    let mut out = text.to_owned();
    match random.below(10) {
        // Replace a digit by another: the most common edit of a value.
        0..=2 => {
            let digits: Vec<usize> = text
                .char_indices()
                .filter(|(_, c)| c.is_ascii_digit())
                .map(|(i, _)| i)
                .collect();
            if let Some(&i) = digits.get(random.below(digits.len())) {
                let new = char::from(b'0' + random.below(10) as u8);
                out.replace_range(i..i + 1, &new.to_string());
            }
        }
        3..=6 => out.insert_str(at, pieces[random.below(pieces.len())]),
        _ => {
            let mut end = (at + 1 + random.below(3)).min(text.len());
            while !text.is_char_boundary(end) {
                end += 1;
            }
            out.replace_range(at..end, "");
        }
    }
    out
}

/// The first node (kind and range) where two trees differ, in document order.
fn first_tree_difference(a: &tree_sitter::Tree, b: &tree_sitter::Tree) -> Option<String> {
    let mut left = a.walk();
    let mut right = b.walk();
    loop {
        let (l, r) = (left.node(), right.node());
        if l.kind() != r.kind() || l.byte_range() != r.byte_range() {
            return Some(format!(
                "{} {:?} vs {} {:?}",
                l.kind(),
                l.byte_range(),
                r.kind(),
                r.byte_range()
            ));
        }
        let (down_l, down_r) = (left.goto_first_child(), right.goto_first_child());
        if down_l != down_r {
            return Some(format!("children of {} {:?}", l.kind(), l.byte_range()));
        }
        if down_l {
            continue;
        }
        loop {
            let (next_l, next_r) = (left.goto_next_sibling(), right.goto_next_sibling());
            if next_l != next_r {
                return Some(format!("siblings after {} {:?}", l.kind(), l.byte_range()));
            }
            if next_l {
                break;
            }
            let (up_l, up_r) = (left.goto_parent(), right.goto_parent());
            if !up_l || !up_r {
                return None;
            }
        }
    }
}

/// One digit of `text` replaced by another.
fn change_a_digit(text: &str, random: &mut Random) -> String {
    let digits: Vec<usize> = text
        .char_indices()
        .filter(|(_, c)| c.is_ascii_digit())
        .map(|(i, _)| i)
        .collect();
    let mut out = text.to_owned();
    if let Some(&i) = digits.get(random.below(digits.len())) {
        let old = text.as_bytes()[i];
        let new = if old == b'9' {
            '1'
        } else {
            char::from(old + 1)
        };
        out.replace_range(i..i + 1, &new.to_string());
    }
    out
}

/// The differences between two analyses of the same files, as readable lines.
pub(crate) fn differences(incremental: &Analysis, fresh: &Analysis) -> Vec<String> {
    let mut out = Vec::new();
    if incremental.unit.text != fresh.unit.text {
        out.push("unit text differs".to_owned());
    }
    if incremental.unit.map.entries() != fresh.unit.map.entries() {
        out.push("source map differs".to_owned());
    }
    if incremental.unit.inactive != fresh.unit.inactive {
        out.push("inactive ranges differ".to_owned());
    }
    if incremental.unit.includes != fresh.unit.includes {
        out.push("includes differ".to_owned());
    }
    if incremental.unit.macros != fresh.unit.macros {
        out.push("macros differ".to_owned());
    }
    if incremental.unit.expansions != fresh.unit.expansions {
        out.push("expansions differ".to_owned());
    }
    if let Some(at) = first_tree_difference(&incremental.tree, &fresh.tree) {
        out.push(format!("unit tree differs: {at}"));
    }
    if incremental.model.objects() != fresh.model.objects() {
        let first = incremental
            .model
            .objects()
            .iter()
            .zip(fresh.model.objects())
            .position(|(a, b)| a != b);
        out.push(format!(
            "model objects differ (first at {first:?}: {:?} vs {:?})",
            first.map(|i| &incremental.model.objects()[i]),
            first.map(|i| &fresh.model.objects()[i])
        ));
    }
    if incremental.data_files != fresh.data_files {
        out.push("data files differ".to_owned());
    }
    if incremental.model.findings != fresh.model.findings {
        out.push("model findings differ".to_owned());
    }
    if incremental.diagnostics != fresh.diagnostics {
        out.push(format!(
            "diagnostics differ:\n  incremental {:#?}\n  fresh {:#?}",
            incremental.diagnostics, fresh.diagnostics
        ));
    }
    for (a, b) in incremental.unit.files.iter().zip(&fresh.unit.files) {
        if a.path != b.path || a.text != b.text || a.lines != b.lines {
            out.push(format!("file {} differs", a.path));
        }
    }
    out
}

/// Applies `edits` random edits one after the other, each to a random file of `files` picked
/// among `editable`, comparing the incremental re-analysis with a fresh one every time.
fn edit_and_compare(
    files: &mut BTreeMap<String, String>,
    editable: &[String],
    main: &str,
    options: &AnalysisOptions,
    edits: usize,
    seed: u64,
    edit: fn(&str, &mut Random) -> String,
) -> BTreeMap<Reuse, usize> {
    let mut tally = BTreeMap::new();
    let provider = |files: &BTreeMap<String, String>| {
        let mut memory = MemoryFiles::new();
        for (path, text) in files {
            memory.insert(path, text);
        }
        memory
    };
    let mut random = Random(seed);
    let mut previous = analyze(&provider(files), main, options);
    for step in 0..edits {
        let path = &editable[random.below(editable.len())];
        let before = files[path].clone();
        let after = edit(&before, &mut random);
        files.insert(path.clone(), after.clone());
        let memory = provider(files);
        let incremental = analyze_after(&memory, main, options, Some(&previous));
        let fresh = analyze(&memory, main, options);
        let mut problems = differences(&incremental, &fresh);
        if incremental.tree.root_node().has_error() || fresh.tree.root_node().has_error() {
            // Tree-sitter recovers from a syntax error by what it reuses, so a re-parse of
            // broken text may place the error unlike a fresh parse (both are valid readings).
            // Then the model and checks must be what the re-parsed tree gives.
            problems.retain(|problem| {
                problem.starts_with("unit text")
                    || problem.starts_with("source map")
                    || problem.starts_with("inactive")
                    || problem.starts_with("includes")
                    || problem.starts_with("macros")
                    || problem.starts_with("expansions")
                    || problem.starts_with("file ")
            });
            let model = Model::build(&incremental.tree, &incremental.unit.text, catalog());
            if model.objects() != incremental.model.objects()
                || model.findings != incremental.model.findings
            {
                problems.push("model differs from the model of the re-parsed tree".to_owned());
            }
            let checks = check(&incremental.unit, &incremental.tree, &model, catalog());
            let diagnostics = merged(&incremental.unit, checks, Vec::new());
            if diagnostics != incremental.diagnostics {
                problems.push(format!("diagnostics differ from the checks of the re-parsed tree:\n  incremental {:#?}\n  checks {diagnostics:#?}", incremental.diagnostics));
            }
        }
        assert!(
            problems.is_empty(),
            "edit {step} (seed {seed}) of {path}:\n--- before\n{before}\n--- after\n{after}\n{}",
            problems.join("\n")
        );
        *tally.entry(incremental.reuse()).or_insert(0) += 1;
        previous = incremental;
    }
    tally
}

#[test]
fn random_edits_give_what_a_fresh_analysis_gives() {
    let files = fixture_files();
    let editable: Vec<String> = files.keys().cloned().collect();
    let options = AnalysisOptions::default();
    let mut tally: BTreeMap<Reuse, usize> = BTreeMap::new();
    for seed in 1..=12u64 {
        let mut files = files.clone();
        let counts = edit_and_compare(
            &mut files,
            &editable,
            "/m/main.any",
            &options,
            60,
            seed * 7919,
            random_edit,
        );
        for (reuse, count) in counts {
            *tally.entry(reuse).or_insert(0) += count;
        }
    }
    eprintln!("re-analyses by reuse: {tally:?}");
    // The edits are random, so every way of reusing the previous analysis must have been
    // taken, and compared, many times.
    for reuse in [
        Reuse::Full,
        Reuse::PatchedUnit,
        Reuse::PatchedValue,
        Reuse::UnitUnchanged,
    ] {
        assert!(
            tally.get(&reuse).copied().unwrap_or(0) >= 10,
            "{reuse:?} taken too rarely: {tally:?}"
        );
    }
}

#[test]
fn a_value_edit_is_patched_and_matches_a_fresh_analysis() {
    // The common case, spelled out: one number of one value changes.
    let files = fixture_files();
    let options = AnalysisOptions::default();
    let mut memory = MemoryFiles::new();
    for (path, text) in &files {
        memory.insert(path, text);
    }
    let first = analyze(&memory, "/m/main.any", &options);
    let edited = files["/m/main.any"].replace("Scale = 1.5;", "Scale = 0;");
    memory.insert("/m/main.any", &edited);
    let again = analyze_after(&memory, "/m/main.any", &options, Some(&first));
    let fresh = analyze(&memory, "/m/main.any", &options);
    assert_eq!(again.reuse(), Reuse::PatchedValue);
    assert_eq!(differences(&again, &fresh), Vec::<String>::new());
    // A comment edit leaves the unit as it is.
    // In a file included twice, both copies change.
    let side = files["/m/body/side.any"].replace("Width = 0.08", "Width = 0.09");
    memory.insert("/m/body/side.any", &side);
    let twice = analyze_after(&memory, "/m/main.any", &options, Some(&again));
    assert_eq!(twice.reuse(), Reuse::PatchedValue);
    assert_eq!(
        differences(&twice, &analyze(&memory, "/m/main.any", &options)),
        Vec::<String>::new()
    );
    // A message made fatal by a value edit stops the checks, as a fresh analysis does.
    let warned = files["/m/main.any"].replace(
        "  AnyFolder Params = {",
        "  AnyMessage Note = { TriggerPreProcess = On; Type = MSG_Warning; Message = \"x\"; };\n  AnyFolder Params = {",
    );
    memory.insert("/m/main.any", &warned);
    let noted = analyze_after(&memory, "/m/main.any", &options, Some(&twice));
    memory.insert(
        "/m/main.any",
        &warned.replace("MSG_Warning", "MSG_ErrorFatal"),
    );
    let fatal = analyze_after(&memory, "/m/main.any", &options, Some(&noted));
    let fresh = analyze(&memory, "/m/main.any", &options);
    assert_eq!(differences(&fatal, &fresh), Vec::<String>::new());
    assert!(fresh.diagnostics.iter().any(|d| d.code == "fatal-message"));
    memory.insert("/m/main.any", &edited);
    let commented = edited.replace("// read by the segments", "// read by both segments");
    memory.insert("/m/main.any", &commented);
    let third = analyze_after(&memory, "/m/main.any", &options, Some(&twice));
    assert_eq!(third.reuse(), Reuse::UnitUnchanged);
    assert_eq!(
        differences(&third, &analyze(&memory, "/m/main.any", &options)),
        Vec::<String>::new()
    );
}

#[test]
fn an_edit_in_a_branch_off_in_one_inclusion_and_on_in_the_other_matches_a_fresh_analysis() {
    // AMMR's arm files are included once per side and test the side: a branch is inactive in
    // one inclusion and active in the other, so an edit in it changes the unit.
    let side = "AnyFolder Joint = {\n  #if SIDE == 1\n  AnyVar Tilt = 180;\n  #else\n  AnyVar Tilt = 90;\n  #endif\n};\n";
    let main = "Main = {\n  AnyFolder Left = {\n    #define SIDE 1\n    #include \"side.any\"\n    #undef SIDE\n  };\n  AnyFolder Right = {\n    #define SIDE 2\n    #include \"side.any\"\n    #undef SIDE\n  };\n};\n";
    let options = AnalysisOptions::default();
    let mut memory = MemoryFiles::new();
    memory.insert("/t/main.any", main);
    memory.insert("/t/side.any", side);
    let first = analyze(&memory, "/t/main.any", &options);
    assert_eq!(first.diagnostics, Vec::new(), "{:#?}", first.diagnostics);
    let mut previous = first;
    // One edit in each branch: each branch is active in one inclusion only.
    for (old, new) in [("= 180;", "= 190;"), ("= 90;", "= 91;")] {
        let text = memory
            .read("/t/side.any")
            .expect("side.any")
            .replace(old, new);
        memory.insert("/t/side.any", &text);
        let again = analyze_after(&memory, "/t/main.any", &options, Some(&previous));
        let fresh = analyze(&memory, "/t/main.any", &options);
        assert_eq!(differences(&again, &fresh), Vec::<String>::new(), "{new}");
        previous = again;
    }
}

#[test]
fn digits_typed_one_after_another_move_the_values_after_them() {
    // Each digit typed moves every value after it without copying it (the move is kept beside
    // the shared expression): the moves add up over the edits, and a value that reports an
    // error after them must report it where a fresh analysis does.
    let files = fixture_files();
    let options = AnalysisOptions::default();
    let mut memory = MemoryFiles::new();
    for (path, text) in &files {
        memory.insert(path, text);
    }
    let broken = files["/m/main.any"].replace(
        "AnyVar Quarter = Half / 2;",
        "AnyVar Quarter = Half / 2 + Nowhere.x;",
    );
    memory.insert("/m/main.any", &broken);
    let mut previous = analyze(&memory, "/m/main.any", &options);
    assert!(previous.error_count() > 0, "{:?}", previous.diagnostics);
    let mut text = broken;
    for typed in ["1", "2", "", "3"] {
        // Typed after the `1` of `Scale = 1.5`; the empty step deletes the digit typed last.
        let at = text.find("Scale = 1").expect("the value") + "Scale = 1".len();
        if typed.is_empty() {
            text.remove(at);
        } else {
            text.insert_str(at, typed);
        }
        memory.insert("/m/main.any", &text);
        let again = analyze_after(&memory, "/m/main.any", &options, Some(&previous));
        let fresh = analyze(&memory, "/m/main.any", &options);
        assert_eq!(again.reuse(), Reuse::PatchedValue, "{text}");
        assert_eq!(differences(&again, &fresh), Vec::<String>::new(), "{text}");
        previous = again;
    }
}

#[test]
fn a_long_run_of_comment_edits_then_a_value_edit_matches_a_fresh_analysis() {
    // Comment edits keep their moves beside the shared source map until there are too many,
    // then apply them; a value edit afterwards copies the map through the kept moves. Two
    // files take turns, one of them included twice.
    let files = fixture_files();
    let options = AnalysisOptions::default();
    let mut memory = MemoryFiles::new();
    for (path, text) in &files {
        memory.insert(path, text);
    }
    let mut texts = files.clone();
    let mut previous = analyze(&memory, "/m/main.any", &options);
    for step in 0..80 {
        let path = if step % 3 == 0 {
            "/m/body/side.any"
        } else {
            "/m/main.any"
        };
        let text = texts.get_mut(path).expect("a file of the fixture");
        // A character typed at the start of the file, in a comment of its own line.
        text.insert_str(0, &format!("// {step}\n"));
        memory.insert(path, text);
        let again = analyze_after(&memory, "/m/main.any", &options, Some(&previous));
        assert_eq!(again.reuse(), Reuse::UnitUnchanged, "step {step}");
        assert_eq!(
            differences(&again, &analyze(&memory, "/m/main.any", &options)),
            Vec::<String>::new(),
            "step {step}"
        );
        previous = again;
    }
    let edited = texts["/m/main.any"].replace("Scale = 1.5;", "Scale = 12.5;");
    memory.insert("/m/main.any", &edited);
    let again = analyze_after(&memory, "/m/main.any", &options, Some(&previous));
    assert_eq!(again.reuse(), Reuse::PatchedValue);
    assert_eq!(
        differences(&again, &analyze(&memory, "/m/main.any", &options)),
        Vec::<String>::new()
    );
}

/// Every file below `root`, read from disk.
fn read_tree(root: &Path, files: &mut BTreeMap<String, String>) {
    let Ok(entries) = std::fs::read_dir(root) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_dir() {
            read_tree(&path, files);
        } else if path
            .extension()
            .is_some_and(|ext| ext.eq_ignore_ascii_case("any"))
            && let Ok(bytes) = std::fs::read(&path)
        {
            files.insert(
                normalize_path(&path.display().to_string()),
                anyscript_syntax::text::decode(&bytes),
            );
        }
    }
}

#[test]
fn random_edits_of_the_standing_model_give_what_a_fresh_analysis_gives() {
    let Some(corpus) = std::env::var_os("ANYSCRIPT_CORPUS") else {
        eprintln!("ANYSCRIPT_CORPUS is not set: skipping the StandingModel re-analysis check");
        return;
    };
    let ammr = Path::new(&corpus).join("AnyBody+ammr");
    let main = ammr.join("Application/Examples/StandingModel/StandingModel.Main.any");
    if !main.exists() {
        eprintln!("{} is absent: skipping", main.display());
        return;
    }
    let mut files = BTreeMap::new();
    read_tree(&ammr, &mut files);
    let options = AnalysisOptions::default();
    let main = normalize_path(&main.display().to_string());
    let first = analyze(
        &{
            let mut memory = MemoryFiles::new();
            for (path, text) in &files {
                memory.insert(path, text);
            }
            memory
        },
        &main,
        &options,
    );
    let editable: Vec<String> = first
        .unit
        .files
        .iter()
        .map(|file| file.path.clone())
        .filter(|path| path.contains("/Body/"))
        .collect();
    let edits = std::env::var("INCREMENTAL_CORPUS_EDITS")
        .ok()
        .and_then(|n| n.parse().ok())
        .unwrap_or(6);
    let tally = edit_and_compare(
        &mut files,
        &editable,
        &main,
        &options,
        edits,
        4242,
        random_edit,
    );
    eprintln!("StandingModel re-analyses by reuse: {tally:?}");
    // The keystroke that matters most: a digit of a value.
    let tally = edit_and_compare(
        &mut files,
        &editable,
        &main,
        &options,
        edits,
        77,
        change_a_digit,
    );
    eprintln!("StandingModel re-analyses after digit edits: {tally:?}");
}

/// Found by the re-analysis fuzz target: a main file whose name starts with `<` was taken for
/// a file the engine makes itself (`<define NAME>`), so its edits were never read and the
/// previous analysis stood.
#[test]
fn a_main_file_named_like_an_engine_made_one_is_read_again_after_an_edit() {
    let options = AnalysisOptions::default();
    for (before, after) in [
        ("", "#"),
        ("", "x"),
        ("Main = {};\n", "Main = {AnyVar a = 1;};\n"),
    ] {
        let mut memory = MemoryFiles::new();
        memory.insert("<M.any", before);
        let previous = analyze(&memory, "<M.any", &options);
        let mut memory = MemoryFiles::new();
        memory.insert("<M.any", after);
        let incremental = analyze_after(&memory, "<M.any", &options, Some(&previous));
        let fresh = analyze(&memory, "<M.any", &options);
        assert_eq!(
            incremental.unit.text, fresh.unit.text,
            "{before:?} -> {after:?}"
        );
        assert_eq!(
            differences(&incremental, &fresh),
            Vec::<String>::new(),
            "{before:?} -> {after:?}"
        );
    }
}
