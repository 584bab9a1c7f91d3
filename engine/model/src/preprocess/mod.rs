//! The preprocessor: from a main file to the *unit*, the model's whole token stream with every
//! `#include` spliced in, every conditional decided, every macro and class template expanded,
//! and a source map from each token back to the file and range it came from.
//!
//! AnyScript's preprocessor works on tokens, like C's, not on lines: `#include` may stand inside
//! a body or an array, `#if` may split a declaration head or an expression, a macro may expand
//! to half a statement. So the unit is made of tokens and printed as text for the unit parse
//! (the same grammar as the file parse); [`Unit::map`] takes any range of that text back to the
//! original files. Class templates are expanded here too, because their bodies hold `#if`s on
//! their parameters.
//!
//! The preprocessor reads files only through the [`FileProvider`]; it never fails, and reports
//! what is wrong as [`Diagnostic`]s.

mod condition;
pub use anyscript_syntax::lexer;
pub mod splice;

use std::collections::{HashMap, HashSet};
use std::ops::Range;
use std::rc::Rc;
use std::sync::Arc;

use anyscript_syntax::diagnostics::Diagnostic;
use anyscript_syntax::source::{
    FileId, FileProvider, SourceDb, SourceFile, file_name, is_absolute, join_path, parent_dir,
};
use condition::CondToken;
use lexer::{Token, TokenKind, hash_word, token_text, tokenize};

/// Settings of one preprocessor run: what the host (AnyBody's GUI, `AnyBodyCon -def/-p`, the
/// editor's settings) defines before the main file is read.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// `-D NAME[=VALUE]`: object-like macros; a bare name is defined as `1`, as in C.
    pub defines: Vec<(String, Option<String>)>,
    /// `-p NAME=DIR`: path macros. A relative directory is taken relative to the main file's
    /// directory. `ANYBODY_PATH_INSTALLDIR`, `ANYBODY_PATH_EXEDIR` and `ANYBODY_PATH_MYFILES`
    /// point outside the model; without a setting they stand for folders under `/AnyBody`,
    /// which do not exist, so includes through them report "Cannot open file".
    pub paths: Vec<(String, String)>,
    /// The AnyBody version `ANYBODY_V1`..`ANYBODY_V4` report.
    pub version: [u32; 4],
}

impl Default for Options {
    fn default() -> Self {
        Options {
            defines: Vec::new(),
            paths: Vec::new(),
            // AMMR 3.2 requires AnyBody 8.2 build 14433 or newer (AMMR.version.any): report a
            // current 8.2 build.
            version: [8, 2, 4, 20000],
        }
    }
}

/// Where a macro or template expansion came from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Expansion {
    /// The macro or class template that was expanded.
    pub name: String,
    /// Whether it was a class template (else a macro or template parameter).
    pub template: bool,
    /// File of the use that was expanded.
    pub file: FileId,
    /// Byte range of the use.
    pub range: Range<usize>,
    /// The expansion the use itself came from, if any.
    pub parent: Option<u32>,
}

/// One token of the unit text and where it came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MapEntry {
    /// Byte offset of the token in the unit text.
    pub unit_start: u32,
    /// Length of the token in the unit text.
    pub unit_len: u32,
    /// File the token's text came from.
    pub file: FileId,
    /// Byte offset of the token in that file.
    pub source_start: u32,
    /// Byte length of the token in that file.
    pub source_len: u32,
    /// Index into [`Unit::expansions`] if the token came from a macro or template, else
    /// [`NO_EXPANSION`].
    pub expansion: u32,
}

/// The `expansion` of a token that was written where it stands.
pub const NO_EXPANSION: u32 = u32::MAX;

/// Where a unit range comes from in the original files.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SourceLocation {
    /// The file.
    pub file: FileId,
    /// Byte range in the file.
    pub range: Range<usize>,
}

/// The map from unit text back to the original files: one entry per token, in unit order.
#[derive(Debug, Default, Clone)]
pub struct SourceMap {
    entries: Vec<MapEntry>,
}

impl SourceMap {
    /// Every entry, in unit order.
    pub fn entries(&self) -> &[MapEntry] {
        &self.entries
    }

    /// The entry of the token at or before `unit_offset`.
    pub fn entry_at(&self, unit_offset: usize) -> Option<&MapEntry> {
        let index = self
            .entries
            .partition_point(|entry| entry.unit_start as usize <= unit_offset);
        index.checked_sub(1).map(|index| &self.entries[index])
    }

    /// The index of the first entry that ends after `unit_offset`.
    fn first_entry_after(&self, unit_offset: usize) -> usize {
        self.entries
            .partition_point(|entry| (entry.unit_start + entry.unit_len) as usize <= unit_offset)
    }

    /// The entries of the tokens that overlap `range` of the unit text.
    pub fn entries_in(&self, range: Range<usize>) -> &[MapEntry] {
        let first = self.first_entry_after(range.start);
        let end = self
            .entries
            .partition_point(|entry| (entry.unit_start as usize) < range.end.max(range.start + 1));
        &self.entries[first.min(end)..end]
    }
}

/// An `#include` or `#import` that was processed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Include {
    /// The file that holds the directive.
    pub from: FileId,
    /// Byte range of the directive and its string in that file.
    pub range: Range<usize>,
    /// The path as written, without quotes.
    pub written: String,
    /// The path after `<MACRO>` expansion, joined to the including file's directory.
    pub resolved: String,
    /// The included file, or `None` if it could not be opened (or an `#import` already had it).
    pub to: Option<FileId>,
}

/// A `#define` seen in an active part of the model.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MacroInfo {
    /// Macro name.
    pub name: String,
    /// Parameter names of a function-like macro.
    pub params: Option<Vec<String>>,
    /// The replacement text, tokens joined by single spaces.
    pub body: String,
    /// File of the definition (`None` for a definition from the options).
    pub file: Option<FileId>,
    /// Byte range of the name in that file.
    pub range: Range<usize>,
}

/// A `#path` seen in an active part of the model (or a built-in one).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PathInfo {
    /// Path macro name.
    pub name: String,
    /// The normalised absolute path it stands for.
    pub value: String,
    /// File of the definition (`None` for built-ins and options).
    pub file: Option<FileId>,
    /// Byte range of the name in that file.
    pub range: Range<usize>,
}

/// A `#class_template` definition.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TemplateInfo {
    /// Template name.
    pub name: String,
    /// Parameter names, in order; `__CLASS__` included when the definition names it.
    pub params: Vec<String>,
    /// The class of an instance (`__CLASS__`), `AnyFolder` if the definition does not say.
    pub class: String,
    /// File of the definition.
    pub file: FileId,
    /// Byte range of the template's name in that file.
    pub range: Range<usize>,
}

/// The result of preprocessing one main file.
#[derive(Debug, Clone)]
pub struct Unit {
    /// Every file that was read, indexed by [`FileId`].
    pub files: Vec<SourceFile>,
    /// The main file.
    pub main: FileId,
    /// The preprocessed token stream, printed.
    pub text: String,
    /// From unit text back to the files.
    pub map: SourceMap,
    /// Macro and template expansions the map refers to.
    pub expansions: Vec<Expansion>,
    /// Every `#include` and `#import` processed, in order.
    pub includes: Vec<Include>,
    /// Every `#define` processed.
    pub macros: Vec<MacroInfo>,
    /// Every `#path` processed, built-ins first.
    pub paths: Vec<PathInfo>,
    /// Every `#class_template` defined.
    pub templates: Vec<TemplateInfo>,
    /// Ranges of files in inactive conditional branches.
    pub inactive: Vec<(FileId, Range<usize>)>,
    /// What went wrong.
    pub diagnostics: Vec<Diagnostic>,
    /// Files whose active code does not balance its braces, in file order. Files are fragments
    /// and may do this on purpose; the checks use it to place a brace error of the unit parse.
    pub unbalanced_braces: Vec<UnbalancedBraces>,
}

/// A file whose active code does not balance its braces (tokens written in the file, not
/// those a macro or class template expands to; a template instance's `{` counts).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UnbalancedBraces {
    /// The file.
    pub file: FileId,
    /// The first `}` that closes more than the file opened before it.
    pub extra_close: Option<Range<usize>>,
    /// How many `{` are still open at the end of the file.
    pub open_at_end: u32,
    /// The first `}` whose line is indented unlike the line of the `{` it closes by count,
    /// with that `{`: where the count and the layout part, which is where a brace is missing
    /// or too many in code laid out by its depth.
    pub misaligned: Option<(Range<usize>, Range<usize>)>,
}

/// The braces of one file as the preprocessor has seen them so far.
#[derive(Debug, Default)]
struct BraceCount {
    /// The open `{`, with the indentation of their lines.
    open: Vec<(usize, Range<usize>)>,
    /// Closed more than opened.
    below: u32,
    extra_close: Option<Range<usize>>,
    misaligned: Option<(Range<usize>, Range<usize>)>,
}

impl Unit {
    /// The file with id `id`.
    pub fn file(&self, id: FileId) -> &SourceFile {
        &self.files[id.0 as usize]
    }

    /// Finds a loaded file by its normalised path (exact spelling).
    pub fn file_by_path(&self, path: &str) -> Option<FileId> {
        self.files
            .iter()
            .position(|file| file.path == path)
            .map(|index| FileId(index as u32))
    }

