/*
 * External scanner for AnyScript: the two tokens that depend on line ends, which the rest of the
 * grammar treats as whitespace.
 *
 *   PREPROC_ARG  the replacement text of a `#define` (or the argument of an unknown `#word`): the
 *                rest of the line, `\` + newline continuing it, up to a comment or the line end.
 *   PREPROC_END  the end of a line-bounded directive (`#define`, `#path`, `#if`): a newline, or
 *                the end of the file.
 *
 * The scanner keeps no state.
 */

#include "tree_sitter/parser.h"

#include <stdbool.h>

enum TokenType {
  PREPROC_ARG,
  PREPROC_END,
  ERROR_SENTINEL,
};

void *tree_sitter_anyscript_external_scanner_create(void) { return NULL; }

void tree_sitter_anyscript_external_scanner_destroy(void *payload) { (void)payload; }

unsigned tree_sitter_anyscript_external_scanner_serialize(void *payload, char *buffer) {
  (void)payload;
  (void)buffer;
  return 0;
}

void tree_sitter_anyscript_external_scanner_deserialize(void *payload, const char *buffer,
                                                        unsigned length) {
  (void)payload;
  (void)buffer;
  (void)length;
}

static inline bool is_line_end(int32_t c) { return c == '\n' || c == '\r'; }

static inline bool is_blank(int32_t c) { return c == ' ' || c == '\t' || c == '\f' || c == '\v'; }

static bool scan_end(TSLexer *lexer) {
  if (lexer->eof(lexer)) {
    lexer->mark_end(lexer);
    lexer->result_symbol = PREPROC_END;
    return true;
  }
  if (lexer->lookahead == '\r') {
    lexer->advance(lexer, false);
  }
  if (lexer->lookahead == '\n') {
    lexer->advance(lexer, false);
  }
  lexer->mark_end(lexer);
  lexer->result_symbol = PREPROC_END;
  return true;
}

bool tree_sitter_anyscript_external_scanner_scan(void *payload, TSLexer *lexer,
                                                 const bool *valid_symbols) {
  (void)payload;
  // In error recovery every symbol is valid: let the internal lexer decide.
  if (valid_symbols[ERROR_SENTINEL]) {
    return false;
  }
  if (!valid_symbols[PREPROC_ARG] && !valid_symbols[PREPROC_END]) {
    return false;
  }

  bool skipped_blank = false;
  while (is_blank(lexer->lookahead)) {
    lexer->advance(lexer, true);
    skipped_blank = true;
  }

  if (lexer->eof(lexer) || is_line_end(lexer->lookahead)) {
    return valid_symbols[PREPROC_END] && scan_end(lexer);
  }

  if (!valid_symbols[PREPROC_ARG]) {
    return false;
  }
  // `#define F(a) ...`: the parameter list touches the name; the grammar lexes it.
  if (lexer->lookahead == '(' && !skipped_blank) {
    return false;
  }

  // The argument runs to the end of the line. It ends before a comment, and trailing blanks are
  // not part of it: `mark_end` follows the last character that is not blank.
  bool has_content = false;
  while (!lexer->eof(lexer) && !is_line_end(lexer->lookahead)) {
    int32_t c = lexer->lookahead;
    if (c == '/') {
      lexer->advance(lexer, false);
      if (lexer->lookahead == '/' || lexer->lookahead == '*') {
        break;
      }
      has_content = true;
      lexer->mark_end(lexer);
      continue;
    }
    if (c == '\\') {
      lexer->advance(lexer, false);
      if (lexer->lookahead == '\r') {
        lexer->advance(lexer, false);
      }
      if (lexer->lookahead == '\n') {
        lexer->advance(lexer, false);
        continue;
      }
      has_content = true;
      lexer->mark_end(lexer);
      continue;
    }
    if (c == '"') {
      // A string in the replacement text may hold `//` (a URL): step over it whole.
      lexer->advance(lexer, false);
      while (!lexer->eof(lexer) && !is_line_end(lexer->lookahead) && lexer->lookahead != '"') {
        lexer->advance(lexer, false);
      }
      if (lexer->lookahead == '"') {
        lexer->advance(lexer, false);
      }
      has_content = true;
      lexer->mark_end(lexer);
      continue;
    }
    lexer->advance(lexer, false);
    if (!is_blank(c)) {
      has_content = true;
      lexer->mark_end(lexer);
    }
  }
  if (!has_content) {
    return false;
  }
  lexer->result_symbol = PREPROC_ARG;
  return true;
}
