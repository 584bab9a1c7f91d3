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

mod budget;
mod condition;
mod conditionals;
mod directives;
mod frames;
mod includes;
mod macros;
pub use anyscript_syntax::lexer;
mod source_map;
pub mod splice;
mod statements;
mod templates;

use rustc_hash::{FxHashMap as HashMap, FxHashSet as HashSet};
use std::ops::Range;
use std::rc::Rc;
use std::sync::Arc;
use std::sync::mpsc::Sender;

use anyscript_syntax::diagnostics::{Diagnostic, Severity};
use anyscript_syntax::source::{
    FileId, FileProvider, SourceDb, SourceFile, file_name, join_path, parent_dir,
};
use lexer::{Token, TokenKind, token_text, tokenize};
pub use source_map::{Entries, SourceMap};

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
    /// Whether it was a template parameter replaced by its argument (else, unless a class
    /// template, a macro).
    pub parameter: bool,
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

/// The message of the related place that names the class template instance a diagnostic in
/// a template's body comes from ([`Unit::diagnostic_at`]).
pub const INSTANCE_NOTE: &str = "in the class template instance made here";

/// Where a diagnostic is reported ([`Unit::diagnostic_location`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DiagnosticLocation {
    /// The place of the mistake.
    pub place: SourceLocation,
    /// For a mistake in a class template's body, the instance that made it.
    pub instance: Option<SourceLocation>,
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
    /// The preprocessed token stream, printed. Shared with the re-analysis after an edit that
    /// leaves it as it is (a comment, blanks), which would otherwise copy it (3.9 MB on a full
    /// body) per keystroke; an `Arc<String>` rather than an `Arc<str>` so that a text built as a
    /// `String` (a full preprocessing, a splice) is shared without another copy.
    pub text: Arc<String>,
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
        self.spanned(range, |entry| (self.written_range(entry), ()))
            .map(|(location, ())| location)
    }

    /// The place a range of the unit text stands for, each token placed by `place_of`: the
    /// first token's file, from its place's start to the end of the last token of that file
    /// in the range; with what `place_of` said besides of the first token.
    fn spanned<T>(
        &self,
        range: Range<usize>,
        place_of: impl Fn(&MapEntry) -> (SourceLocation, T),
    ) -> Option<(SourceLocation, T)> {
        let first = (self.map.entries_in(range.clone()).next())
            .or_else(|| self.map.entry_at(range.start))?;
        let (SourceLocation { file, range: place }, besides) = place_of(&first);
        let mut end = place.end;
        for entry in self.map.entries_in(range).rev() {
            let (last, _) = place_of(&entry);
            if last.file == file && last.range.start >= place.start {
                end = end.max(last.range.end);
                break;
            }
        }
        let location = SourceLocation {
            file,
            range: place.start..end,
        };
        Some((location, besides))
    }

    /// Whether an `#include` of the model could not be read: its file cannot be opened
    /// (`include-not-found`), or a path name in its path is not defined.
    pub fn an_include_is_unread(&self) -> bool {
        self.diagnostics.iter().any(|diagnostic| {
            diagnostic.code == "include-not-found"
                || diagnostic.code == "unknown-path-macro"
                    && self.includes.iter().any(|include| {
                        include.to.is_none()
                            && include.from == diagnostic.file
                            && include.range.start <= diagnostic.range.start
                            && diagnostic.range.end <= include.range.end
                    })
        })
    }

    /// Where a diagnostic on a range of the unit text is reported: as
    /// [`Self::source_location`], except that a token a class template's body made is placed
    /// where the body has it, with the instance that made it beside (`instance`), and a token
    /// written as an argument, of a template instance or of a macro, where the argument has it.
    /// A token of a macro's body still maps to the macro's use, where the user wrote it.
    pub fn diagnostic_location(&self, range: Range<usize>) -> Option<DiagnosticLocation> {
        let (place, instance) = self.spanned(range, |entry| self.diagnostic_place(entry))?;
        // An instance written where the diagnostic is says nothing more.
        let instance = instance.filter(|instance| {
            instance.file != place.file
                || instance.range.end <= place.range.start
                || place.range.end <= instance.range.start
        });
        Some(DiagnosticLocation { place, instance })
    }

    /// A diagnostic on a range of the unit text, placed by [`Self::diagnostic_location`], with
    /// the class template instance it comes from, if any, as a related place.
    pub fn diagnostic_at(
        &self,
        range: Range<usize>,
        severity: Severity,
        code: &'static str,
        message: String,
    ) -> Option<Diagnostic> {
        let location = self.diagnostic_location(range)?;
        let mut diagnostic = Diagnostic::new(
            location.place.file,
            location.place.range,
            severity,
            code,
            message,
        );
        if let Some(instance) = location.instance {
            diagnostic = diagnostic.with_related(instance.file, instance.range, INSTANCE_NOTE);
        }
        Some(diagnostic)
    }

    /// A token's place for a diagnostic (see [`Self::diagnostic_location`]) and the outermost
    /// use of the class template instance whose body made it, if one did.
    fn diagnostic_place(&self, entry: &MapEntry) -> (SourceLocation, Option<SourceLocation>) {
        let start = entry.source_start as usize;
        let mut place = SourceLocation {
            file: entry.file,
            range: start..start + entry.source_len as usize,
        };
        let mut at = entry.expansion;
        // Each step goes to an earlier expansion, so the walk ends.
        while let Some(expansion) = self.expansions.get(at as usize) {
            if expansion.template {
                return (place, Some(self.outermost_use(at)));
            }
            if expansion.parameter {
                // The argument as written: skip the instance it is an argument of.
                at = expansion
                    .parent
                    .and_then(|instance| self.expansions.get(instance as usize))
                    .and_then(|instance| instance.parent)
                    .unwrap_or(NO_EXPANSION);
                continue;
            }
            // A macro: its arguments are written inside its use, its body is not.
            let in_use = place.file == expansion.file
                && expansion.range.start <= place.range.start
                && place.range.end <= expansion.range.end;
            if !in_use {
                place = SourceLocation {
                    file: expansion.file,
                    range: expansion.range.clone(),
                };
            }
            at = expansion.parent.unwrap_or(NO_EXPANSION);
        }
        (place, None)
    }

    /// The file and range of the outermost use that expansion `index` came from.
    fn outermost_use(&self, index: u32) -> SourceLocation {
        let mut expansion = &self.expansions[index as usize];
        while let Some(parent) = expansion.parent {
            expansion = &self.expansions[parent as usize];
        }
        SourceLocation {
            file: expansion.file,
            range: expansion.range.clone(),
        }
    }

    /// The written range of a token: its own, or for an expanded token the outermost use.
    fn written_range(&self, entry: &MapEntry) -> SourceLocation {
        if entry.expansion == NO_EXPANSION {
            let start = entry.source_start as usize;
            return SourceLocation {
                file: entry.file,
                range: start..start + entry.source_len as usize,
            };
        }
        self.outermost_use(entry.expansion)
    }

    /// The unit offsets at which the text of `file` at `offset` appears (a file included twice
    /// appears twice); only tokens written in the file, not expansions, count.
    pub fn unit_offsets(&self, file: FileId, offset: usize) -> Vec<usize> {
        self.map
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
    preprocess_into(provider, main_path, options, None)
}