    /// The path a file name written in the statement at `statement` (unit range) names,
    /// relative to the folder of the file the statement is written in, as AnyBody reads a
    /// `FileName`; with where the statement is written.
    pub fn path_beside(
        &self,
        statement: Range<usize>,
        name: &str,
    ) -> Option<(SourceLocation, String)> {
        let location = self.source_location(statement)?;
        let holder = &self.file(location.file).path;
        let path =
            anyscript_syntax::source::join_path(anyscript_syntax::source::parent_dir(holder), name);
        Some((location, path))
    }

    /// The place in the original files a range of the unit text stands for: the first token's
    /// file, from its start to the end of the last token of that file in the range. A token from
    /// a macro or template maps to the outermost use that produced it, in the file where the
    /// user wrote it.
    pub fn source_location(&self, range: Range<usize>) -> Option<SourceLocation> {
        let entries = self.map.entries_in(range.clone());
        let first = entries.first().or_else(|| self.map.entry_at(range.start))?;
        let (file, start, end) = self.written_range(first);
        let mut end = end;
        for entry in entries.iter().rev() {
            let (entry_file, entry_start, entry_end) = self.written_range(entry);
            if entry_file == file && entry_start >= start {
                end = end.max(entry_end);
                break;
            }
        }
        Some(SourceLocation {
            file,
            range: start..end,
        })
    }

    /// The written range of a token: its own, or for an expanded token the outermost use.
    fn written_range(&self, entry: &MapEntry) -> (FileId, usize, usize) {
        if entry.expansion == NO_EXPANSION {
            let start = entry.source_start as usize;
            return (entry.file, start, start + entry.source_len as usize);
        }
        let mut expansion = &self.expansions[entry.expansion as usize];
        while let Some(parent) = expansion.parent {
            expansion = &self.expansions[parent as usize];
        }
        (expansion.file, expansion.range.start, expansion.range.end)
    }

    /// The unit offsets at which the text of `file` at `offset` appears (a file included twice
    /// appears twice); only tokens written in the file, not expansions, count.
    pub fn unit_offsets(&self, file: FileId, offset: usize) -> Vec<usize> {
        self.map
            .entries()
            .iter()
            .filter(|entry| {
                entry.file == file
                    && entry.expansion == NO_EXPANSION
                    && (entry.source_start as usize) <= offset
                    && offset <= (entry.source_start + entry.source_len) as usize
            })
            .map(|entry| entry.unit_start as usize + (offset - entry.source_start as usize))
            .collect()
    }
}

/// Preprocesses the model whose main file is at `main_path` (normalised, absolute).
pub fn preprocess(provider: &dyn FileProvider, main_path: &str, options: &Options) -> Unit {
    let mut db = SourceDb::new(provider);
    let Some(main) = db.load(main_path) else {
        let main = db.add(main_path.to_owned(), Arc::from(""));
        let diagnostic = Diagnostic::error(
            main,
            0..0,
            "include-not-found",
            format!("Cannot open file : {main_path}"),
        );
        return Unit {
            files: db.into_files(),
            main,
            text: String::new(),
            map: SourceMap::default(),
            expansions: Vec::new(),
            includes: Vec::new(),
            macros: Vec::new(),
            paths: Vec::new(),
            templates: Vec::new(),
            inactive: Vec::new(),
            diagnostics: vec![diagnostic],
            unbalanced_braces: Vec::new(),
        };
    };
    let mut pre = Preprocessor::new(db, main, options);
    pre.run();
    pre.finish()
}

// ---------------------------------------------------------------------------------------------
// Internals.

/// Text of a processing token: a range of its file, or text made by the preprocessor (pasted,
/// stringified, a path value, text without `§`).
#[derive(Debug, Clone)]
enum TokText {
    Source,
    Owned(Rc<str>),
}

/// A token while it moves through the preprocessor.
#[derive(Debug, Clone)]
struct PTok {
    kind: TokenKind,
    text: TokText,
    file: FileId,
    start: u32,
    end: u32,
    space_before: bool,
    line_start: bool,
    expansion: u32,
    /// Set on tokens that must not be expanded again (already expanded template arguments).
    no_expand: bool,
}

#[derive(Debug)]
struct Macro {
    params: Option<Vec<String>>,
    body: Rc<Vec<PTok>>,
}

#[derive(Debug)]
struct Template {
    info_index: usize,
    params: Vec<TemplateParam>,
    body: Rc<Vec<PTok>>,
}

#[derive(Debug)]
struct TemplateParam {
    name: String,
    default: Option<Vec<PTok>>,
    /// For a typed reference parameter (`AnyRefFrame &BaseObject`), the type. Such a parameter
    /// is no text substitution: the instance gets a reference member `Type &Name = argument;`,
    /// and the argument is resolved from inside the instance (AMMR's templates rely on both).
    reference_type: Option<Vec<PTok>>,
}

enum FrameTokens {
    File(Rc<Vec<Token>>),
    Tokens(Rc<Vec<PTok>>),
}

struct Frame {
    tokens: FrameTokens,
    file: FileId,
    pos: usize,
    /// Conditional stack depth when a file frame was entered: a file must close what it opens.
    cond_base: usize,
    /// The macro this frame expands (not expanded again inside it).
    macro_name: Option<Rc<str>>,
    /// Template parameters bound while this frame is read.
    scope: Option<Rc<HashMap<String, Vec<PTok>>>>,
    /// Whether directives in this frame are processed (files and template bodies, not macro
    /// expansions).
    directives: bool,
    /// Expansion applied to the frame's tokens (for token vectors).
    expansion: u32,
}

impl Frame {
    fn len(&self) -> usize {
        match &self.tokens {
            FrameTokens::File(tokens) => tokens.len(),
            FrameTokens::Tokens(tokens) => tokens.len(),
        }
    }
}

#[derive(Debug, Clone)]
struct Cond {
    /// Whether the current branch is being read.
    active: bool,
    /// Whether some branch of this conditional was taken.
    taken: bool,
    /// Whether the enclosing code is active.
    parent_active: bool,
    seen_else: bool,
    file: FileId,
    range: Range<usize>,
}

/// Stop expanding when the unit gets this large (a runaway template or macro).
const MAX_UNIT_TOKENS: usize = 40_000_000;
const MAX_FRAME_DEPTH: usize = 400;

struct Preprocessor<'a> {
    db: SourceDb<'a>,
    main: FileId,
    frames: Vec<Frame>,
    /// Frames below this index belong to a caller that expands a token list.
    floor: usize,
    lexed: HashMap<FileId, Rc<Vec<Token>>>,
    macros: HashMap<String, Macro>,
    paths: HashMap<String, String>,
    templates: HashMap<String, Template>,
    conds: Vec<Cond>,
    imported: HashSet<FileId>,
    pending: std::collections::VecDeque<PTok>,
    force_space: bool,
    at_statement_start: bool,
    emitted_tokens: usize,
    template_depth: usize,
    text: String,
    map: Vec<MapEntry>,
    expansions: Vec<Expansion>,
    includes: Vec<Include>,
    macro_infos: Vec<MacroInfo>,
    path_infos: Vec<PathInfo>,
    template_infos: Vec<TemplateInfo>,
    inactive: Vec<(FileId, Range<usize>)>,
    diagnostics: Vec<Diagnostic>,
    gave_up: bool,
    /// Per file: the braces seen so far.
    braces: HashMap<FileId, BraceCount>,
}

fn owned(kind: TokenKind, text: &str, at: &PTok) -> PTok {
    PTok {
        kind,
        text: TokText::Owned(Rc::from(text)),
        space_before: true,
        line_start: false,
        no_expand: false,
        ..at.clone()
    }
}

fn is_conditional(word: &str) -> bool {
    matches!(
        word,
        "if" | "ifdef" | "ifndef" | "ifpathexists" | "ifnpathexists" | "else" | "elif" | "endif"
    )
}

impl<'a> Preprocessor<'a> {
    fn new(db: SourceDb<'a>, main: FileId, options: &Options) -> Self {
        let mut pre = Preprocessor {
            db,
            main,
            frames: Vec::new(),
            floor: 0,
            lexed: HashMap::new(),
            macros: HashMap::new(),
            paths: HashMap::new(),
            templates: HashMap::new(),
            conds: Vec::new(),
            imported: HashSet::new(),
            pending: Default::default(),
            force_space: false,
            at_statement_start: true,
            emitted_tokens: 0,
            template_depth: 0,
            text: String::new(),
            map: Vec::new(),
            expansions: Vec::new(),
            includes: Vec::new(),
            macro_infos: Vec::new(),
            path_infos: Vec::new(),
            template_infos: Vec::new(),
            inactive: Vec::new(),
            diagnostics: Vec::new(),
            braces: HashMap::new(),
            gave_up: false,
        };
        pre.define_builtins(options);
        pre
    }

