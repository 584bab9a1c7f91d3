//! One replacement in a text, and how it moves the offsets that point into the text.
//!
//! The incremental analysis (`analysis::analyze_after` in the model crate) patches a previous analysis
//! instead of rebuilding it; every range that it keeps (in the edited file, or in the unit) is
//! moved with [`TextEdit::shift_range`].

use std::ops::Range;

/// `old_text[start..old_end]` was replaced by `new_text[start..new_end]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TextEdit {
    /// Where the replacement starts (the same in both texts).
    pub start: usize,
    /// End of the replaced text in the old text.
    pub old_end: usize,
    /// End of the replacement in the new text.
    pub new_end: usize,
}

impl TextEdit {
    /// The edit that turns `old` into `new`: the common prefix and suffix stay, the middle is
    /// replaced (on character boundaries).
    pub fn between(old: &str, new: &str) -> TextEdit {
        let mut prefix = old
            .bytes()
            .zip(new.bytes())
            .take_while(|(a, b)| a == b)
            .count();
        while !old.is_char_boundary(prefix) || !new.is_char_boundary(prefix) {
            prefix -= 1;
        }
        let max_suffix = old.len().min(new.len()) - prefix;
        let mut suffix = old
            .bytes()
            .rev()
            .zip(new.bytes().rev())
            .take(max_suffix)
            .take_while(|(a, b)| a == b)
            .count();
        while !old.is_char_boundary(old.len() - suffix) || !new.is_char_boundary(new.len() - suffix)
        {
            suffix -= 1;
        }
        TextEdit {
            start: prefix,
            old_end: old.len() - suffix,
            new_end: new.len() - suffix,
        }
    }

    /// How much longer the new text is (negative when shorter).
    pub fn delta(&self) -> isize {
        self.new_end as isize - self.old_end as isize
    }

    /// Whether nothing changed.
    pub fn is_empty(&self) -> bool {
        self.start == self.old_end && self.start == self.new_end
    }

    /// Where the start of a range at `offset` of the old text is in the new text. At an
    /// insertion point a range that starts there is taken to follow the inserted text.
    pub fn shift_start(&self, offset: usize) -> usize {
        if offset >= self.old_end {
            offset.saturating_add_signed(self.delta())
        } else {
            // Inside the replaced text: kept, but never past the text that replaced it (a
            // deletion at the end of a file would otherwise leave it past the end).
            offset.min(self.new_end.max(self.start))
        }
    }

    /// Where the end of a range at `offset` of the old text is in the new text. At an
    /// insertion point a range that ends there is taken to precede the inserted text.
    pub fn shift_end(&self, offset: usize) -> usize {
        if offset >= self.old_end && offset > self.start {
            offset.saturating_add_signed(self.delta())
        } else if offset > self.start {
            offset.min(self.new_end)
        } else {
            offset
        }
    }

    /// A range of the old text, moved into the new text (ranges inside the replaced text keep
    /// their start and stay non-empty only if they reach past it).
    pub fn shift_range(&self, range: Range<usize>) -> Range<usize> {
        let start = self.shift_start(range.start);
        let end = self.shift_end(range.end).max(start);
        start..end
    }

    /// [`Self::shift_range`] for the `u32` ranges of the unit.
    pub fn shift_range32(&self, range: Range<u32>) -> Range<u32> {
        let shifted = self.shift_range(range.start as usize..range.end as usize);
        shifted.start as u32..shifted.end as u32
    }

    /// Whether `range` of the old text holds the whole replaced text.
    pub fn within(&self, range: &Range<usize>) -> bool {
        range.start <= self.start && self.old_end <= range.end
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_range_inside_a_deletion_stays_inside_the_new_text() {
        // "abcdef" -> "abcd": a range on "ef" must not point past the end of "abcd".
        let edit = TextEdit::between("abcdef", "abcd");
        assert_eq!(edit.shift_range(4..6), 4..4);
        assert_eq!(edit.shift_range(5..6), 4..4);
        // A shorter replacement in the middle: "abXYZef" -> "abQef".
        let edit = TextEdit::between("abXYZef", "abQef");
        assert_eq!(edit.shift_range(3..5), 3..3);
        assert_eq!(edit.shift_range(2..4), 2..3);
        assert_eq!(edit.shift_range(5..7), 3..5);
    }

    #[test]
    fn between_finds_the_replaced_middle() {
        let edit = TextEdit::between("abc 12 def", "abc 1x2 def");
        assert_eq!((edit.start, edit.old_end, edit.new_end), (5, 5, 6));
        let edit = TextEdit::between("same", "same");
        assert!(edit.is_empty());
        let edit = TextEdit::between("aé", "aè");
        assert_eq!((edit.start, edit.old_end, edit.new_end), (1, 3, 3));
    }

    #[test]
    fn ranges_after_the_edit_move_and_ranges_before_stay() {
        // "x = 1;" -> "x = 10;": insertion at 5.
        let edit = TextEdit {
            start: 5,
            old_end: 5,
            new_end: 6,
        };
        assert_eq!(edit.shift_range(0..1), 0..1);
        assert_eq!(
            edit.shift_range(4..5),
            4..5,
            "the `1` ends at the insertion point"
        );
        assert_eq!(edit.shift_range(5..6), 6..7, "the `;` starts there");
        assert_eq!(edit.shift_range(0..6), 0..7, "the statement holds the edit");
        let edit = TextEdit {
            start: 4,
            old_end: 6,
            new_end: 4,
        };
        assert_eq!(edit.shift_range(6..8), 4..6);
        assert_eq!(edit.shift_range(0..8), 0..6);
    }
}
