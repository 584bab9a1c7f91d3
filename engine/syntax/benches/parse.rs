//! Parsing speed of the file parse on a body-model-sized file (about 1 MB), generated here from
//! a template of realistic AnyScript: nested folders, segments with arrays, reference nodes with
//! `sRel`, muscles with references, comments, `#include` and `#if` directives.
//!
//! - `parse/full`: a full parse, reported in bytes per second;
//! - `edit/reparse` vs `edit/full`: after changing one number in the middle of the file, an
//!   incremental re-parse reusing the old tree against a parse from scratch.
//!
//! Run with `cargo bench -p engine --bench parse`.

use std::fmt::Write as _;
use std::hint::black_box;
use std::time::Duration;

use anyscript_syntax::parse::{SyntaxParser, replace_edit, syntax_errors};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};

/// Size the generated file grows to, in bytes.
const TARGET_BYTES: usize = 1_000_000;

/// One body part: a folder with a segment, its nodes, a joint and muscles.
fn write_part(out: &mut String, i: usize) {
    let (side, sign) = if i.is_multiple_of(2) {
        ("Right", "1")
    } else {
        ("Left", "-1")
    };
    let mass = 1.5 + (i % 17) as f64 * 0.25;
    let _ = write!(
        out,
        r#"
// ---------------------------------------------------------------------------
// Body part {i} ({side} side). Generated for the parse benchmark.
// ---------------------------------------------------------------------------
#if BM_PART_{i} == 1
#include "Part{i}.Settings.any"
#endif

AnyFolder Part{i} = {{
  AnyVar Sign = {sign};
  /// The segment of this part.
  AnySeg Seg = {{
    Mass = {mass:.2};
    Jii = {{0.0123, 0.0456, 0.0789}}*{mass:.2};
    r0 = {{0.0{i}, -0.25, {sign}*0.1}};
    Axes0 = RotMat(-{i}*pi/180, z)*RotMat(0.5*pi, y);
    sCoM = {{0.0, 0.012, -0.003}};
    AnyRefNode Proximal = {{
      sRel = .Scale({{0.011, 0.020, ..Sign*-0.013}});
    }};
    AnyRefNode Distal = {{
      sRel = {{0.0, -0.31, 0.0}};
      ARel = RotMat(pi/2, x);
    }};
    AnyRefNode MusOrigin = {{ sRel = {{0.012, 0.104, -0.007}}; }};
    AnyRefNode MusInsertion = {{ sRel = {{-0.021, -0.212, 0.013}}; }};
    AnyRefNode ViaPoint = {{ sRel = {{0.005, -0.101, 0.009}}; }};
    AnyDrawSeg DrwSeg = {{ Opacity = 0.5; }};
  }};
  AnyRevoluteJoint Joint = {{
    Axis = z;
    AnyRefFrame &Parent = ..Part{parent}.Seg.Distal;
    AnyRefNode &Child = .Seg.Proximal;
  }};
  AnyKinEqSimpleDriver Driver = {{
    AnyRevoluteJoint &Jnt = .Joint;
    DriverPos = {{{i}*pi/180}};
    DriverVel = {{0.0}};
    Reaction.Type = {{Off}};
  }};
  AnyFolder Muscles = {{
    AnyMuscleModel Model = {{ F0 = {f0}; }};
    AnyMuscleViaPoint Flexor = {{
      AnyMuscleModel &Model = .Model;
      AnyRefNode &Org = ..Seg.MusOrigin;
      AnyRefNode &Via = ..Seg.ViaPoint;
      AnyRefNode &Ins = Main.Body.Part{parent}.Seg.MusInsertion;
      AnyDrawMuscle Drw = {{}};
    }};
    AnyMuscleViaPoint Extensor = {{
      AnyMuscleModel &Model = .Model;
      AnyRefNode &Org = ..Seg.MusInsertion;
      AnyRefNode &Ins = ..Seg.MusOrigin;
      AnyDrawMuscle Drw = {{ Bulging = 2; ColorScale = 1; MaxStress = 250000; }};
    }};
  }};
}};
"#,
        parent = i.saturating_sub(1),
        f0 = 200 + i % 300,
    );
}

/// A body-model-sized AnyScript file of at least `target` bytes.
fn generate(target: usize) -> String {
    let mut out = String::with_capacity(target + 4096);
    out.push_str("// Generated AnyScript for the parse benchmark.\n#include \"Settings.any\"\n\n");
    out.push_str("Main = {\nAnyFolder Body = {\n");
    let mut i = 0;
    while out.len() < target {
        write_part(&mut out, i);
        i += 1;
    }
    out.push_str("};\n};\n");
    out
}

fn benches(c: &mut Criterion) {
    let text = generate(TARGET_BYTES);
    let mut parser = SyntaxParser::new();
    let tree = parser.parse(&text);
    let errors = syntax_errors(&tree, &text);
    assert!(
        errors.is_empty(),
        "the generated file must parse cleanly; first errors: {:?}",
        &errors[..errors.len().min(3)]
    );

    let mut group = c.benchmark_group("parse");
    group.throughput(Throughput::Bytes(text.len() as u64));
    group.sample_size(20);
    group.measurement_time(Duration::from_secs(10));
    group.bench_function("full", |b| b.iter(|| parser.parse(black_box(&text))));
    group.finish();

    // Change one number in the middle: the `Mass` of the middle part.
    let at = text[text.len() / 2..]
        .find("Mass = ")
        .map(|offset| text.len() / 2 + offset + "Mass = ".len())
        .expect("the generated file has masses");
    let old_token_end = at + text[at..].find(';').expect("a mass ends with ';'");
    let replacement = "9.75";
    let edit = replace_edit(&text, at..old_token_end, replacement);
    let new_text = format!("{}{replacement}{}", &text[..at], &text[old_token_end..]);

    let mut group = c.benchmark_group("edit");
    group.throughput(Throughput::Bytes(new_text.len() as u64));
    group.sample_size(20);
    group.measurement_time(Duration::from_secs(10));
    group.bench_function("reparse", |b| {
        b.iter(|| parser.reparse(black_box(&new_text), &tree, &edit))
    });
    group.bench_function("full", |b| b.iter(|| parser.parse(black_box(&new_text))));
    group.finish();
}

criterion_group!(parse, benches);
criterion_main!(parse);