    fn define_builtins(&mut self, options: &Options) {
        let main_path = self.db.file(self.main).path.clone();
        let main_dir = parent_dir(&main_path).to_owned();
        let main_name = file_name(&main_path).to_owned();
        let stem = main_name
            .rsplit_once('.')
            .map_or(main_name.as_str(), |(stem, _)| stem)
            .to_owned();
        let dir_name = file_name(&main_dir).to_owned();
        let builtin_paths = [
            ("ANYBODY_PATH_MAINFILEDIR", main_dir.clone()),
            ("ANYBODY_PATH_MAINFILE", main_path.clone()),
        ];
        for (name, value) in builtin_paths {
            self.define_path(name.to_owned(), value, None, 0..0);
        }
        let host_paths = [
            ("ANYBODY_PATH_INSTALLDIR", "/AnyBody/Install"),
            ("ANYBODY_PATH_EXEDIR", "/AnyBody/Install/bin"),
            ("ANYBODY_PATH_MYFILES", "/AnyBody/MyFiles"),
        ];
        for (name, value) in host_paths {
            if !options.paths.iter().any(|(given, _)| given == name) {
                self.define_path(name.to_owned(), value.to_owned(), None, 0..0);
            }
        }
        for (name, value) in &options.paths {
            let value = join_path(&main_dir, value);
            self.define_path(name.clone(), value, None, 0..0);
        }
        let quoted = |text: &str| format!("\"{text}\"");
        let mut builtin_defines = vec![
            ("ANYBODY_NAME_MAINFILE".to_owned(), quoted(&stem)),
            ("ANYBODY_FILENAME_MAINFILE".to_owned(), quoted(&main_name)),
            ("ANYBODY_NAME_MAINFILEDIR".to_owned(), quoted(&dir_name)),
        ];
        for (index, number) in options.version.iter().enumerate() {
            builtin_defines.push((format!("ANYBODY_V{}", index + 1), number.to_string()));
        }
        for (name, value) in &options.defines {
            builtin_defines.push((name.clone(), value.clone().unwrap_or_else(|| "1".into())));
        }
        for (name, value) in builtin_defines {
            self.define_from_text(&name, &value);
        }
    }

    /// Defines an object-like macro whose body is `value` (lexed in a file of its own).
    fn define_from_text(&mut self, name: &str, value: &str) {
        let file = self.db.add(format!("<define {name}>"), Arc::from(value));
        let tokens = tokenize(value);
        let body: Vec<PTok> = tokens.iter().map(|token| self.ptok(file, token)).collect();
        self.macro_infos.push(MacroInfo {
            name: name.to_owned(),
            params: None,
            body: value.to_owned(),
            file: None,
            range: 0..0,
        });
        self.macros.insert(
            name.to_owned(),
            Macro {
                params: None,
                body: Rc::new(body),
            },
        );
    }

    fn define_path(
        &mut self,
        name: String,
        value: String,
        file: Option<FileId>,
        range: Range<usize>,
    ) {
        self.path_infos.push(PathInfo {
            name: name.clone(),
            value: value.clone(),
            file,
            range,
        });
        self.paths.insert(name, value);
    }

    fn finish(self) -> Unit {
        Unit {
            files: self.db.into_files(),
            main: self.main,
            text: self.text,
            map: SourceMap { entries: self.map },
            expansions: self.expansions,
            includes: self.includes,
            macros: self.macro_infos,
            paths: self.path_infos,
            templates: self.template_infos,
            inactive: self.inactive,
            diagnostics: self.diagnostics,
            unbalanced_braces: {
                let mut files: Vec<UnbalancedBraces> = self
                    .braces
                    .into_iter()
                    .filter(|(_, count)| !count.open.is_empty() || count.below > 0)
                    .map(|(file, count)| UnbalancedBraces {
                        file,
                        extra_close: count.extra_close,
                        open_at_end: u32::try_from(count.open.len()).unwrap_or(u32::MAX),
                        misaligned: count.misaligned,
                    })
                    .collect();
                files.sort_by_key(|entry| entry.file);
                files
            },
        }
    }

    // ----------------------------------------------------------------------- tokens and text

    fn ptok(&self, file: FileId, token: &Token) -> PTok {
        let raw = token.raw(&self.db.file(file).text);
        let text = match token_text(raw) {
            std::borrow::Cow::Borrowed(_) => TokText::Source,
            std::borrow::Cow::Owned(text) => TokText::Owned(Rc::from(text.as_str())),
        };
        PTok {
            kind: token.kind,
            text,
            file,
            start: token.start,
            end: token.end,
            space_before: token.space_before,
            line_start: token.line_start,
            expansion: NO_EXPANSION,
            no_expand: false,
        }
    }

    fn text_of<'t>(&'t self, token: &'t PTok) -> &'t str {
        match &token.text {
            TokText::Source => self
                .db
                .file(token.file)
                .text
                .get(token.start as usize..token.end as usize)
                .unwrap_or(""),
            TokText::Owned(text) => text,
        }
    }

    fn range(token: &PTok) -> Range<usize> {
        token.start as usize..token.end as usize
    }

    fn lex_file(&mut self, file: FileId) -> Rc<Vec<Token>> {
        if let Some(tokens) = self.lexed.get(&file) {
            return tokens.clone();
        }
        let tokens = Rc::new(tokenize(&self.db.file(file).text));
        self.lexed.insert(file, tokens.clone());
        tokens
    }

    // ----------------------------------------------------------------------- frames

    fn push_file(&mut self, file: FileId) {
        let tokens = self.lex_file(file);
        self.frames.push(Frame {
            tokens: FrameTokens::File(tokens),
            file,
            pos: 0,
            cond_base: self.conds.len(),
            macro_name: None,
            scope: None,
            directives: true,
            expansion: NO_EXPANSION,
        });
        self.force_space = true;
    }

    fn push_tokens(&mut self, tokens: Vec<PTok>, directives: bool) {
        let file = tokens.first().map_or(self.main, |token| token.file);
        self.frames.push(Frame {
            tokens: FrameTokens::Tokens(Rc::new(tokens)),
            file,
            pos: 0,
            cond_base: self.conds.len(),
            macro_name: None,
            scope: None,
            directives,
            expansion: NO_EXPANSION,
        });
    }

    fn frame_token(&self, frame: &Frame, index: usize) -> Option<PTok> {
        match &frame.tokens {
            FrameTokens::File(tokens) => {
                tokens.get(index).map(|token| self.ptok(frame.file, token))
            }
            FrameTokens::Tokens(tokens) => tokens.get(index).cloned().map(|mut token| {
                if frame.expansion != NO_EXPANSION && token.expansion == NO_EXPANSION {
                    token.expansion = frame.expansion;
                }
                token
            }),
        }
    }

    /// The next token of the input, directives not processed. `None` at the end of the input
    /// (or of the token list being expanded).
    fn next_raw(&mut self) -> Option<PTok> {
        self.next_raw_from().map(|(token, _)| token)
    }

    /// Like [`Self::next_raw`], and also whether the frame the token came from processes
    /// directives (files and template bodies do, macro expansions do not).
    fn next_raw_from(&mut self) -> Option<(PTok, bool)> {
        loop {
            let depth = self.frames.len();
            let frame = self.frames.last()?;
            if frame.pos < frame.len() {
                let index = frame.pos;
                let directives = frame.directives;
                let token = self.frame_token(frame, index);
                if let Some(frame) = self.frames.last_mut() {
                    frame.pos += 1;
                }
                return token.map(|token| (token, directives));
            }
            if depth <= self.floor + 1 && self.floor > 0 {
                return None;
            }
            self.pop_frame();
        }
    }

    /// The token `next_raw` would return, without taking it, looking through exhausted frames.
    fn peek_raw(&self) -> Option<PTok> {
        for (depth, frame) in self.frames.iter().enumerate().rev() {
            if frame.pos < frame.len() {
                return self.frame_token(frame, frame.pos);
            }
            if depth < self.floor + 1 && self.floor > 0 {
                return None;
            }
        }
        None
    }

    fn pop_frame(&mut self) {
        let Some(frame) = self.frames.pop() else {
            return;
        };
        if matches!(frame.tokens, FrameTokens::File(_)) {
            // A file must close the conditionals it opens.
            while self.conds.len() > frame.cond_base {
                if let Some(cond) = self.conds.pop() {
                    self.diagnostics.push(Diagnostic::error(
                        cond.file,
                        cond.range,
                        "unterminated-conditional",
                        "#if without #endif: the conditional is still open at the end of the file",
                    ));
                }
            }
            self.force_space = true;
        }
        if matches!(frame.tokens, FrameTokens::Tokens(_)) && frame.scope.is_some() {
            self.template_depth = self.template_depth.saturating_sub(1);
        }
    }

    fn current_scope(&self) -> Option<&Rc<HashMap<String, Vec<PTok>>>> {
        self.frames
            .iter()
            .rev()
            .find_map(|frame| frame.scope.as_ref())
    }

    fn macro_disabled(&self, name: &str) -> bool {
        self.frames
            .iter()
            .any(|frame| frame.macro_name.as_deref() == Some(name))
    }

    fn active(&self) -> bool {
        self.conds.last().is_none_or(|cond| cond.active)
    }

    // ----------------------------------------------------------------------- directives

    /// The rest of the directive's line, from the frame the directive is in.
    fn rest_of_line(&mut self) -> Vec<PTok> {
        let mut tokens = Vec::new();
        while let Some(frame) = self.frames.last() {
            if frame.pos >= frame.len() {
                break;
            }
            let Some(token) = self.frame_token(frame, frame.pos) else {
                break;
            };
            if token.line_start {
                break;
            }
            if let Some(frame) = self.frames.last_mut() {
                frame.pos += 1;
            }
            tokens.push(token);
        }
        tokens
    }

    /// The next token of the directive's frame, if it is on the directive's line.
    fn directive_operand(&mut self) -> Option<PTok> {
        let frame = self.frames.last()?;
        let token = self.frame_token(frame, frame.pos)?;
        if token.line_start {
            return None;
        }
        if let Some(frame) = self.frames.last_mut() {
            frame.pos += 1;
        }
        Some(token)
    }