/// The size of the pieces [`preprocess_streaming`] sends: large enough that sending costs
/// nothing beside the text, small enough that the parse starts early.
const STREAM_PIECE_BYTES: usize = 64 * 1024;

/// [`preprocess`], sending the unit text to `pieces` as it is written, in pieces of about
/// 64 KB that end at the end of a token, so that the unit parse can run beside the preprocessor
/// (`anyscript_syntax::parse::SyntaxParser::parse_pieces`). The pieces, in order, are the
/// unit's text; the sender is dropped when the text is complete.
pub fn preprocess_streaming(
    provider: &dyn FileProvider,
    main_path: &str,
    options: &Options,
    pieces: Sender<Arc<str>>,
) -> Unit {
    preprocess_into(
        provider,
        main_path,
        options,
        Some(TextStream { pieces, sent: 0 }),
    )
}

/// Where the unit text goes while it is written ([`preprocess_streaming`]).
struct TextStream {
    pieces: Sender<Arc<str>>,
    /// How much of the text has been sent.
    sent: usize,
}

impl TextStream {
    /// Sends what `text` holds beyond what was sent; `false` when nobody listens any more.
    fn send_rest(&mut self, text: &str) -> bool {
        let rest = &text[self.sent..];
        self.sent = text.len();
        rest.is_empty() || self.pieces.send(Arc::from(rest)).is_ok()
    }
}

