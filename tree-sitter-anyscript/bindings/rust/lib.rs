//! AnyScript language support for the [tree-sitter] parsing library: the generated parser and the
//! grammar's queries, as constants. This crate holds no analysis: it only parses one file at a
//! time, without preprocessing; the `engine` crate builds on it.
//!
//! Use the [`LANGUAGE`] constant to give a tree-sitter [`Parser`] the AnyScript language:
//!
//! ```
//! let code = "Main = { AnyVar x = 1.0; };";
//! let mut parser = tree_sitter::Parser::new();
//! parser
//!     .set_language(&tree_sitter_anyscript::LANGUAGE.into())
//!     .expect("the grammar's ABI matches the tree-sitter library");
//! let tree = parser.parse(code, None).expect("a parser with a language always returns a tree");
//! assert!(!tree.root_node().has_error());
//! ```
//!
//! [`Parser`]: https://docs.rs/tree-sitter/0.27/tree_sitter/struct.Parser.html
//! [tree-sitter]: https://tree-sitter.github.io/

use tree_sitter_language::LanguageFn;

unsafe extern "C" {
    fn tree_sitter_anyscript() -> *const ();
}

/// The tree-sitter [`LanguageFn`] for AnyScript; convert it with `.into()` to a
/// `tree_sitter::Language`.
pub const LANGUAGE: LanguageFn = unsafe { LanguageFn::from_raw(tree_sitter_anyscript) };

/// The content of the [`node-types.json`] file for this grammar: every node kind, its fields
/// and its possible children.
///
/// [`node-types.json`]: https://tree-sitter.github.io/tree-sitter/using-parsers/6-static-node-types
pub const NODE_TYPES: &str = include_str!("../../src/node-types.json");

/// The syntax highlighting query (`queries/highlights.scm`), in the capture names of
/// tree-sitter's highlighting convention (`@keyword`, `@type`, `@comment`, ...).
pub const HIGHLIGHTS_QUERY: &str = include_str!("../../queries/highlights.scm");

/// The local-scope query (`queries/locals.scm`): `@local.scope`, `@local.definition` and
/// `@local.reference` captures, used by highlighters to colour references like their definition.
pub const LOCALS_QUERY: &str = include_str!("../../queries/locals.scm");

/// The symbol tagging query (`queries/tags.scm`): `@definition.*` and `@reference.*` captures
/// with `@name`, for outlines and code navigation.
pub const TAGS_QUERY: &str = include_str!("../../queries/tags.scm");

/// The folding query (`queries/folds.scm`): `@fold` captures on the nodes an editor may fold.
pub const FOLDS_QUERY: &str = include_str!("../../queries/folds.scm");

/// The indentation query (`queries/indents.scm`): `@indent`, `@outdent`/`@end` style captures
/// in the convention of editors that read tree-sitter indent queries.
pub const INDENTS_QUERY: &str = include_str!("../../queries/indents.scm");

#[cfg(test)]
mod tests {
    use super::*;

    fn language() -> tree_sitter::Language {
        LANGUAGE.into()
    }

    #[test]
    fn language_loads_into_a_parser() {
        let mut parser = tree_sitter::Parser::new();
        parser
            .set_language(&language())
            .expect("the grammar's ABI matches the tree-sitter library");
        let tree = parser
            .parse("AnyVar x = 1;", None)
            .expect("a parser with a language always returns a tree");
        assert_eq!(tree.root_node().end_byte(), "AnyVar x = 1;".len());
        assert!(language().abi_version() >= tree_sitter::MIN_COMPATIBLE_LANGUAGE_VERSION);
    }

    #[test]
    fn node_types_is_json_array() {
        assert!(NODE_TYPES.trim_start().starts_with('['));
    }

    #[test]
    fn every_query_compiles() {
        let language = language();
        for (name, source) in [
            ("highlights", HIGHLIGHTS_QUERY),
            ("locals", LOCALS_QUERY),
            ("tags", TAGS_QUERY),
            ("folds", FOLDS_QUERY),
            ("indents", INDENTS_QUERY),
        ] {
            if let Err(error) = tree_sitter::Query::new(&language, source) {
                panic!("queries/{name}.scm does not compile: {error}");
            }
        }
    }
}
