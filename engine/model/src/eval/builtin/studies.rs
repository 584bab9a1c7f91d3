//! The functions that mark a value for the studies that vary it.

use super::Builtin;
use crate::eval::Value;

/// The study functions.
pub(super) const FUNCTIONS: &[Builtin] = &[
    // The value itself: a design variable only matters to the studies that vary it.
    Builtin::fixed("DesignVar", 1, |args| {
        args.first().cloned().unwrap_or(Value::Unknown)
    }),
];
