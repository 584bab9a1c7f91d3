//! Edit distance for "did you mean" suggestions.
//!
//! A plain Levenshtein distance over `char`s is all the catalog needs; the names it compares are
//! short identifiers, so the quadratic algorithm with one row of memory is fast enough.

/// The Levenshtein distance between `a` and `b`: the least number of single-character
/// insertions, deletions and substitutions that turn one into the other.
pub fn levenshtein(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let above = row[j + 1];
            let substitution = diagonal + usize::from(ca != cb);
            row[j + 1] = substitution.min(above + 1).min(row[j] + 1);
            diagonal = above;
        }
    }
    row[b.len()]
}

/// The Levenshtein distance between `a` and `b` if it is at most `bound`, else `None`; it
/// costs `O(len(a) · len(b))` at most, but gives up early: at once when the lengths alone differ
/// by more than `bound`, and as soon as a whole row of the table exceeds it. A misspelling
/// search compares one name with every class or member, and a long pasted name must not cost
/// the full table against each.
pub fn levenshtein_within(a: &str, b: &str, bound: usize) -> Option<usize> {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    if a.len().abs_diff(b.len()) > bound {
        return None;
    }
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, &ca) in a.iter().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        let mut row_min = row[0];
        for (j, &cb) in b.iter().enumerate() {
            let above = row[j + 1];
            let substitution = diagonal + usize::from(ca != cb);
            row[j + 1] = substitution.min(above + 1).min(row[j] + 1);
            row_min = row_min.min(row[j + 1]);
            diagonal = above;
        }
        if row_min > bound {
            // Every path to the last cell goes through this row, and no cell decreases along it.
            return None;
        }
    }
    Some(row[b.len()]).filter(|distance| *distance <= bound)
}

/// The largest edit distance at which `name` still counts as a misspelling of a candidate:
/// two edits, or a third of the name's length for long names.
pub fn max_suggestion_distance(name: &str) -> usize {
    (name.chars().count() / 3).max(2)
}

/// The candidate closest to `name` by case-insensitive edit distance, if one is within
/// [`max_suggestion_distance`]. A candidate that differs from `name` only in case wins outright;
/// ties go to the candidate listed first.
pub fn closest<'a, I>(name: &str, candidates: I) -> Option<&'a str>
where
    I: IntoIterator<Item = &'a str>,
{
    let lowered = name.to_lowercase();
    let limit = max_suggestion_distance(name);
    let mut best: Option<(usize, &'a str)> = None;
    for candidate in candidates {
        if candidate == name {
            continue;
        }
        // Only a strictly closer candidate can replace the best one so far.
        let bound = best.map_or(limit, |(d, _)| d.saturating_sub(1));
        if best.is_some_and(|(d, _)| d == 0) {
            break;
        }
        if let Some(distance) = levenshtein_within(&lowered, &candidate.to_lowercase(), bound) {
            best = Some((distance, candidate));
        }
    }
    best.map(|(_, candidate)| candidate)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances() {
        assert_eq!(levenshtein("", ""), 0);
        assert_eq!(levenshtein("abc", ""), 3);
        assert_eq!(levenshtein("", "abc"), 3);
        assert_eq!(levenshtein("kitten", "sitting"), 3);
        assert_eq!(levenshtein("AnySeg", "AnySeg"), 0);
        assert_eq!(levenshtein("AnySge", "AnySeg"), 2);
        assert_eq!(levenshtein("Ångström", "Angstrom"), 2);
    }

    #[test]
    fn bounded_distances_agree_with_the_full_table() {
        let words = [
            "",
            "a",
            "abc",
            "kitten",
            "sitting",
            "AnySeg",
            "AnySge",
            "Ångström",
            "Angstrom",
        ];
        for a in words {
            for b in words {
                let full = levenshtein(a, b);
                for bound in 0..8 {
                    let expected = (full <= bound).then_some(full);
                    assert_eq!(levenshtein_within(a, b, bound), expected, "{a} {b} {bound}");
                }
            }
        }
    }

    #[test]
    fn a_long_name_is_no_misspelling_of_a_short_one() {
        let long = format!("AnyR{}evoluteJoint", "u".repeat(10_000));
        assert_eq!(closest(&long, ["AnyRevoluteJoint", "AnySeg"]), None);
    }

    #[test]
    fn closest_prefers_case_only_and_respects_the_limit() {
        let names = ["AnySeg", "AnyVar", "AnyVec3"];
        assert_eq!(closest("anyseg", names), Some("AnySeg"));
        assert_eq!(closest("AnySgg", names), Some("AnySeg"));
        assert_eq!(closest("AnyVec", names), Some("AnyVec3"));
        assert_eq!(closest("Completely", names), None);
        assert_eq!(
            closest("AnySeg", names),
            None,
            "an exact match is not a suggestion"
        );
    }
}
