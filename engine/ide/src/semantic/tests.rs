use super::*;
use crate::navigation::fixture::{analyse, file};

const MODEL: &str = r#"
//- /main.any
#define MASS 2
#path MODEL_DIR "Model"
Main = {
  #include "<MODEL_DIR>/Parts.any"
  Parts.P = 2;
  AnyFolder ArmModel = {
    AnySeg Seg = { Mass = MASS; Jii = {1, 1, 1}; AnyRefNode Node = {}; };
    AnyRefNode &Ref = Seg.Node;
    AnyVar E = Seg.Ekin + Ref.sRel[0] + sin(pi);
  };
};
//- /Model/Parts.any
AnyFolder Parts = { AnyVar P ??= 1; };
"#;

fn render(text: &str, tokens: &[SemanticToken]) -> String {
    let lines = anyscript_syntax::text::LineIndex::new(text);
    tokens
        .iter()
        .map(|token| {
            let position = lines.line_col(token.range.start);
            let names: Vec<&str> = modifiers::ALL
                .iter()
                .enumerate()
                .filter(|(bit, _)| token.modifiers & (1 << bit) != 0)
                .map(|(_, name)| *name)
                .collect();
            format!(
                "{}:{} {:?} {:?} {}",
                position.line,
                position.column,
                &text[token.range.clone()],
                token.ty,
                names.join(" ")
            )
        })
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn tokens_by_syntax_and_refined_by_the_model() {
    let analysis = analyse(MODEL);
    assert_eq!(analysis.error_count(), 0, "{:#?}", analysis.diagnostics);
    let main = file(&analysis, "/main.any");
    let text = &analysis.file(main).text;
    let tree = anyscript_syntax::parse::parse(text);
    let with_model = semantic_tokens(&tree, text, Some((&analysis, main)));
    let syntax_only = semantic_tokens(&tree, text, None);
    insta::assert_snapshot!(
        "tokens",
        format!(
            "with the model:\n{}\n\nfrom the file parse alone:\n{}",
            render(text, &with_model),
            render(text, &syntax_only)
        )
    );
}