    /// The next token with directives processed and inactive branches skipped.
    fn next_active(&mut self) -> Option<PTok> {
        loop {
            if self.gave_up {
                return None;
            }
            let (token, directives) = self.next_raw_from()?;
            if directives && token.kind == TokenKind::HashWord {
                let text = self.text_of(&token).to_owned();
                let word = hash_word(&text).to_owned();
                if is_conditional(&word) {
                    self.conditional(&word, &token);
                    self.force_space = true;
                    continue;
                }
                if !self.active() {
                    self.skip(&token);
                    continue;
                }
                match word.as_str() {
                    "include" | "import" => {
                        self.include(&token, word == "import");
                        self.force_space = true;
                        continue;
                    }
                    "define" => {
                        self.define(&token);
                        self.force_space = true;
                        continue;
                    }
                    "undef" => {
                        self.undef(&token);
                        self.force_space = true;
                        continue;
                    }
                    "path" => {
                        self.path(&token);
                        self.force_space = true;
                        continue;
                    }
                    "class_template" => {
                        self.class_template(&token);
                        self.force_space = true;
                        continue;
                    }
                    "var" | "default" => return Some(token),
                    _ if token.line_start => {
                        self.unknown_directive(&token, &text);
                        self.force_space = true;
                        continue;
                    }
                    _ => return Some(token),
                }
            }
            if !self.active() {
                self.skip(&token);
                continue;
            }
            if token.kind == TokenKind::Punct && token.expansion == NO_EXPANSION {
                self.count_brace(&token);
            }
            return Some(token);
        }
    }

    fn count_brace(&mut self, token: &PTok) {
        let text = self.text_of(token);
        if text != "{" && text != "}" {
            return;
        }
        let opens = text == "{";
        let range = Self::range(token);
        let source = &self.db.file(token.file).text;
        let line_start = source[..range.start].rfind('\n').map_or(0, |at| at + 1);
        let indent = source[line_start..range.start]
            .chars()
            .take_while(|c| *c == ' ' || *c == '\t')
            .count();
        let count = self.braces.entry(token.file).or_default();
        if opens {
            count.open.push((indent, range));
            return;
        }
        match count.open.pop() {
            Some((open_indent, open_range)) => {
                if open_indent != indent && count.misaligned.is_none() {
                    count.misaligned = Some((range, open_range));
                }
            }
            None => {
                count.below += 1;
                if count.extra_close.is_none() {
                    count.extra_close = Some(range);
                }
            }
        }
    }

    fn skip(&mut self, token: &PTok) {
        let range = Self::range(token);
        if let Some((file, last)) = self.inactive.last_mut()
            && *file == token.file
            && last.end <= range.start
        {
            let between = &self.db.file(token.file).text[last.end..range.start];
            if !between.contains("#") || between.trim().is_empty() {
                last.end = range.end;
                return;
            }
        }
        self.inactive.push((token.file, range));
    }

    fn unknown_directive(&mut self, token: &PTok, text: &str) {
        let rest = self.rest_of_line();
        let end = rest.last().map_or(token.end, |last| last.end);
        self.diagnostics.push(Diagnostic::error(
            token.file,
            token.start as usize..end as usize,
            "unknown-directive",
            format!("Unknown directive '{}'", text.trim()),
        ));
    }

    fn conditional(&mut self, word: &str, token: &PTok) {
        let directive_range = Self::range(token);
        match word {
            "if" | "ifdef" | "ifndef" | "ifpathexists" | "ifnpathexists" => {
                let parent_active = self.active();
                let (operands, value) = if parent_active {
                    let operands = if word == "if" {
                        self.rest_of_line()
                    } else {
                        self.directive_operand().into_iter().collect()
                    };
                    let value = self.condition_value(word, token, &operands);
                    (operands, value)
                } else {
                    let operands = if word == "if" {
                        self.rest_of_line()
                    } else {
                        self.directive_operand().into_iter().collect()
                    };
                    (operands, false)
                };
                let end = operands.last().map_or(token.end, |last| last.end) as usize;
                self.conds.push(Cond {
                    active: parent_active && value,
                    taken: value,
                    parent_active,
                    seen_else: false,
                    file: token.file,
                    range: directive_range.start..end,
                });
            }
            "else" | "elif" => {
                let operands = if word == "elif" {
                    self.rest_of_line()
                } else {
                    Vec::new()
                };
                let in_this_file = self.conds.len() > self.frames.last().map_or(0, |f| f.cond_base);
                if !in_this_file || self.conds.is_empty() {
                    self.diagnostics.push(Diagnostic::error(
                        token.file,
                        directive_range,
                        "unbalanced-conditional",
                        format!("#{word} without #if"),
                    ));
                    return;
                }
                let taken_before = self.conds.last().is_some_and(|cond| cond.taken);
                let parent_active = self.conds.last().is_some_and(|cond| cond.parent_active);
                let seen_else = self.conds.last().is_some_and(|cond| cond.seen_else);
                if seen_else {
                    self.diagnostics.push(Diagnostic::error(
                        token.file,
                        directive_range.clone(),
                        "unbalanced-conditional",
                        format!("#{word} after #else"),
                    ));
                }
                let value = if word == "elif" && parent_active && !taken_before {
                    self.condition_value("if", token, &operands)
                } else {
                    word == "else"
                };
                if let Some(cond) = self.conds.last_mut() {
                    cond.active = parent_active && !taken_before && value;
                    cond.taken = taken_before || value;
                    cond.seen_else = word == "else";
                }
            }
            _ => {
                let in_this_file = self.conds.len() > self.frames.last().map_or(0, |f| f.cond_base);
                if !in_this_file {
                    self.diagnostics.push(Diagnostic::error(
                        token.file,
                        directive_range,
                        "unbalanced-conditional",
                        "#endif without #if",
                    ));
                    return;
                }
                self.conds.pop();
            }
        }
    }

    fn condition_value(&mut self, word: &str, directive: &PTok, operands: &[PTok]) -> bool {
        let range = || {
            directive.start as usize
                ..operands.last().map_or(directive.end, |last| last.end) as usize
        };
        match word {
            "ifdef" | "ifndef" => {
                let Some(name) = operands.first().filter(|t| t.kind == TokenKind::Ident) else {
                    self.diagnostics.push(Diagnostic::error(
                        directive.file,
                        range(),
                        "preprocessor-syntax",
                        format!("#{word} needs a name"),
                    ));
                    return false;
                };
                let name = self.text_of(name).to_owned();
                let defined = self.macros.contains_key(&name)
                    || self.paths.contains_key(&name)
                    || self
                        .current_scope()
                        .is_some_and(|scope| scope.contains_key(&name));
                defined == (word == "ifdef")
            }
            "ifpathexists" | "ifnpathexists" => {
                let Some(operand) = operands.first() else {
                    self.diagnostics.push(Diagnostic::error(
                        directive.file,
                        range(),
                        "preprocessor-syntax",
                        format!("#{word} needs a path"),
                    ));
                    return false;
                };
                let path = match operand.kind {
                    TokenKind::String { .. } => {
                        let written = self.text_of(operand).trim_matches('"').to_owned();
                        let expanded = self.expand_path_macros(&written, operand);
                        join_path(parent_dir(&self.db.file(operand.file).path), &expanded)
                    }
                    _ => {
                        let name = self.text_of(operand).to_owned();
                        self.paths.get(&name).cloned().unwrap_or_default()
                    }
                };
                let exists = !path.is_empty() && self.db.resolve(&path).is_some();
                exists == (word == "ifpathexists")
            }
            _ => {
                let expanded = self.expand_list(operands.to_vec());
                let texts: Vec<(TokenKind, String)> = expanded
                    .iter()
                    .map(|token| (token.kind, self.text_of(token).to_owned()))
                    .collect();
                let tokens: Vec<CondToken> = texts
                    .iter()
                    .map(|(kind, text)| match kind {
                        TokenKind::Number => CondToken::Number(text),
                        TokenKind::String { .. } => CondToken::Str(text),
                        TokenKind::Ident => CondToken::Name(text),
                        _ => CondToken::Punct(text),
                    })
                    .collect();
                // A name still left is defined by nothing and counts as 0; near a defined
                // macro's name it is likely that macro misspelled, which silently switches a
                // branch.
                for (token, (kind, text)) in expanded.iter().zip(&texts) {
                    if *kind != TokenKind::Ident {
                        continue;
                    }
                    // At most two edits: further off, a defined name is another flag
                    // (BM_LEG_LEFT is no slip of BM_ARM_LEFT).
                    let lowered = text.to_lowercase();
                    let near = self
                        .macros
                        .keys()
                        .filter(|name| name.len() >= 4 && *name != text)
                        .map(|name| {
                            let distance =
                                crate::catalog::levenshtein(&lowered, &name.to_lowercase());
                            (distance, name)
                        })
                        .filter(|(distance, _)| *distance <= 2)
                        .min()
                        .map(|(_, name)| name.clone());
                    if let Some(near) = near {
                        let at = if token.file == directive.file {
                            Self::range(token)
                        } else {
                            range()
                        };
                        self.diagnostics.push(Diagnostic::warning(
                            directive.file,
                            at,
                            "possible-typo",
                            format!("'{text}' is not defined and counts as 0 here. Did you mean '{near}'?"),
                        ));
                    }
                }
                match condition::evaluate(&tokens) {
                    Ok(value) => value.is_true(),
                    Err(message) => {
                        self.diagnostics.push(Diagnostic::error(
                            directive.file,
                            range(),
                            "preprocessor-expression",
                            message,
                        ));
                        false
                    }
                }
            }
        }
    }

