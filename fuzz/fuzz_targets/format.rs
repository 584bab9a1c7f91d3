//! The formatter: formatting is idempotent (format(format(x)) == format(x)), changes only
//! whitespace (the other characters stay, in order), and its edits (whole document and a
//! range) lie inside the text and give the formatted text.
#![no_main]

use engine::format::{FormatOptions, format, format_edits, format_range};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&choice, body)) = data.split_first() else {
        return;
    };
    let text = engine::text::decode(body);
    let options = FormatOptions {
        indent_width: usize::from(choice % 5).max(1),
        use_tabs: choice & 0x80 != 0,
    };
    anyscript_fuzz::on_big_stack(|| check(&text, &options, choice));
});

fn non_blank(text: &str) -> impl Iterator<Item = char> + '_ {
    text.chars().filter(|c| !c.is_whitespace())
}

fn check(text: &str, options: &FormatOptions, choice: u8) {
    let once = format(text, options);
    assert!(
        non_blank(text).eq(non_blank(&once)),
        "formatting changed more than whitespace"
    );
    let twice = format(&once, options);
    assert_eq!(once, twice, "formatting is not idempotent");

    let mut edited = text.to_owned();
    let mut edits = format_edits(text, options);
    edits.sort_by_key(|edit| std::cmp::Reverse(edit.range.start));
    for edit in &edits {
        assert!(edit.range.start <= edit.range.end && edit.range.end <= text.len());
        edited.replace_range(edit.range.clone(), &edit.new_text);
    }
    assert_eq!(edited, once, "the edits do not give the formatted text");

    let start = usize::from(choice) * text.len() / 256;
    for edit in format_range(text, start..start + text.len() / 3, options) {
        assert!(edit.range.start <= edit.range.end && edit.range.end <= text.len());
        assert!(text.is_char_boundary(edit.range.start) && text.is_char_boundary(edit.range.end));
    }
}
