//! Text at the edges of the engine: decoding file bytes to text, and converting byte offsets to
//! 1-based lines and columns (in bytes or UTF-16 code units). No IO: callers read the files.

/// Decodes the contents of an AnyScript file.
///
/// A UTF-8 byte-order mark is dropped. Valid UTF-8 is taken as it is; anything else is read as
/// Latin-1 (ISO 8859-1), where every byte is the character of the same number, so decoding never
/// fails and every byte survives. Line ends are kept as they are (CRLF stays CRLF).
pub fn decode(bytes: &[u8]) -> String {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    match std::str::from_utf8(bytes) {
        Ok(text) => text.to_owned(),
        Err(_) => bytes.iter().map(|&byte| char::from(byte)).collect(),
    }
}

/// A 1-based line and column.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct LineCol {
    /// Line number, 1-based.
    pub line: u32,
    /// Column, 1-based, in the unit of the function that returned it (bytes or UTF-16 units).
    pub column: u32,
}

/// The start offsets of the lines of one text, to turn byte offsets into lines and columns.
///
/// Lines end at `\n`; a `\r` before it belongs to the line it ends, so CRLF and LF files give
/// the same line numbers. Building the index is one pass over the text; each lookup is a binary
/// search.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LineIndex {
    /// Byte offset of the first character of each line; `line_starts[0] == 0`.
    line_starts: Vec<usize>,
    /// Length of the text in bytes.
    len: usize,
}

impl LineIndex {
    /// Indexes the lines of `text`.
    pub fn new(text: &str) -> Self {
        let mut line_starts = vec![0];
        line_starts.extend(
            text.bytes()
                .enumerate()
                .filter(|&(_, byte)| byte == b'\n')
                .map(|(offset, _)| offset + 1),
        );
        LineIndex {
            line_starts,
            len: text.len(),
        }
    }

    /// The number of lines; a text that ends with `\n` has an empty last line after it.
    pub fn line_count(&self) -> usize {
        self.line_starts.len()
    }

    /// The byte offset where the 1-based `line` starts, or `None` past the last line.
    pub fn line_start(&self, line: u32) -> Option<usize> {
        let index = usize::try_from(line).ok()?.checked_sub(1)?;
        self.line_starts.get(index).copied()
    }

    /// The byte range of the 1-based `line` without its line end (`\n` or `\r\n`), or `None`
    /// past the last line. Needs the same `text` the index was built from.
    pub fn line_range(&self, text: &str, line: u32) -> Option<std::ops::Range<usize>> {
        let start = self.line_start(line)?;
        let next = self.line_start(line.saturating_add(1)).unwrap_or(self.len);
        let mut end = next;
        if end > start && text.as_bytes().get(end - 1) == Some(&b'\n') {
            end -= 1;
            if end > start && text.as_bytes().get(end - 1) == Some(&b'\r') {
                end -= 1;
            }
        }
        Some(start..end)
    }

    /// The 1-based line and 1-based byte column of `offset`. Offsets past the end of the text
    /// count as the end of the text.
    pub fn line_col(&self, offset: usize) -> LineCol {
        let offset = offset.min(self.len);
        let (index, start) = self.line_of(offset);
        LineCol {
            line: to_u32(index + 1),
            column: to_u32(offset - start + 1),
        }
    }

    /// The 1-based line and 1-based UTF-16 column of `offset` (the column LSP clients count by
    /// default). An offset inside a multi-byte character counts as that character's start. Needs
    /// the same `text` the index was built from.
    pub fn line_col_utf16(&self, text: &str, offset: usize) -> LineCol {
        let mut offset = offset.min(self.len).min(text.len());
        while !text.is_char_boundary(offset) {
            offset -= 1;
        }
        let (index, start) = self.line_of(offset);
        let units: usize = text[start..offset].chars().map(char::len_utf16).sum();
        LineCol {
            line: to_u32(index + 1),
            column: to_u32(units + 1),
        }
    }

    /// The 0-based index of the line holding `offset`, and that line's start offset.
    fn line_of(&self, offset: usize) -> (usize, usize) {
        let index = self.line_starts.partition_point(|&start| start <= offset) - 1;
        (index, self.line_starts[index])
    }
}

/// Lines and columns fit in `u32` for any file the engine is given (under 4 GiB).
fn to_u32(value: usize) -> u32 {
    u32::try_from(value).unwrap_or(u32::MAX)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decode_strips_bom_and_keeps_utf8() {
        assert_eq!(decode(b"\xEF\xBB\xBFMain = {};"), "Main = {};");
        assert_eq!(decode("// å\n".as_bytes()), "// å\n");
    }

    #[test]
    fn decode_falls_back_to_latin1() {
        // 0xE5 is `å` in Latin-1 and not valid UTF-8 on its own.
        assert_eq!(decode(b"// \xE5\r\n"), "// å\r\n");
    }

    #[test]
    fn line_col_counts_bytes_and_utf16() {
        let text = "a\r\n// é𝄞x\nlast";
        let index = LineIndex::new(text);
        assert_eq!(index.line_count(), 3);
        assert_eq!(index.line_col(0), LineCol { line: 1, column: 1 });
        // `\r` belongs to line 1.
        assert_eq!(index.line_col(1), LineCol { line: 1, column: 2 });
        let x = text.find('x').unwrap();
        // "// " is 3 bytes, é 2 bytes, 𝄞 4 bytes: byte column 10; UTF-16: 3 + 1 + 2 = 6 units.
        assert_eq!(
            index.line_col(x),
            LineCol {
                line: 2,
                column: 10
            }
        );
        assert_eq!(
            index.line_col_utf16(text, x),
            LineCol { line: 2, column: 7 }
        );
        assert_eq!(
            index.line_col(text.len() + 10),
            LineCol { line: 3, column: 5 }
        );
    }

    #[test]
    fn line_range_drops_line_ends() {
        let text = "ab\r\ncd\n\nef";
        let index = LineIndex::new(text);
        let lines: Vec<&str> = (1..=4)
            .map(|line| &text[index.line_range(text, line).unwrap()])
            .collect();
        assert_eq!(lines, ["ab", "cd", "", "ef"]);
        assert_eq!(index.line_range(text, 5), None);
        assert_eq!(index.line_start(0), None);
    }

    #[test]
    fn utf16_inside_a_character_counts_its_start() {
        let text = "é";
        let index = LineIndex::new(text);
        assert_eq!(
            index.line_col_utf16(text, 1),
            LineCol { line: 1, column: 1 }
        );
    }
}