    /// Replaces `<NAME>` in a preprocessor string by the path `NAME` stands for.
    fn expand_path_macros(&mut self, written: &str, at: &PTok) -> String {
        let mut result = String::with_capacity(written.len());
        let mut rest = written;
        while let Some(open) = rest.find('<') {
            let Some(close) = rest[open..].find('>') else {
                break;
            };
            let name = &rest[open + 1..open + close];
            let valid = !name.is_empty()
                && name
                    .bytes()
                    .all(|byte| byte.is_ascii_alphanumeric() || byte == b'_');
            result.push_str(&rest[..open]);
            if !valid {
                result.push_str(&rest[open..open + close + 1]);
            } else if let Some(value) = self.paths.get(name).cloned() {
                result.push_str(&value);
                // A path name that stands for a folder ends with a separator in AnyBody:
                // `"<DATASET_PATH>STL.any"` is a file in that folder.
                let next = rest[open + close + 1..].chars().next();
                if !matches!(next, Some('/' | '\\')) && self.is_directory(&value) {
                    result.push('/');
                }
            } else if let Some(value) = self.macro_string_value(name) {
                result.push_str(&value);
            } else {
                // At most two edits: <ANYBODY_PATH_BODY> is no slip of <ANYBODY_PATH_EXEDIR>.
                let hint = crate::catalog::closest(name, self.paths.keys().map(String::as_str))
                    .filter(|near| {
                        crate::catalog::levenshtein(&near.to_lowercase(), &name.to_lowercase()) <= 2
                    })
                    .map(|near| format!(". Did you mean <{near}>?"))
                    .unwrap_or_default();
                self.diagnostics.push(Diagnostic::error(
                    at.file,
                    Self::range(at),
                    "unknown-path-macro",
                    format!("Unknown path name <{name}>: no #path defines it{hint}"),
                ));
                result.push_str(&rest[open..open + close + 1]);
            }
            rest = &rest[open + close + 1..];
        }
        result.push_str(rest);
        result
    }

    /// Whether `path` names an existing folder.
    fn is_directory(&mut self, path: &str) -> bool {
        match self.db.resolve(path) {
            Some(resolved) => self.db.provider().list_dir(&resolved).is_some(),
            None => false,
        }
    }

    /// The text of a macro whose body is one string literal.
    fn macro_string_value(&self, name: &str) -> Option<String> {
        let body = &self.macros.get(name)?.body;
        match body.as_slice() {
            [token] if matches!(token.kind, TokenKind::String { .. }) => {
                Some(self.text_of(token).trim_matches('"').to_owned())
            }
            _ => None,
        }
    }

    fn include(&mut self, directive: &PTok, import: bool) {
        let Some(operand) = self.directive_operand() else {
            self.diagnostics.push(Diagnostic::error(
                directive.file,
                Self::range(directive),
                "preprocessor-syntax",
                "#include needs a file name in quotes",
            ));
            return;
        };
        let range = directive.start as usize..operand.end as usize;
        if !matches!(operand.kind, TokenKind::String { .. }) {
            // `#include Joints.any`: the rest of the line is the file name the quotes were
            // forgotten around, not code.
            let rest = self.rest_of_line();
            let end = rest
                .last()
                .filter(|last| last.file == directive.file)
                .map_or(range.end, |last| last.end as usize);
            self.diagnostics.push(Diagnostic::error(
                directive.file,
                range.start..end,
                "preprocessor-syntax",
                "#include needs a file name in quotes",
            ));
            return;
        }
        if operand.kind == (TokenKind::String { terminated: false }) {
            self.diagnostics.push(Diagnostic::error(
                operand.file,
                Self::range(&operand),
                "syntax-error",
                "Unterminated string: the line ends before the closing '\"'",
            ));
        }
        let written = self.text_of(&operand).trim_matches('"').to_owned();
        let reported = self.diagnostics.len();
        let expanded = self.expand_path_macros(&written, &operand);
        // A path name that is not defined was reported: that the file cannot be opened then
        // says nothing new.
        let unknown_path_name = self.diagnostics.len() > reported;
        let base = parent_dir(&self.db.file(directive.file).path).to_owned();
        let resolved = join_path(&base, expanded.trim());
        let target = self.db.load(&resolved);
        let mut include = Include {
            from: directive.file,
            range: range.clone(),
            written: written.clone(),
            resolved: resolved.clone(),
            to: target,
        };
        let Some(target) = target else {
            self.includes.push(include);
            if unknown_path_name {
                return;
            }
            self.diagnostics.push(Diagnostic::error(
                directive.file,
                range,
                "include-not-found",
                format!("Cannot open file : {written}"),
            ));
            return;
        };
        if import && !self.imported.insert(target) {
            include.to = None;
            self.includes.push(include);
            return;
        }
        self.imported.insert(target);
        let cycle = self
            .frames
            .iter()
            .any(|frame| matches!(frame.tokens, FrameTokens::File(_)) && frame.file == target);
        self.includes.push(include);
        if cycle {
            let path = self.db.file(target).path.clone();
            self.diagnostics.push(Diagnostic::error(
                directive.file,
                range,
                "include-cycle",
                format!("Include cycle: {path} includes itself (directly or through other files)"),
            ));
            return;
        }
        if self.frames.len() >= MAX_FRAME_DEPTH {
            self.diagnostics.push(Diagnostic::error(
                directive.file,
                range,
                "include-cycle",
                "Includes nest too deeply",
            ));
            return;
        }
        self.push_file(target);
    }

    /// The name after a directive; without one, reports `message` at the directive and, for a
    /// line-bounded directive (`skip_line`), drops the rest of its line.
    fn directive_name(&mut self, directive: &PTok, message: &str, skip_line: bool) -> Option<PTok> {
        let name = self
            .directive_operand()
            .filter(|t| t.kind == TokenKind::Ident);
        if name.is_none() {
            if skip_line {
                self.rest_of_line();
            }
            self.diagnostics.push(Diagnostic::error(
                directive.file,
                Self::range(directive),
                "preprocessor-syntax",
                message,
            ));
        }
        name
    }

    fn define(&mut self, directive: &PTok) {
        let Some(name) = self.directive_name(directive, "#define needs a name", true) else {
            return;
        };
        let mut rest = self.rest_of_line();
        let mut params = None;
        let function_like = rest.first().is_some_and(|first| {
            self.text_of(first) == "(" && (!first.space_before || self.spaced_parameter_list(&rest))
        });
        if function_like {
            let mut names = Vec::new();
            let mut closed = false;
            let mut index = 1;
            while index < rest.len() {
                let text = self.text_of(&rest[index]).to_owned();
                index += 1;
                match text.as_str() {
                    ")" => {
                        closed = true;
                        break;
                    }
                    "," => {}
                    _ => names.push(text),
                }
            }
            if !closed {
                self.diagnostics.push(Diagnostic::error(
                    directive.file,
                    Self::range(&name),
                    "preprocessor-syntax",
                    "missing ')' in the parameter list of #define",
                ));
            }
            rest.drain(..index);
            params = Some(names);
        }
        let name_text = self.text_of(&name).to_owned();
        let body_text = rest
            .iter()
            .map(|token| self.text_of(token).to_owned())
            .collect::<Vec<_>>()
            .join(" ");
        self.macro_infos.push(MacroInfo {
            name: name_text.clone(),
            params: params.clone(),
            body: body_text,
            file: Some(name.file),
            range: Self::range(&name),
        });
        self.macros.insert(
            name_text,
            Macro {
                params,
                body: Rc::new(rest),
            },
        );
    }

    /// `#define NAME (a, b) body` with a blank before `(`: C makes that an object-like macro
    /// whose text starts with `(a, b)`, but AnyBody takes it as parameters (AMMR's
    /// `#define ERROR_UNALLOWED_COMBINATION (ErrorMessage) AnyMessage ... Message = ErrorMessage;`
    /// is called with an argument). So it is a parameter list when it holds only names, and
    /// the body after it uses one of them; `#define ANGLE (30*pi/180)` stays a value.
    fn spaced_parameter_list(&self, rest: &[PTok]) -> bool {
        let mut names = Vec::new();
        let mut index = 1;
        loop {
            let Some(token) = rest.get(index) else {
                return false;
            };
            if token.kind != TokenKind::Ident {
                return false;
            }
            names.push(self.text_of(token));
            match rest.get(index + 1).map(|token| self.text_of(token)) {
                Some(",") => index += 2,
                Some(")") => break,
                _ => return false,
            }
        }
        let body = &rest[index + 2..];
        body.iter()
            .any(|token| token.kind == TokenKind::Ident && names.contains(&self.text_of(token)))
    }

    fn undef(&mut self, directive: &PTok) {
        if let Some(name) = self.directive_name(directive, "#undef needs a name", false) {
            let name = self.text_of(&name).to_owned();
            self.macros.remove(&name);
            self.paths.remove(&name);
        }
    }

