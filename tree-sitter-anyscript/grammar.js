/**
 * @file AnyScript grammar for tree-sitter
 * @license MIT
 *
 * AnyScript is the modelling language of the AnyBody Modeling System. This grammar parses one
 * file on its own, as an editor sees it. Two facts shape it:
 *
 * - Files are fragments. `#include` splices a file into the middle of a body or an array, so a
 *   file may be a list of statements or a list of array elements.
 * - Directives are token-bounded, not line-bounded: `{#include "x.any"};`, `#endif#endif`,
 *   `Axes0 = A #if C * B #endif;`. So every directive is an *extra*: a named node that may stand
 *   between any two tokens. Conditional branches are not nested in the tree; the engine's
 *   preprocessor pairs `#if`/`#else`/`#endif` and decides them before the unit parse.
 */

/// <reference types="tree-sitter-cli/dsl" />
// @ts-check

const PREC = {
  or: 1, // |  ||
  and: 2, // &  &&
  compare: 3, // == != < > <= >=
  additive: 4, // + -
  multiplicative: 5, // * /
  unary: 6, // -x +x !x &path
  power: 7, // x^y (right-associative, binds tighter than a unary minus on its left)
  postfix: 8, // f(x) a[i] a.b a'
};

// `§` (documentation markup in the tutorial snippets) may split a name: `Any§Opt§Study`.
const IDENT = /[A-Za-z_][A-Za-z0-9_\u00a7]*/;

/**
 * A directive keyword: `#`, optional blanks, the word. A keyword must not run into an identifier
 * character (`#ifdefX` is no `#ifdef`), which the longest-match rule of the lexer guarantees
 * against the generic `#word` token of `preproc_call`.
 * @param {string} word
 */
function directive(word) {
  return alias(new RegExp('#[ \\t]*' + word), '#' + word);
}

/**
 * Comma-separated list with an optional trailing comma (the corpus has trailing commas in
 * arrays, call arguments and template parameter lists).
 * @param {RuleOrLiteral} rule
 */
function commaSep(rule) {
  return optional(seq(rule, repeat(seq(',', rule)), optional(',')));
}

/** @param {RuleOrLiteral} rule */
function commaSep1(rule) {
  return seq(rule, repeat(seq(',', rule)), optional(','));
}

