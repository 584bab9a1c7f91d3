//! The built-in functions evaluated at load time, as one table: each entry names a function,
//! the numbers of arguments it is evaluated for, and what it computes. The entries are grouped
//! by family, one module each; a name may have several entries for different numbers of
//! arguments (`RotMat(angle, axis)` and `RotMat(p0, p1, p2)`).
//!
//! `ObjSearchRecursive`, `ObjSearch`, `CompleteNameOf` and `Obj2Num` read the model rather than
//! their arguments' values: they are methods of the evaluator (see [`objects`]).
//!
//! The catalog says which functions exist and how many arguments a call may have (a call
//! outside that range is reported); this table says which of them have a value before a study
//! runs. The two are kept in agreement by a test.

mod arrays;
mod geometry;
mod logic;
mod math;
pub(super) mod objects;
mod reductions;
mod strings;
mod studies;

use std::sync::LazyLock;

use rustc_hash::FxHashMap as HashMap;

use super::Value;

/// A built-in function with a load-time value.
#[derive(Debug)]
pub struct Builtin {
    /// The function's name, as a model calls it.
    pub name: &'static str,
    /// The least number of arguments this entry is evaluated for.
    pub min_args: usize,
    /// The largest number of arguments this entry is evaluated for; `None` for no limit.
    pub max_args: Option<usize>,
    /// The value of a call, from the values of its arguments; [`Value::Unknown`] where the
    /// arguments do not give one.
    pub implementation: fn(&[Value]) -> Value,
}

impl Builtin {
    /// An entry for exactly `count` arguments.
    const fn fixed(
        name: &'static str,
        count: usize,
        implementation: fn(&[Value]) -> Value,
    ) -> Self {
        Builtin {
            name,
            min_args: count,
            max_args: Some(count),
            implementation,
        }
    }

    /// An entry for `min` to `max` arguments.
    const fn between(
        name: &'static str,
        min: usize,
        max: usize,
        implementation: fn(&[Value]) -> Value,
    ) -> Self {
        Builtin {
            name,
            min_args: min,
            max_args: Some(max),
            implementation,
        }
    }

    /// An entry for `min` arguments or more.
    const fn at_least(
        name: &'static str,
        min: usize,
        implementation: fn(&[Value]) -> Value,
    ) -> Self {
        Builtin {
            name,
            min_args: min,
            max_args: None,
            implementation,
        }
    }

    /// Whether this entry is evaluated for `count` arguments.
    pub fn accepts(&self, count: usize) -> bool {
        count >= self.min_args && self.max_args.is_none_or(|max| count <= max)
    }
}

/// Every family's entries.
const FAMILIES: [&[Builtin]; 7] = [
    math::FUNCTIONS,
    reductions::FUNCTIONS,
    geometry::FUNCTIONS,
    arrays::FUNCTIONS,
    logic::FUNCTIONS,
    strings::FUNCTIONS,
    studies::FUNCTIONS,
];

/// The entries of each name, built once.
static BY_NAME: LazyLock<HashMap<&'static str, Vec<&'static Builtin>>> = LazyLock::new(|| {
    let mut index: HashMap<&'static str, Vec<&'static Builtin>> = HashMap::default();
    for entry in builtins() {
        index.entry(entry.name).or_default().push(entry);
    }
    index
});

/// Every entry of the table, family by family.
pub fn builtins() -> impl Iterator<Item = &'static Builtin> {
    FAMILIES.into_iter().flatten()
}

/// The value of the built-in function `name` called with `args`; [`Value::Unknown`] for a
/// function without a load-time value or a number of arguments it is not evaluated for.
pub fn builtin(name: &str, args: &[Value]) -> Value {
    BY_NAME
        .get(name)
        .and_then(|entries| entries.iter().find(|entry| entry.accepts(args.len())))
        .map_or(Value::Unknown, |entry| (entry.implementation)(args))
}

/// Argument `index` as a number.
fn number(args: &[Value], index: usize) -> Option<f64> {
    args.get(index).and_then(Value::as_number)
}

/// 1 for true, 0 for false.
fn truth(value: bool) -> Value {
    Value::Number(f64::from(u8::from(value)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalog::catalog;

    /// The table never evaluates a call the catalog would reject, so a function's load-time
    /// value and its check cannot disagree on how it is called.
    #[test]
    fn every_built_in_is_in_the_catalog_with_a_compatible_arity() {
        for entry in builtins() {
            let info = catalog()
                .function(entry.name)
                .unwrap_or_else(|| panic!("{} is not in the catalog", entry.name));
            let within_max = match (entry.max_args, info.max_args) {
                (_, None) => true,
                (Some(max), Some(limit)) => max <= limit as usize,
                (None, Some(_)) => false,
            };
            assert!(
                entry.min_args >= info.min_args as usize && within_max,
                "{}: the table takes {}..{:?} arguments, the catalog {}..{:?}",
                entry.name,
                entry.min_args,
                entry.max_args,
                info.min_args,
                info.max_args
            );
        }
    }

    /// Entries of one name take disjoint numbers of arguments, so which one a call reaches
    /// does not depend on their order.
    #[test]
    fn entries_of_one_name_do_not_overlap() {
        for entries in BY_NAME.values() {
            for (i, a) in entries.iter().enumerate() {
                for b in &entries[i + 1..] {
                    let overlap = a.min_args <= b.max_args.unwrap_or(usize::MAX)
                        && b.min_args <= a.max_args.unwrap_or(usize::MAX);
                    assert!(!overlap, "{} has overlapping entries", a.name);
                }
            }
        }
    }
}