    fn path(&mut self, directive: &PTok) {
        let Some(name) = self.directive_name(directive, "#path needs a name and a value", true)
        else {
            return;
        };
        let written = self.rest_of_line();
        let name_text = self.text_of(&name).to_owned();
        // Macros expand first: a value may be a macro that stands for a string or a path name.
        let operands = self.expand_list(written.clone());
        let mut value = String::new();
        let mut expect_operand = true;
        let mut error = None;
        for operand in &operands {
            let text = self.text_of(operand).to_owned();
            if !expect_operand {
                if text == "+" {
                    expect_operand = true;
                } else {
                    error = Some(format!("unexpected '{text}' in #path value"));
                    break;
                }
                continue;
            }
            expect_operand = false;
            match operand.kind {
                TokenKind::String { .. } => {
                    let expanded = self.expand_path_macros(text.trim_matches('"'), operand);
                    value.push_str(&expanded);
                }
                _ => {
                    error = Some(format!(
                        "'{text}' in a #path value is neither a string nor a path name"
                    ));
                    break;
                }
            }
        }
        if operands.is_empty() || expect_operand {
            error.get_or_insert_with(|| "#path needs a value".to_owned());
        }
        if let Some(message) = error {
            let end = written
                .last()
                .filter(|last| last.file == directive.file)
                .map_or(name.end, |last| last.end);
            self.diagnostics.push(Diagnostic::error(
                directive.file,
                directive.start as usize..end as usize,
                "preprocessor-syntax",
                message,
            ));
            return;
        }
        let value = if is_absolute(&value.replace('\\', "/")) {
            join_path("/", &value)
        } else {
            join_path(parent_dir(&self.db.file(directive.file).path), &value)
        };
        self.define_path(name_text, value, Some(name.file), Self::range(&name));
    }

    // ----------------------------------------------------------------------- class templates

    /// Reads a `#class_template` definition from the directive's frame, unexpanded.
    fn class_template(&mut self, directive: &PTok) {
        let Some(name) = self
            .next_raw_in_frame()
            .filter(|t| t.kind == TokenKind::Ident)
        else {
            self.diagnostics.push(Diagnostic::error(
                directive.file,
                Self::range(directive),
                "template-syntax",
                "#class_template needs a name",
            ));
            return;
        };
        let name_text = self.text_of(&name).to_owned();
        let mut params = Vec::new();
        let mut class = "AnyFolder".to_owned();
        let mut token = self.next_raw_in_frame();
        if token.as_ref().is_some_and(|t| self.text_of(t) == "(") {
            let Some(list) = self.balanced_tail("(", ")") else {
                self.template_error(
                    &name,
                    "missing ')' after the parameters of the class template",
                );
                return;
            };
            for part in self.split_commas(&list) {
                let Some(param) = self.template_param(&part) else {
                    continue;
                };
                if param.name == "__CLASS__"
                    && let Some(default) = &param.default
                {
                    class = default
                        .iter()
                        .map(|token| self.text_of(token).to_owned())
                        .collect();
                }
                params.push(param);
            }
            token = self.next_raw_in_frame();
        }
        if token.as_ref().is_some_and(|t| self.text_of(t) == "=") {
            token = self.next_raw_in_frame();
        }
        let body = if token.as_ref().is_none_or(|t| self.text_of(t) != "{") {
            self.template_error(&name, "expected '{' to open the body of the class template");
            // Only the '{' forgotten: the body runs to the '}' that closes nothing. Without such
            // a '}' in the file, the tokens stay code.
            let Some(after_head) = self.frames.last().map(|frame| frame.pos) else {
                return;
            };
            if token.is_some()
                && let Some(frame) = self.frames.last_mut()
            {
                frame.pos -= 1;
            }
            match self.balanced_tail("{", "}") {
                Some(body) if token.is_some() => body,
                _ => {
                    if let Some(frame) = self.frames.last_mut() {
                        frame.pos = after_head;
                    }
                    return;
                }
            }
        } else {
            let Some(body) = self.balanced_tail("{", "}") else {
                self.template_error(
                    &name,
                    "the body of the class template is not closed with '}'",
                );
                return;
            };
            body
        };
        if self.peek_raw().is_some_and(|t| self.text_of(&t) == ";") {
            self.next_raw_in_frame();
        }
        let info_index = self.template_infos.len();
        self.template_infos.push(TemplateInfo {
            name: name_text.clone(),
            params: params.iter().map(|param| param.name.clone()).collect(),
            class,
            file: name.file,
            range: Self::range(&name),
        });
        self.templates.insert(
            name_text,
            Template {
                info_index,
                params,
                body: Rc::new(body),
            },
        );
    }

    fn template_error(&mut self, at: &PTok, message: &str) {
        self.diagnostics.push(Diagnostic::error(
            at.file,
            Self::range(at),
            "template-syntax",
            message,
        ));
    }

    /// `NAME`, `NAME = default`, `Type &NAME`, `Type &NAME = default`.
    fn template_param(&self, tokens: &[PTok]) -> Option<TemplateParam> {
        let equals = tokens.iter().position(|token| self.text_of(token) == "=");
        let head = &tokens[..equals.unwrap_or(tokens.len())];
        let name = head
            .iter()
            .rev()
            .find(|token| token.kind == TokenKind::Ident)?;
        let default = equals.map(|index| tokens[index + 1..].to_vec());
        let reference_type = head
            .iter()
            .position(|token| self.text_of(token) == "&")
            .map(|amp| head[..amp].to_vec())
            .filter(|ty| !ty.is_empty());
        Some(TemplateParam {
            name: self.text_of(name).to_owned(),
            default,
            reference_type,
        })
    }

    /// The next raw token of the top frame only (definitions do not span files).
    fn next_raw_in_frame(&mut self) -> Option<PTok> {
        let frame = self.frames.last()?;
        let token = self.frame_token(frame, frame.pos)?;
        if let Some(frame) = self.frames.last_mut() {
            frame.pos += 1;
        }
        Some(token)
    }

    /// After an opening `open` (`(` or `{`): the tokens up to the matching `close`, which is
    /// consumed; `None` when the frame ends first.
    fn balanced_tail(&mut self, open: &str, close: &str) -> Option<Vec<PTok>> {
        let mut depth = 0usize;
        let mut tokens = Vec::new();
        while let Some(token) = self.next_raw_in_frame() {
            let text = self.text_of(&token);
            if text == open {
                depth += 1;
            } else if text == close {
                if depth == 0 {
                    return Some(tokens);
                }
                depth -= 1;
            }
            tokens.push(token);
        }
        None
    }

    fn split_commas(&self, tokens: &[PTok]) -> Vec<Vec<PTok>> {
        let mut parts = vec![Vec::new()];
        let mut depth = 0usize;
        for token in tokens {
            let text = self.text_of(token);
            match text {
                "(" | "{" | "[" => depth += 1,
                ")" | "}" | "]" => depth = depth.saturating_sub(1),
                "," if depth == 0 => {
                    parts.push(Vec::new());
                    continue;
                }
                _ => {}
            }
            if let Some(last) = parts.last_mut() {
                last.push(token.clone());
            }
        }
        parts.retain(|part| !part.is_empty());
        parts
    }

    // ----------------------------------------------------------------------- expansion

    /// Expands a token list completely, in the current context.
    fn expand_list(&mut self, tokens: Vec<PTok>) -> Vec<PTok> {
        if tokens.is_empty() {
            return tokens;
        }
        let saved_floor = self.floor;
        let saved_pending = std::mem::take(&mut self.pending);
        self.push_tokens(tokens, false);
        self.floor = self.frames.len() - 1;
        let mut result = Vec::new();
        while let Some(token) = self.next_expanded() {
            result.push(token);
            if result.len() > MAX_UNIT_TOKENS {
                break;
            }
        }
        // Drop the list's frame and whatever it left above.
        while self.frames.len() > self.floor {
            self.frames.pop();
        }
        self.floor = saved_floor;
        self.pending = saved_pending;
        result
    }

    fn new_expansion(&mut self, name: &str, template: bool, site: &PTok) -> u32 {
        let parent = (site.expansion != NO_EXPANSION).then_some(site.expansion);
        self.expansions.push(Expansion {
            name: name.to_owned(),
            template,
            file: site.file,
            range: Self::range(site),
            parent,
        });
        (self.expansions.len() - 1) as u32
    }

    /// The next token with macros, template parameters and path names replaced.
    fn next_expanded(&mut self) -> Option<PTok> {
        loop {
            let token = self.next_active()?;
            match token.kind {
                TokenKind::Ident if !token.no_expand => {
                    let name = self.text_of(&token).to_owned();
                    if let Some(value) = self.current_scope().and_then(|scope| scope.get(&name)) {
                        let value = value.clone();
                        let expansion = self.new_expansion(&name, false, &token);
                        let tokens = self.reposition(value, &token, expansion, true);
                        self.push_tokens(tokens, false);
                        continue;
                    }
                    if let Some(tokens) = self.expand_macro(&name, &token) {
                        self.push_tokens(tokens, false);
                        if let Some(frame) = self.frames.last_mut() {
                            frame.macro_name = Some(Rc::from(name.as_str()));
                        }
                        continue;
                    }
                    if !self.macros.contains_key(&name)
                        && let Some(value) = self.paths.get(&name).cloned()
                    {
                        // In code a folder's path ends with a separator, so that
                        // `ANYBODY_PATH_OUTPUT + "x.csv"` names a file in it.
                        let separator = if self.is_directory(&value) { "/" } else { "" };
                        let quoted = format!("\"{value}{separator}\"");
                        let mut string =
                            owned(TokenKind::String { terminated: true }, &quoted, &token);
                        string.space_before = token.space_before;
                        return Some(string);
                    }
                    return Some(token);
                }
                TokenKind::HashWord => {
                    let text = self.text_of(&token).to_owned();
                    let word = hash_word(&text);
                    if matches!(word, "var" | "default") {
                        return Some(token);
                    }
                    // `#NAME`: a stringified template argument.
                    let value = self
                        .current_scope()
                        .and_then(|scope| scope.get(word))
                        .map(|tokens| {
                            tokens
                                .iter()
                                .map(|token| self.text_of(token).to_owned())
                                .collect::<Vec<_>>()
                                .join("")
                        })
                        .unwrap_or_else(|| word.to_owned());
                    let mut string = owned(
                        TokenKind::String { terminated: true },
                        &format!("\"{value}\""),
                        &token,
                    );
                    string.space_before = token.space_before;
                    return Some(string);
                }
                _ => return Some(token),
            }
        }
    }

