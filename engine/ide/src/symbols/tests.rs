use super::*;
use crate::navigation::fixture::{analyse, file};
use anyscript_model::analysis::Analysis;

const MODEL: &str = r#"
//- /main.any
Main = {
  AnyFolder ArmModel = {
    #include "Segs.any"
    AnyFolder Jnts = {
      AnyRevoluteJoint Elbow = {
        Axis = z;
        AnyRefNode &Node = ..Segs.UpperArm.ElbowNode;
        AnyRefNode &Other = ..Segs.UpperArm.ShoulderNode;
      };
    };
    Segs.UpperArm = { AnyVar Extra = 1; };
  };
  AnyBodyStudy Study = { AnyFolder &Model = .ArmModel; };
};
//- /Segs.any
#class_template Marker(POS) {
  AnyRefNode Node = { sRel = POS; };
};
AnyFolder Segs = {
  AnySeg UpperArm = {
    Mass = 1; Jii = {1, 1, 1};
    AnyRefNode ElbowNode = {};
    AnyRefNode ShoulderNode = {};
  };
  Marker Hand(POS = {0, 0, 0});
};
"#;

fn model() -> Analysis {
    let analysis = analyse(MODEL);
    assert_eq!(analysis.error_count(), 0, "{:#?}", analysis.diagnostics);
    analysis
}

fn render(
    symbols: &[Symbol],
    text: &str,
    lines: &anyscript_syntax::text::LineIndex,
    depth: usize,
    out: &mut String,
) {
    for symbol in symbols {
        let first = lines.line_col(symbol.range.start).line;
        let last = lines.line_col(symbol.range.end).line;
        out.push_str(&format!(
            "{}{} [{}] {:?} lines {first}-{last} selects {:?}\n",
            "  ".repeat(depth),
            symbol.name,
            symbol.detail,
            symbol.kind,
            &text[symbol.selection_range.clone()]
        ));
        render(&symbol.children, text, lines, depth + 1, out);
    }
}

fn outline(analysis: &Analysis, path: &str) -> String {
    let id = file(analysis, path);
    let source = analysis.file(id);
    let mut out = String::new();
    render(
        &document_symbols(analysis, id),
        &source.text,
        &source.lines,
        0,
        &mut out,
    );
    out
}

#[test]
fn the_outline_is_the_model_tree_of_the_file() {
    let analysis = model();
    insta::assert_snapshot!(
        "outline",
        format!(
            "/main.any\n{}\n/Segs.any\n{}",
            outline(&analysis, "/main.any"),
            outline(&analysis, "/Segs.any")
        )
    );
}

#[test]
fn the_outline_from_the_file_parse_alone() {
    let analysis = model();
    let source = analysis.file(file(&analysis, "/Segs.any"));
    let tree = anyscript_syntax::parse::parse(&source.text);
    let mut out = String::new();
    render(
        &syntax_symbols(&tree, &source.text),
        &source.text,
        &source.lines,
        0,
        &mut out,
    );
    insta::assert_snapshot!("syntax_outline", out);
}

#[test]
fn workspace_symbols_match_the_letters_in_order() {
    let analysis = model();
    let found: Vec<String> = workspace_symbols(&analysis, "node", 10)
        .iter()
        .map(|s| format!("{} in {} ({:?})", s.name, s.container, s.kind))
        .collect();
    insta::assert_snapshot!("workspace", found.join("\n"));
}

#[test]
fn the_model_tree_holds_every_object_with_its_declaration() {
    let analysis = model();
    fn walk(analysis: &Analysis, node: &ModelNode, depth: usize, out: &mut String) {
        let place = node.location.as_ref().map_or("-".to_owned(), |l| {
            let source = analysis.file(l.file);
            format!(
                "{}:{}",
                source.path,
                source.lines.line_col(l.range.start).line
            )
        });
        let target = node
            .target
            .as_ref()
            .map_or(String::new(), |t| format!(" -> {t}"));
        out.push_str(&format!(
            "{}{} [{}] {:?} {} at {place}{target}\n",
            "  ".repeat(depth),
            node.name,
            node.class,
            node.kind,
            node.absolute_name
        ));
        for child in &node.children {
            walk(analysis, child, depth + 1, out);
        }
    }
    let mut out = String::new();
    walk(&analysis, &model_tree(&analysis), 0, &mut out);
    insta::assert_snapshot!("model_tree", out);
}
