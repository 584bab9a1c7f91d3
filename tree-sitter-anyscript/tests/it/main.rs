//! Tests of the grammar without the tree-sitter CLI, one binary: the corpus cases by the rules
//! of `tree-sitter test` (`corpus`) and the highlight assertions (`highlight`).

mod corpus;
mod highlight;