    /// Copies `tokens` for an expansion at `site`: the first takes the site's spacing.
    fn reposition(
        &self,
        mut tokens: Vec<PTok>,
        site: &PTok,
        expansion: u32,
        no_expand: bool,
    ) -> Vec<PTok> {
        for (index, token) in tokens.iter_mut().enumerate() {
            if token.expansion == NO_EXPANSION {
                token.expansion = expansion;
            }
            token.no_expand |= no_expand;
            if index == 0 {
                token.space_before = site.space_before;
                token.line_start = site.line_start;
            } else {
                token.line_start = false;
            }
        }
        tokens
    }

    /// The expansion of macro `name` used at `site`, or `None` if `name` is no macro (or a
    /// function-like macro not followed by `(`).
    fn expand_macro(&mut self, name: &str, site: &PTok) -> Option<Vec<PTok>> {
        if self.macro_disabled(name) {
            return None;
        }
        let (params, body) = {
            let found = self.macros.get(name)?;
            (found.params.clone(), found.body.clone())
        };
        let Some(params) = params else {
            let expansion = self.new_expansion(name, false, site);
            return Some(self.reposition(body.to_vec(), site, expansion, false));
        };
        if self
            .peek_raw()
            .is_none_or(|next| self.text_of(&next) != "(")
        {
            return None;
        }
        self.next_raw();
        let mut args: Vec<Vec<PTok>> = vec![Vec::new()];
        let mut depth = 0usize;
        let mut closed = false;
        let mut last_end = site.end;
        while let Some(token) = self.next_active() {
            last_end = token.end;
            let text = self.text_of(&token);
            match text {
                "(" | "{" | "[" => depth += 1,
                ")" if depth == 0 => {
                    closed = true;
                    break;
                }
                ")" | "}" | "]" => depth = depth.saturating_sub(1),
                "," if depth == 0 => {
                    args.push(Vec::new());
                    continue;
                }
                _ => {}
            }
            if let Some(last) = args.last_mut() {
                last.push(token);
            }
        }
        if !closed {
            self.diagnostics.push(Diagnostic::error(
                site.file,
                site.start as usize..last_end as usize,
                "macro-arguments",
                format!("The arguments of macro '{name}' are not closed with ')'"),
            ));
        }
        if args.len() == 1 && args[0].is_empty() && params.is_empty() {
            args.clear();
        }
        if args.len() != params.len() && !(params.is_empty() && args.iter().all(Vec::is_empty)) {
            self.diagnostics.push(Diagnostic::error(
                site.file,
                site.start as usize..last_end as usize,
                "macro-arguments",
                format!(
                    "Macro '{name}' takes {} argument{}, {} given",
                    params.len(),
                    if params.len() == 1 { "" } else { "s" },
                    args.len()
                ),
            ));
        }
        let expansion = self.new_expansion(name, false, site);
        if closed && last_end > site.end {
            // The use of a function-like macro is its name and its arguments.
            self.expansions[expansion as usize].range.end = last_end as usize;
        }
        let expanded_args: Vec<Vec<PTok>> = args
            .iter()
            .map(|arg| self.expand_list(arg.clone()))
            .collect();
        let mut result: Vec<PTok> = Vec::with_capacity(body.len());
        let mut paste_next = false;
        let mut index = 0;
        while index < body.len() {
            let token = &body[index];
            index += 1;
            let text = self.text_of(token).to_owned();
            if token.kind == TokenKind::Paste {
                paste_next = true;
                continue;
            }
            let param = params.iter().position(|param| *param == text);
            let next_is_paste = body
                .get(index)
                .is_some_and(|next| next.kind == TokenKind::Paste);
            let mut pieces: Vec<PTok> = match (token.kind, param) {
                (TokenKind::Ident, Some(position)) => {
                    let source = if paste_next || next_is_paste {
                        args.get(position)
                    } else {
                        expanded_args.get(position)
                    };
                    let mut pieces = source.cloned().unwrap_or_default();
                    for piece in &mut pieces {
                        piece.no_expand = true;
                    }
                    if let (Some(first), true) = (pieces.first_mut(), true) {
                        first.space_before = token.space_before;
                    }
                    pieces
                }
                (TokenKind::HashWord, _) => {
                    let word = hash_word(&text).to_owned();
                    match params.iter().position(|param| *param == word) {
                        Some(position) => {
                            let value = args
                                .get(position)
                                .map(|arg| {
                                    arg.iter()
                                        .map(|token| self.text_of(token).to_owned())
                                        .collect::<Vec<_>>()
                                        .join(" ")
                                })
                                .unwrap_or_default();
                            let mut string = owned(
                                TokenKind::String { terminated: true },
                                &format!("\"{value}\""),
                                token,
                            );
                            string.space_before = token.space_before;
                            vec![string]
                        }
                        None => vec![token.clone()],
                    }
                }
                _ => vec![token.clone()],
            };
            for piece in &mut pieces {
                if piece.expansion == NO_EXPANSION {
                    piece.expansion = expansion;
                }
            }
            if paste_next {
                paste_next = false;
                if let (Some(left), false) = (result.pop(), pieces.is_empty()) {
                    let right = pieces.remove(0);
                    let pasted = self.paste(&left, &right);
                    result.push(pasted);
                } else if let Some(left) = result.pop() {
                    result.push(left);
                }
            }
            result.extend(pieces);
        }
        // Tokens that came from arguments were expanded already (and keep `no_expand`); the
        // rest is rescanned.
        Some(self.reposition(result, site, expansion, false))
    }

    /// `left ## right`: one token with both texts. A string contributes its text without
    /// quotes (`Nodes##NAME` with `NAME = ""` gives `Nodes`, as AMMR's templates rely on).
    fn paste(&self, left: &PTok, right: &PTok) -> PTok {
        let piece = |token: &PTok| {
            let text = self.text_of(token);
            match token.kind {
                TokenKind::String { .. } => text.trim_matches('"').to_owned(),
                _ => text.to_owned(),
            }
        };
        let text = format!("{}{}", piece(left), piece(right));
        let kind = match tokenize(&text).as_slice() {
            [single] => single.kind,
            _ => TokenKind::Ident,
        };
        let mut pasted = owned(kind, &text, left);
        pasted.space_before = left.space_before;
        pasted.line_start = left.line_start;
        pasted.expansion = left.expansion;
        pasted
    }

    // ----------------------------------------------------------------------- statements

    /// The next token of the unit: expanded, with `##` outside macros pasted.
    fn next_unit_token(&mut self) -> Option<PTok> {
        let token = match self.pending.pop_front() {
            Some(token) => token,
            None => self.next_expanded()?,
        };
        if self
            .peek_raw()
            .is_some_and(|next| next.kind == TokenKind::Paste)
        {
            // `Marker##X` in a template body: paste with the next token (a parameter is
            // replaced first, a macro is not).
            let mut left = token;
            while self
                .peek_raw()
                .is_some_and(|next| next.kind == TokenKind::Paste)
            {
                self.next_raw();
                let Some(right) = self.next_raw() else {
                    break;
                };
                let right_text = self.text_of(&right).to_owned();
                let right = match self
                    .current_scope()
                    .and_then(|scope| scope.get(&right_text))
                {
                    Some(value) if !value.is_empty() => {
                        let value = value.clone();
                        let mut joined = value[0].clone();
                        if value.len() > 1 {
                            let text: String = value
                                .iter()
                                .map(|token| self.text_of(token).to_owned())
                                .collect();
                            joined = owned(TokenKind::Ident, &text, &right);
                        }
                        joined
                    }
                    _ => right,
                };
                left = self.paste(&left, &right);
            }
            return Some(left);
        }
        Some(token)
    }

    fn run(&mut self) {
        self.push_file(self.main);
        while let Some(token) = self.next_unit_token() {
            if self.at_statement_start && token.kind == TokenKind::Ident {
                let name = self.text_of(&token).to_owned();
                if self.templates.contains_key(&name) && self.try_instance(&name, &token) {
                    continue;
                }
            }
            self.emit(&token);
            if self.emitted_tokens > MAX_UNIT_TOKENS {
                self.gave_up = true;
                self.diagnostics.push(Diagnostic::error(
                    token.file,
                    Self::range(&token),
                    "expansion-limit",
                    "The model expands to more than 40 million tokens: a macro or class template expands without end",
                ));
                break;
            }
        }
    }

    fn emit(&mut self, token: &PTok) {
        if token.kind == (TokenKind::String { terminated: false }) {
            self.emit_unterminated_string(token);
            return;
        }
        self.emit_text(token, self.text_of(token).to_owned());
    }