export default grammar({
  name: 'anyscript',

  word: $ => $.identifier,

  externals: $ => [
    // The rest of a `#define` line: the macro's replacement text, `\` continuations included,
    // up to a comment or the end of the line.
    $.preproc_arg,
    // The end of a line-bounded directive (`#define`, `#path`, `#if`): a newline, or the end of
    // the file.
    $._preproc_end,
    // Never produced: lets the scanner see that the parser is recovering from an error.
    $._error_sentinel,
  ],

  extras: $ => [
    /\s/,
    // `§` marks highlighted text in the tutorial snippets and may stand anywhere: not AnyScript.
    /\u00a7/,
    $.comment,
    $.doc_comment,
    $.preproc_include,
    $.preproc_import,
    $.preproc_path,
    $.preproc_def,
    $.preproc_function_def,
    $.preproc_undef,
    $.preproc_if,
    $.preproc_ifdef,
    $.preproc_ifpathexists,
    $.preproc_else,
    $.preproc_endif,
    $.preproc_call,
  ],

  supertypes: $ => [$._statement, $._expression],

  inline: $ => [$._name, $._value],

  // Every conflict comes from one fact: after `{` (and at the start of a file, which may be a
  // fragment of an array) the parser cannot yet know whether it reads an object body or an array.
  conflicts: $ => [
    // `{A &B = .X;}` declares a reference; `{A & B}` is an array of one binary expression.
    [$._type_name, $._expression],
    // `{F(x) = {...};}` re-opens what a macro declares; `{F(x)}` is an array of one call.
    [$.macro_call, $._expression],
    // `{X}` is an array of one name, or a body holding the bare macro statement `X`.
    [$._trailing_macro, $._expression],
    // `{}` is an empty body or an empty array.
    [$.body, $.array],
  ],

  rules: {
    source_file: $ => choice(
      seq(repeat($._statement), optional(alias($._trailing_macro, $.macro_statement))),
      // A file included inside an array literal: a bare element list.
      seq(alias($._element_list, $.element_list)),
    ),

    // Least preferred: a file is a fragment of an array only when it cannot be statements.
    _element_list: $ => prec.dynamic(-20, commaSep1($._expression)),

    // ------------------------------------------------------------------ statements

    _statement: $ => choice(
      $.declaration,
      $.assignment,
      $.var_member,
      $.class_template_definition,
      $.macro_statement,
      $.empty_statement,
    ),

    empty_statement: _ => ';',

    /**
     * `AnyVar a = 1;`, `AnySeg S = {...};`, `AnyFolder &R = .X;`, `Tpl I(A = 1) = {};`,
     * `AnyObjectPtr P ??= &X;`, `#var AnyVar V = 2;`, `#var AnyObjectPtr Required;`.
     */
    declaration: $ => seq(
      optional(field('modifier', $.var_modifier)),
      field('type', $._type_name),
      optional(field('reference', '&')),
      field('name', $._name),
      optional(field('arguments', $.template_arguments)),
      optional(seq(
        field('operator', choice('=', '??=')),
        field('value', $._value),
      )),
      ';',
    ),

    /**
     * `Mass = 2;`, `Main = {...};` (re-open), `Main.A.B = {...};`, `a.b ??= 1;`,
     * `#var sRel = {0,0,0};`, `#var Member = #default;`, and `F(a) = {...};` where the
     * function-like macro `F` declares the object that the body re-opens.
     */
    assignment: $ => seq(
      optional(field('modifier', $.var_modifier)),
      // `.X = {...};` re-opens a relative path: it appears when a template argument that holds
      // a path is re-opened in the template's body.
      field('left', choice($._name, $.path, $.scoped_path, $.macro_call)),
      field('operator', choice('=', '??=')),
      field('value', $._value),
      ';',
    ),

    /** `#var FileName;` in a class template: a member the instance must assign. */
    var_member: $ => seq(
      field('modifier', $.var_modifier),
      field('left', choice($._name, $.path)),
      ';',
    ),

    var_modifier: _ => '#var',

    // A stringified template argument stands only as a whole value (`= #__NAME__;`): anywhere
    // else `#word` is an unknown directive.
    _value: $ => choice($.body, $._expression, $.default_value, $.stringify_expression),

    default_value: _ => '#default',

    /** `{ statements }`: the body of an object, or a re-opened folder. */
    body: $ => prec.dynamic(1, seq(
      '{',
      repeat($._statement),
      optional(alias($._trailing_macro, $.macro_statement)),
      '}',
    )),


    // A pasted class name (`_PRE##CLASS_TEMPLATE`) stays a `concatenated_identifier`.
    _type_name: $ => choice(
      alias($.identifier, $.type_identifier),
      $.concatenated_identifier,
      $.placeholder,
    ),

    /** Parentheses of a template instance: `(ARG = value, ...)`, always named. */
    template_arguments: $ => seq('(', commaSep($.template_argument), ')'),

    template_argument: $ => seq(
      field('name', $._name),
      '=',
      field('value', $._expression),
    ),

    /**
     * `#class_template Name (P1, P2 = default, AnyRefFrame &P3, __CLASS__ = AnySeg) { body };`
     */
    class_template_definition: $ => seq(
      '#class_template',
      field('name', $._name),
      optional(field('parameters', $.template_parameters)),
      optional('='),
      field('body', $.body),
      ';',
    ),

    template_parameters: $ => seq('(', commaSep($.template_parameter), ')'),

    template_parameter: $ => seq(
      optional(seq(
        field('type', $._type_name),
        optional(field('reference', '&')),
      )),
      field('name', $._name),
      optional(seq('=', field('default', $._expression))),
    ),

    /**
     * A macro used as a statement: `_CODE_MACRO_(x)` and `EXCLUDE_MUSCLE_METABOLISM` with no
     * `;`, `SET_DEFAULT_ACTUATOR_VOLUME;`, `OPERATION_DISPLAY_PRIORITY(PriorityLow);`.
     */
    macro_statement: $ => prec.right(choice(
      seq($._name, ';'),
      // `{f(x)}` is an array of one call rather than a body holding a macro: in the unit,
      // where macros are expanded, a call left in braces is a function call.
      prec.dynamic(-10, seq($.macro_call, optional(';'))),
    )),

    // A bare macro name without `;` stands only last in a body or file (it always does in the
    // corpus). Anywhere else `A B` would make every declaration ambiguous, and the parser would
    // fork on each one. It loses against an array element when both fit: `{Off}` is an array.
    _trailing_macro: $ => prec.dynamic(-10, $._name),

    /** `F(x)`, or `Kinematics.F(x)` where `F` expands to member assignments of `Kinematics`. */
    macro_call: $ => seq(
      field('macro', choice($._name, $.path)),
      field('arguments', $.argument_list),
    ),

    // ------------------------------------------------------------------ expressions

    _expression: $ => choice(
      $.identifier,
      $.concatenated_identifier,
      $.path,
      $.scoped_path,
      $.number,
      $.string,
      $.array,
      $.parenthesized_expression,
      $.member_expression,
      $.call_expression,
      $.index_expression,
      $.transpose_expression,
      $.unary_expression,
      $.pointer_expression,
      $.binary_expression,
      $.placeholder,
    ),

    /**
     * `Main.Model.Segs`, `Kinematics.SolverType`: a dotted name, one token. Paths are the most
     * frequent construct of AnyScript, and one token for a path instead of 2n-1 makes the parse
     * 40 % faster; the engine splits the segments at the dots. `a . b`, with blanks, is a
     * `member_expression`.
     */
    path: _ => token(seq(IDENT, repeat1(seq('.', IDENT)))),

    /**
     * `.X`, `..Segs.UpperArm.ElbowNode`: a path relative to the current scope. Each leading dot
     * climbs one level.
     */
    // (`§` is documentation markup of the tutorial snippets: `.§ArmModel§`.)
    scoped_path: $ => choice(
      token(seq(/\.+\u00a7?/, IDENT, repeat(seq('.', IDENT)))),
      // `.. Name`, with blanks after the dots (rare): the dots and the name are two tokens.
      seq(alias(/\.+/, $.scope_dots), choice($.identifier, $.path)),
    ),

    /** `f(x).y`, `a[0].b`, and `a .b.c` (blanks split a path: the member is then a path). */
    member_expression: $ => prec(PREC.postfix, seq(
      field('object', $._expression),
      '.',
      field('member', choice($._name, $.path)),
    )),

    call_expression: $ => prec(PREC.postfix, seq(
      field('function', $._expression),
      field('arguments', $.argument_list),
    )),

    argument_list: $ => seq('(', commaSep($._expression), ')'),

    index_expression: $ => prec(PREC.postfix, seq(
      field('object', $._expression),
      '[',
      field('index', $._expression),
      ']',
    )),

    transpose_expression: $ => prec(PREC.postfix, seq(
      field('operand', $._expression),
      '\'',
    )),

    unary_expression: $ => prec(PREC.unary, seq(
      field('operator', choice('-', '+', '!')),
      field('operand', $._expression),
    )),

    /** `&Main.Study.InverseDynamics`: a pointer to an object. */
    pointer_expression: $ => prec(PREC.unary, seq(
      '&',
      field('operand', $._expression),
    )),

    binary_expression: $ => {
      /** @type {[RuleOrLiteral, number][]} */
      const table = [
        ['+', PREC.additive],
        ['-', PREC.additive],
        ['*', PREC.multiplicative],
        ['/', PREC.multiplicative],
        ['==', PREC.compare],
        ['!=', PREC.compare],
        ['<', PREC.compare],
        ['>', PREC.compare],
        ['<=', PREC.compare],
        ['>=', PREC.compare],
        ['&', PREC.and],
        ['&&', PREC.and],
        ['|', PREC.or],
        ['||', PREC.or],
      ];
      return choice(
        ...table.map(([operator, precedence]) => prec.left(precedence, seq(
          field('left', $._expression),
          field('operator', operator),
          field('right', $._expression),
        ))),
        prec.right(PREC.power, seq(
          field('left', $._expression),
          field('operator', '^'),
          field('right', $._expression),
        )),
      );
    },

    parenthesized_expression: $ => seq('(', $._expression, ')'),

    /** `{1, 2, 3}`, `{{1,0,0},{0,1,0},{0,0,1}}`, `{&a, &b}`, `{}`. */
    array: $ => seq('{', commaSep($._expression), '}'),

    /** `#P` in a class-template body: the argument's text as a string. */
    stringify_expression: $ => seq('#', token.immediate(IDENT)),

    /** `NAME_PREFIX##_000`, `Set##MarkerName`: a name pasted together from template arguments. */
    concatenated_identifier: $ => seq(
      choice($.identifier, $.path, $.scoped_path),
      repeat1(choice(
        seq(token.immediate('##'), choice(
          alias(token.immediate(IDENT), $.identifier),
          alias(token.immediate(seq(IDENT, repeat1(seq('.', IDENT)))), $.path),
        )),
        // `Slot##3` is one token: a separate immediate number token would keep `number` out of
        // the lexer's error-recovery state.
        alias(token.immediate(/##[0-9]+/), $.number),
      )),
    ),

    _name: $ => choice($.identifier, $.concatenated_identifier, $.placeholder),

    /**
     * `<ObjectName>`, `<Insert name0>`: a slot that AnyBody's class inserter leaves for the user
     * to fill. Never valid in a model; parsed as a node so that the engine reports it as
     * "un-edited placeholder" rather than as a syntax error far away.
     */
    placeholder: _ => /<[A-Za-z][^<>\n\r;"]*>/,

    identifier: _ => IDENT,

    // `§` may split a number in the tutorial snippets (`0.5§8§`): documentation markup.
    number: _ => /(\d[\d\u00a7]*\.?[\d\u00a7]*|\.\d[\d\u00a7]*)([eE][+-]?\d+)?/,

    /**
     * `"..\Output\"`: no escapes (a backslash is a Windows path separator), no line breaks.
     * `<NAME>` inside a string is a path macro, expanded in `#include`, `#path` and
     * `#ifpathexists` strings.
     */
    string: $ => seq(
      '"',
      repeat(choice(
        // A `<` that opens no `<NAME>` is text (`"a < b"` is one piece).
        alias(token.immediate(prec(1, /([^"<\n\r]|<[^A-Za-z_"\n\r<])+/)), $.string_content),
        $.path_macro,
        alias(token.immediate(prec(1, '<')), $.string_content),
      )),
      token.immediate('"'),
    ),

    path_macro: _ => token.immediate(prec(2, /<[A-Za-z_][A-Za-z0-9_]*>/)),

    // ------------------------------------------------------------------ comments

    // The lexer picks the longest match, so the two comment tokens are kept disjoint by length:
    // `///x` and `///` are doc comments, `//x` and `////...` (a banner) are plain.
    comment: _ => token(choice(
      seq('//', /([^/\n\r][^\n\r]*)?/),
      seq('////', /[^\n\r]*/),
      seq('/*', /[^*]*\*+([^/*][^*]*\*+)*/, '/'),
    )),

    /** `/// text`, `///< text` (attaches to the preceding object), `/** text *\/`, `/**< *\/`. */
    doc_comment: _ => choice(
      token(seq('///', /([^/\n\r][^\n\r]*)?/)),
      // `/** x */` also matches the plain block comment, at the same length: precedence decides
      // (it must be on the token itself; inside one token it would only rank its alternatives).
      // `/**/` and `/*****` banners are plain.
      token(prec(1, seq('/**', /[^*/]([^*]|\*+[^*/])*\*+\//))),
    ),

    // ------------------------------------------------------------------ directives

    /** `#include "file.any"`: ends after its string, code may follow on the same line. */
    preproc_include: $ => seq(
      directive('include'),
      field('path', $.string),
    ),

    /** `#import "file.any"`: include once. */
    preproc_import: $ => seq(
      directive('import'),
      field('path', $.string),
    ),

    /** `#path NAME "<OTHER>/dir"`, `#path NAME "a/" + B`, `#path NAME OTHER_NAME`. */
    preproc_path: $ => seq(
      directive('path'),
      field('name', $.identifier),
      field('value', $._preproc_expression),
      $._preproc_end,
    ),

    /** `#define NAME`, `#define NAME replacement`, `\` continues the line. */
    preproc_def: $ => seq(
      directive('define'),
      field('name', $.identifier),
      optional(field('value', $.preproc_arg)),
      $._preproc_end,
    ),

    /** `#define F(a, b) replacement`: the `(` touches the name. */
    preproc_function_def: $ => seq(
      directive('define'),
      field('name', $.identifier),
      field('parameters', $.preproc_params),
      optional(field('value', $.preproc_arg)),
      $._preproc_end,
    ),

    preproc_params: $ => seq(
      token.immediate('('),
      commaSep($.identifier),
      ')',
    ),

    preproc_undef: $ => seq(
      directive('undef'),
      field('name', $.identifier),
    ),

    /** `#if expr` to the end of the line. */
    preproc_if: $ => seq(
      directive('if'),
      field('condition', $._preproc_expression),
      $._preproc_end,
    ),

    /** `#ifdef NAME`, `#ifndef NAME`. */
    preproc_ifdef: $ => seq(
      choice(directive('ifdef'), directive('ifndef')),
      field('name', $.identifier),
    ),

    /** `#ifpathexists "<DIR>/file"`, `#ifnpathexists NAME`. */
    preproc_ifpathexists: $ => seq(
      choice(directive('ifpathexists'), directive('ifnpathexists')),
      field('path', choice($.string, $.identifier)),
    ),

    preproc_else: _ => token(seq('#', /[ \t]*/, 'else')),

    preproc_endif: _ => token(seq('#', /[ \t]*/, 'endif')),

    /**
     * Any other `#word`: AMMR uses unknown directives on purpose, as a sentinel that fails the
     * load if a branch that should stay inactive is taken (`#ERROR_Not_implemented`).
     */
    preproc_call: $ => seq(
      field('directive', $.preproc_directive),
      optional(field('argument', $.preproc_arg)),
      $._preproc_end,
    ),

    preproc_directive: _ => token(prec(-1, /#[ \t]*[A-Za-z_][A-Za-z0-9_]*/)),

    _preproc_expression: $ => choice(
      $.identifier,
      $.number,
      $.string,
      alias($.preproc_parenthesized_expression, $.parenthesized_expression),
      alias($.preproc_unary_expression, $.unary_expression),
      alias($.preproc_binary_expression, $.binary_expression),
    ),

    preproc_parenthesized_expression: $ => seq('(', $._preproc_expression, ')'),

    preproc_unary_expression: $ => prec(PREC.unary, seq(
      field('operator', choice('!', '-', '+')),
      field('operand', $._preproc_expression),
    )),

    preproc_binary_expression: $ => {
      /** @type {[RuleOrLiteral, number][]} */
      const table = [
        ['+', PREC.additive],
        ['-', PREC.additive],
        ['*', PREC.multiplicative],
        ['/', PREC.multiplicative],
        ['==', PREC.compare],
        ['!=', PREC.compare],
        ['<', PREC.compare],
        ['>', PREC.compare],
        ['<=', PREC.compare],
        ['>=', PREC.compare],
        ['&', PREC.and],
        ['&&', PREC.and],
        ['|', PREC.or],
        ['||', PREC.or],
      ];
      return choice(...table.map(([operator, precedence]) => prec.left(precedence, seq(
        field('left', $._preproc_expression),
        field('operator', operator),
        field('right', $._preproc_expression),
      ))));
    },
  },
});