fn preprocess_into(
    provider: &dyn FileProvider,
    main_path: &str,
    options: &Options,
    stream: Option<TextStream>,
) -> Unit {
    let mut db = SourceDb::new(provider);
    let Some(main) = db.load(main_path) else {
        let why = db
            .unreadable(main_path)
            .map(|reason| format!(" ({reason})"))
            .unwrap_or_default();
        let main = db.add(main_path.to_owned(), Arc::from(""));
        let diagnostic = Diagnostic::error(
            main,
            0..0,
            "include-not-found",
            format!("Cannot open file : {main_path}{why}"),
        );
        return Unit {
            files: db.into_files(),
            main,
            text: Arc::default(),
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
    pre.stream = stream;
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
    /// Whether anything has read the macro since its definition: an expansion, `#ifdef`,
    /// `#ifndef` or an `#include` of its text.
    used: std::cell::Cell<bool>,
    /// Where the definition is, for the warning about a definition nothing reads.
    site: Option<(FileId, Range<usize>)>,
}

#[derive(Debug)]
struct Template {
    info_index: usize,
    params: Vec<TemplateParam>,
    body: Rc<Vec<PTok>>,
}

#[derive(Debug, Clone)]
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

/// Stop expanding when the unit gets this large (a runaway template or macro): ten times
/// AMMR's full-body models, whose units are about 930,000 tokens (3.9 MB).
const MAX_UNIT_TOKENS: usize = 10_000_000;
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
    /// Class template instances made so far in the unit (see [`budget::MAX_TEMPLATE_INSTANCES`]).
    template_instances: usize,
    /// The class template instances made inside an instance of the same template.
    recursive_template_instances: usize,
    /// The expansions of the instances made inside an instance of the same template whose
    /// bodies are being read, innermost last.
    recursive_bodies: Vec<u32>,
    /// Tokens that reached the unit while such a body was being read (see
    /// [`budget::MAX_RECURSIVE_TEMPLATE_TOKENS`]).
    recursive_template_tokens: usize,
    /// Whether the bound on recursive instances was reported (the rest are not expanded).
    recursion_stopped: bool,
    /// Whether the includes inside recursive instances past their token bound were reported.
    recursive_includes_stopped: bool,
    text: String,
    /// Where `text` is sent as it grows, if anywhere.
    stream: Option<TextStream>,
    map: Vec<MapEntry>,
    expansions: Vec<Expansion>,
    includes: Vec<Include>,
    macro_infos: Vec<MacroInfo>,
    path_infos: Vec<PathInfo>,
    template_infos: Vec<TemplateInfo>,
    inactive: Vec<(FileId, Range<usize>)>,
    diagnostics: Vec<Diagnostic>,
    gave_up: bool,
    /// What the current macro use has spent of its budget.
    budget: budget::UseBudget,
    /// Per file: the braces seen so far.
    braces: HashMap<FileId, BraceCount>,
    /// The last line start found for a brace: its file, the offset searched from, the start.
    last_line_start: Option<(FileId, usize, usize)>,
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
            lexed: HashMap::default(),
            macros: HashMap::default(),
            paths: HashMap::default(),
            templates: HashMap::default(),
            conds: Vec::new(),
            imported: HashSet::default(),
            pending: Default::default(),
            force_space: false,
            at_statement_start: true,
            emitted_tokens: 0,
            template_depth: 0,
            template_instances: 0,
            recursive_template_instances: 0,
            recursive_bodies: Vec::new(),
            recursive_template_tokens: 0,
            recursion_stopped: false,
            recursive_includes_stopped: false,
            text: String::new(),
            stream: None,
            map: Vec::new(),
            expansions: Vec::new(),
            includes: Vec::new(),
            macro_infos: Vec::new(),
            path_infos: Vec::new(),
            template_infos: Vec::new(),
            inactive: Vec::new(),
            diagnostics: Vec::new(),
            braces: HashMap::default(),
            gave_up: false,
            budget: budget::UseBudget::default(),
            last_line_start: None,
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
        // AnyBody puts a model's output files in the `Output` folder beside its main file
        // (docs/language.md §2.6): AMMR keeps one there, and its AnyMoCap examples the files
        // AnyBody wrote.
        let output_dir = join_path(&main_dir, "Output");
        let host_paths = [
            ("ANYBODY_PATH_INSTALLDIR", "/AnyBody/Install"),
            ("ANYBODY_PATH_EXEDIR", "/AnyBody/Install/bin"),
            ("ANYBODY_PATH_MYFILES", "/AnyBody/MyFiles"),
            ("ANYBODY_PATH_OUTPUT", output_dir.as_str()),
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
        let file = self
            .db
            .add_virtual(format!("<define {name}>"), Arc::from(value));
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
                used: std::cell::Cell::new(false),
                site: None,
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

    fn finish(mut self) -> Unit {
        if let Some(mut stream) = self.stream.take() {
            stream.send_rest(&self.text);
        }
        self.unread_definitions();
        Unit {
            files: self.db.into_files(),
            main: self.main,
            text: Arc::new(self.text),
            map: SourceMap::new(self.map),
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

    /// An object-like `#define` in the main file's folder (the user's own files, not a body
    /// model's library) that nothing read, whose name is a slip of a macro the model does read
    /// (`BM_LEG_MODLE` for `BM_LEG_MODEL`): AnyBody accepts it silently and the setting it
    /// meant is left at its default, so it is a warning.
    fn unread_definitions(&mut self) {
        let main_dir = format!("{}/", parent_dir(&self.db.file(self.main).path));
        let read: Vec<&str> = self
            .macros
            .iter()
            .filter(|(name, definition)| definition.used.get() && name.len() >= 4)
            .map(|(name, _)| name.as_str())
            .collect();
        let mut found = Vec::new();
        for (name, definition) in &self.macros {
            let Some((file, range)) = &definition.site else {
                continue;
            };
            // A function-like macro is a utility, which a model may define and not call.
            if definition.used.get()
                || definition.params.is_some()
                || name.len() < 4
                || !self.db.file(*file).path.starts_with(&main_dir)
            {
                continue;
            }
            let lowered = name.to_lowercase();
            let letters =
                |text: &str| -> String { text.chars().filter(|c| !c.is_ascii_digit()).collect() };
            let near = read
                .iter()
                // Names that differ in their digits only are a numbered family
                // (`MARKER_POS_2` beside `MARKER_POS_1`), not a slip.
                .filter(|candidate| letters(candidate) != letters(name))
                .filter_map(|candidate| {
                    let distance =
                        crate::catalog::levenshtein_within(&lowered, &candidate.to_lowercase(), 2)?;
                    Some((distance, *candidate))
                })
                .min();
            if let Some((_, near)) = near {
                found.push(Diagnostic::warning(
                    *file,
                    range.clone(),
                    "possible-typo",
                    format!("'{name}' is defined but nothing reads it. Did you mean '{near}'?"),
                ));
            }
        }
        found.sort_by_key(|diagnostic| (diagnostic.file, diagnostic.range.start));
        self.diagnostics.extend(found);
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
}

#[cfg(test)]
mod tests;