    /// `"text` with no closing quote on its line: reported, and closed in the unit so that the
    /// parse goes on with the next line. The usual slip is `"text;`, where the `;` that ends the
    /// statement is taken into the string; it is given back to the statement.
    fn emit_unterminated_string(&mut self, token: &PTok) {
        self.diagnostics.push(Diagnostic::error(
            token.file,
            Self::range(token),
            "syntax-error",
            "Unterminated string: the line ends before the closing '\"'",
        ));
        let text = self.text_of(token).to_owned();
        let content = text.trim_end();
        match content.strip_suffix(';') {
            Some(before)
                if matches!(token.text, TokText::Source) && token.expansion == NO_EXPANSION =>
            {
                let mut string = token.clone();
                string.end = token.start + before.len() as u32;
                self.emit_text(&string, format!("{before}\""));
                let mut semicolon = token.clone();
                semicolon.kind = TokenKind::Punct;
                semicolon.start = string.end;
                semicolon.end = string.end + 1;
                semicolon.space_before = false;
                semicolon.line_start = false;
                self.emit_text(&semicolon, ";".to_owned());
            }
            _ => self.emit_text(token, format!("{content}\"")),
        }
    }

    fn emit_text(&mut self, token: &PTok, text: String) {
        if !self.text.is_empty() {
            if token.line_start && token.expansion == NO_EXPANSION {
                self.text.push('\n');
            } else if token.space_before || self.force_space {
                self.text.push(' ');
            }
        }
        self.force_space = false;
        let unit_start = self.text.len() as u32;
        self.text.push_str(&text);
        self.map.push(MapEntry {
            unit_start,
            unit_len: text.len() as u32,
            file: token.file,
            source_start: token.start,
            source_len: token.end - token.start,
            expansion: token.expansion,
        });
        self.emitted_tokens += 1;
        self.at_statement_start =
            token.kind == TokenKind::Punct && matches!(text.as_str(), ";" | "{" | "}");
    }

    fn synthetic(&self, text: &str, at: &PTok, expansion: u32) -> PTok {
        let kind = tokenize(text)
            .first()
            .map_or(TokenKind::Punct, |token| token.kind);
        let mut token = owned(kind, text, at);
        token.expansion = expansion;
        token
    }

    /// At a statement that starts with the name of a class template: if it is an instance
    /// (`Tpl Name(ARG = v) = {...};`), emits `Class Name = {` and pushes the template's body
    /// with the arguments bound. Returns false if the statement is no instance.
    fn try_instance(&mut self, template_name: &str, head: &PTok) -> bool {
        let Some(name) = self.next_unit_token() else {
            self.emit(head);
            return true;
        };
        if name.kind != TokenKind::Ident {
            self.emit(head);
            self.pending.push_front(name);
            return true;
        }
        let mut args: Vec<(String, PTok, Vec<PTok>)> = Vec::new();
        if self
            .peek_raw()
            .is_some_and(|next| self.text_of(&next) == "(")
        {
            self.next_raw();
            let mut raw = Vec::new();
            let mut depth = 0usize;
            let mut closed = false;
            while let Some(token) = self.next_active() {
                match self.text_of(&token) {
                    "(" => depth += 1,
                    ")" if depth == 0 => {
                        closed = true;
                        break;
                    }
                    ")" => depth -= 1,
                    _ => {}
                }
                raw.push(token);
            }
            if !closed {
                self.template_error(
                    &name,
                    "the arguments of the class template instance are not closed with ')'",
                );
            }
            for part in self.split_commas(&raw) {
                let equals = part.iter().position(|token| self.text_of(token) == "=");
                match equals {
                    Some(1) if part[0].kind == TokenKind::Ident => {
                        let arg_name = self.text_of(&part[0]).to_owned();
                        let value = self.expand_list(part[2..].to_vec());
                        args.push((arg_name, part[0].clone(), value));
                    }
                    _ => {
                        let at = part.first().cloned().unwrap_or_else(|| name.clone());
                        self.template_error(
                            &at,
                            "class template arguments are named: write NAME = value",
                        );
                    }
                }
            }
        }
        let Some(after) = self.next_unit_token() else {
            self.template_error(&name, "expected '=' or ';' after a class template instance");
            return true;
        };
        let after_text = self.text_of(&after).to_owned();
        let has_body = match after_text.as_str() {
            "=" => {
                let open = self.next_unit_token();
                if open.as_ref().is_none_or(|open| self.text_of(open) != "{") {
                    self.template_error(
                        &after,
                        "expected '{' after '=' of a class template instance",
                    );
                    if let Some(open) = open {
                        self.pending.push_front(open);
                    }
                }
                true
            }
            ";" => false,
            _ => {
                self.template_error(
                    &after,
                    "expected '=' or ';' after a class template instance",
                );
                self.pending.push_front(after.clone());
                false
            }
        };
        if self.template_depth >= 64 {
            self.template_error(head, "class templates instantiate each other without end");
            // The instance stays, as an empty folder, so that its own body still has a head.
            let expansion = self.new_expansion(template_name, true, head);
            for text in ["AnyFolder", "", "=", "{"] {
                let token = if text.is_empty() {
                    name.clone()
                } else {
                    self.synthetic(text, head, expansion)
                };
                self.emit(&token);
            }
            if !has_body {
                let close = vec![
                    self.synthetic("}", &after, expansion),
                    self.synthetic(";", &after, expansion),
                ];
                self.push_tokens(close, false);
            }
            return true;
        }
        let (info_index, params, reference_types, body) = {
            let Some(template) = self.templates.get(template_name) else {
                return false;
            };
            (
                template.info_index,
                template
                    .params
                    .iter()
                    .map(|param| (param.name.clone(), param.default.clone()))
                    .collect::<Vec<_>>(),
                template
                    .params
                    .iter()
                    .filter_map(|param| Some((param.name.clone(), param.reference_type.clone()?)))
                    .collect::<HashMap<_, _>>(),
                template.body.clone(),
            )
        };
        let expansion = self.new_expansion(template_name, true, head);
        let mut scope: HashMap<String, Vec<PTok>> = HashMap::new();
        for (arg_name, at, value) in &args {
            if !params.iter().any(|(param, _)| param == arg_name) {
                self.diagnostics.push(Diagnostic::error(
                    at.file,
                    Self::range(at),
                    "template-argument-unknown",
                    format!("Class template '{template_name}' has no parameter '{arg_name}'"),
                ));
                continue;
            }
            let mut value = value.clone();
            for token in &mut value {
                token.no_expand = true;
            }
            scope.insert(arg_name.clone(), value);
        }
        let mut missing_argument = false;
        for (param, default) in &params {
            if scope.contains_key(param) {
                continue;
            }
            match default {
                Some(default) => {
                    scope.insert(param.clone(), default.clone());
                }
                None if param == "__CLASS__" => {}
                None => {
                    missing_argument = true;
                    self.diagnostics.push(Diagnostic::error(
                        name.file,
                        Self::range(&name),
                        "template-argument-missing",
                        format!("Class template '{template_name}' needs the argument '{param}'"),
                    ));
                    scope.insert(param.clone(), Vec::new());
                }
            }
        }
        let class_tokens = scope
            .get("__CLASS__")
            .cloned()
            .filter(|tokens| !tokens.is_empty())
            .unwrap_or_else(|| {
                let class = self.template_infos[info_index].class.clone();
                vec![self.synthetic(&class, head, expansion)]
            });
        scope.insert("__NAME__".to_owned(), vec![name.clone()]);
        // Typed reference parameters become reference members of the instance.
        let mut members: Vec<PTok> = Vec::new();
        for (param, _) in &params {
            let Some(ty) = reference_types.get(param) else {
                continue;
            };
            let Some(value) = scope.remove(param) else {
                continue;
            };
            if value.is_empty() {
                continue;
            }
            members.extend(ty.iter().cloned());
            members.push(self.synthetic("&", head, expansion));
            members.push(self.synthetic(param, head, expansion));
            members.push(self.synthetic("=", head, expansion));
            members.extend(value);
            members.push(self.synthetic(";", head, expansion));
        }
        for mut token in class_tokens {
            let text = self.text_of(&token).to_owned();
            token.text = TokText::Owned(Rc::from(text.as_str()));
            token.file = head.file;
            token.start = head.start;
            token.end = head.end;
            token.expansion = expansion;
            token.line_start = head.line_start;
            token.space_before = head.space_before;
            self.emit(&token);
        }
        self.emit(&name);
        let equals = self.synthetic("=", &name, expansion);
        self.emit(&equals);
        let open = self.synthetic("{", &name, expansion);
        self.emit(&open);
        if !has_body {
            let close = vec![
                self.synthetic("}", &after, expansion),
                self.synthetic(";", &after, expansion),
            ];
            self.push_tokens(close, false);
        }
        let file = body.first().map_or(head.file, |token| token.file);
        let members_frame = (!members.is_empty()).then_some(members);
        if missing_argument {
            // The body would hold the parameter's uses with nothing in them, each a mistake of
            // its own: the instance is made without it.
            if let Some(members) = members_frame {
                self.push_tokens(members, false);
            }
            return true;
        }
        self.frames.push(Frame {
            tokens: FrameTokens::Tokens(body),
            file,
            pos: 0,
            cond_base: self.conds.len(),
            macro_name: None,
            scope: Some(Rc::new(scope)),
            directives: true,
            expansion,
        });
        self.template_depth += 1;
        if let Some(members) = members_frame {
            self.push_tokens(members, false);
        }
        true
    }
}

#[cfg(test)]
mod tests;
