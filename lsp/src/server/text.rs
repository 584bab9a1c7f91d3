//! Positions at the edge: LSP positions (line, character in the negotiated encoding) to byte
//! offsets and back, over ropey documents and over plain file text. The engine speaks bytes;
//! only this module knows about UTF-16.

use ropey::Rope;
use tower_lsp_server::ls_types::{Position, Range};

/// How the client counts characters in a line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Encoding {
    /// Bytes of UTF-8 (when the client offers it).
    Utf8,
    /// UTF-16 code units (the LSP default).
    Utf16,
}

/// The byte offset of an LSP position in a rope; positions past the end of a line or of the
/// document clamp to the end.
pub fn rope_offset(rope: &Rope, position: Position, encoding: Encoding) -> usize {
    let line = position.line as usize;
    if line >= rope.len_lines() {
        return rope.len_bytes();
    }
    let line_start_char = rope.line_to_char(line);
    let line_slice = rope.line(line);
    // Characters of the line without its line end.
    let mut line_chars = line_slice.len_chars();
    while line_chars > 0 {
        let c = line_slice.char(line_chars - 1);
        if c == '\n' || c == '\r' {
            line_chars -= 1;
        } else {
            break;
        }
    }
    let wanted = position.character as usize;
    let mut units = 0;
    let mut chars = 0;
    for c in line_slice.chars().take(line_chars) {
        let width = match encoding {
            Encoding::Utf8 => c.len_utf8(),
            Encoding::Utf16 => c.len_utf16(),
        };
        if units + width > wanted {
            break;
        }
        units += width;
        chars += 1;
    }
    rope.char_to_byte(line_start_char + chars)
}

/// The LSP position of a byte offset in a rope.
pub fn rope_position(rope: &Rope, offset: usize, encoding: Encoding) -> Position {
    let offset = offset.min(rope.len_bytes());
    let char_index = rope.byte_to_char(offset);
    let line = rope.char_to_line(char_index);
    let line_start = rope.line_to_char(line);
    let character = match encoding {
        Encoding::Utf8 => offset - rope.char_to_byte(line_start),
        Encoding::Utf16 => rope.char_to_utf16_cu(char_index) - rope.char_to_utf16_cu(line_start),
    };
    Position::new(line as u32, character as u32)
}

/// The LSP position of a byte offset in plain text with its line index.
pub fn text_position(
    text: &str,
    lines: &engine::text::LineIndex,
    offset: usize,
    encoding: Encoding,
) -> Position {
    let lc = match encoding {
        Encoding::Utf8 => lines.line_col(offset),
        Encoding::Utf16 => lines.line_col_utf16(text, offset),
    };
    Position::new(lc.line.saturating_sub(1), lc.column.saturating_sub(1))
}

/// The LSP range of a byte range in plain text.
pub fn text_range(
    text: &str,
    lines: &engine::text::LineIndex,
    range: std::ops::Range<usize>,
    encoding: Encoding,
) -> Range {
    Range::new(
        text_position(text, lines, range.start, encoding),
        text_position(text, lines, range.end, encoding),
    )
}

/// The byte offset of an LSP position in plain text.
pub fn text_offset(text: &str, position: Position, encoding: Encoding) -> usize {
    rope_offset(&Rope::from_str(text), position, encoding)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utf16_and_utf8_columns_round_trip() {
        let rope = Rope::from_str("a\r\n// é𝄞x\nlast");
        let x = "a\r\n// é𝄞x".len() - 1;
        assert_eq!(rope_position(&rope, x, Encoding::Utf8), Position::new(1, 9));
        assert_eq!(
            rope_position(&rope, x, Encoding::Utf16),
            Position::new(1, 6)
        );
        assert_eq!(rope_offset(&rope, Position::new(1, 6), Encoding::Utf16), x);
        assert_eq!(rope_offset(&rope, Position::new(1, 9), Encoding::Utf8), x);
        // Past the end of a line: the end of that line, before its line end.
        assert_eq!(rope_offset(&rope, Position::new(0, 40), Encoding::Utf16), 1);
        assert_eq!(
            rope_offset(&rope, Position::new(9, 0), Encoding::Utf16),
            rope.len_bytes()
        );
    }
}
