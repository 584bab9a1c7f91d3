//! The budget of one macro use: how many tokens and how many nested expansions it may make
//! before the preprocessor stops expanding it, so that a macro that doubles at each level
//! (`#define X1 X0+X0`, `#define X2 X1+X1`, ... 2^63 tokens) is an error at its use, found in
//! a moment, instead of minutes of expansion. The unit as a whole is bounded by
//! `MAX_UNIT_TOKENS`.

use anyscript_syntax::diagnostics::Diagnostic;

use super::{MAX_FRAME_DEPTH, NO_EXPANSION, PTok, Preprocessor};

/// The most tokens one macro use may expand to. AMMR's largest expansions are some hundreds of
/// tokens (every AMMR and tutorial model loads with a bound of 5,000); 100,000 is far past any
/// model written by hand or generated. A million let a 3 KB model expand to 1.6 MB in one use
/// (a function-like macro whose body names its parameter twice, called inside its own
/// unterminated argument lists), a second of analysis.
pub(super) const MAX_USE_TOKENS: usize = 100_000;

/// The most macro expansions one use may make (macros that expand to nothing, doubling, cost
/// time but no tokens).
pub(super) const MAX_USE_EXPANSIONS: usize = 10_000;

/// The most tokens one class template argument may expand to. AMMR's and the tutorials'
/// largest is 27; an instance written inside the unclosed arguments of an instance of the same
/// template doubled its argument at each level (2 million tokens after 20 levels, seconds of
/// copying for 1 KB of text).
pub(super) const MAX_ARGUMENT_TOKENS: usize = 10_000;

/// The most tokens the instances made inside instances of their own template may bring to the
/// unit, with the files their bodies include; past it the rest of their bodies being read is
/// dropped, no more such instances are made, and the includes of files open inside them are not
/// read. A hundred such instances are harmless when small; fuzzed ones
/// whose bodies each included some eighty files made a 1.3 MB unit and seconds of analysis
/// (with this bound, 0.2 to 0.4 s). No AMMR or tutorial model makes such an instance at all; a
/// recursive structure written by hand (a chain of segments, a tree ended by `#if` on a
/// parameter) stays far below 20,000 tokens.
pub(super) const MAX_RECURSIVE_TEMPLATE_TOKENS: usize = 20_000;

/// The most class template instances one unit may make. The depth of nested instances is
/// bounded on its own (64), but a template whose body instantiates itself twice doubles at each
/// level; AMMR's full-body models make about a hundred.
pub(super) const MAX_TEMPLATE_INSTANCES: usize = 10_000;

/// The most instances one unit may make of a class template inside an instance of that same
/// template (a template that instantiates itself, directly or through others). Models use
/// recursion rarely and shallowly (a chain of instances is bounded by the nesting depth, 64,
/// anyway); a runaway one is stopped here, long before the instance cap, whose 10,000
/// instances took seconds to analyse. 1,000 garbled recursive instances still took about a
/// second in an optimised build (fuzz inputs whose instances each carry errors); 100 take a
/// tenth of it.
pub(super) const MAX_RECURSIVE_TEMPLATE_INSTANCES: usize = 100;

/// What the current macro use has spent; reset when a token that no macro made reaches the
/// unit.
#[derive(Debug, Default)]
pub(super) struct UseBudget {
    tokens: usize,
    expansions: usize,
    /// Where the use started (the first expansion since the reset).
    site: Option<PTok>,
    /// Spent: no more expansions until the reset.
    spent: bool,
}

impl Preprocessor<'_> {
    /// Charges one expansion of a macro at `site` that makes `tokens` tokens; false (and the
    /// error, once per use) when the use's budget is spent, and the macro must stay unexpanded.
    pub(super) fn charge_expansion(&mut self, site: &PTok, tokens: usize) -> bool {
        self.charge(site, tokens, 1)
    }

    /// Charges `tokens` more to the expansion just charged at `site` (what substituting its
    /// arguments made); false as [`Self::charge_expansion`].
    pub(super) fn charge_tokens(&mut self, site: &PTok, tokens: usize) -> bool {
        self.charge(site, tokens, 0)
    }

    fn charge(&mut self, site: &PTok, tokens: usize, expansions: usize) -> bool {
        if self.budget.spent {
            return false;
        }
        let nested = self.frames.len();
        let budget = &mut self.budget;
        if budget.site.is_none() {
            budget.site = Some(site.clone());
        }
        budget.tokens = budget.tokens.saturating_add(tokens);
        budget.expansions += expansions;
        let message = if nested >= MAX_FRAME_DEPTH {
            // Each nested macro is a frame, and each expansion looks through them all.
            format!(
                "Macros nest more than {MAX_FRAME_DEPTH} deep in this use (a chain of macros \
                 that each name the next?); the rest of it is not expanded"
            )
        } else if budget.tokens > MAX_USE_TOKENS || budget.expansions > MAX_USE_EXPANSIONS {
            format!(
                "This macro use expands to more than {MAX_USE_TOKENS} tokens or \
                 {MAX_USE_EXPANSIONS} macro expansions (a macro that doubles at each level?); \
                 the rest of it is not expanded"
            )
        } else {
            return true;
        };
        budget.spent = true;
        let at = budget.site.clone().unwrap_or_else(|| site.clone());
        self.diagnostics.push(Diagnostic::error(
            at.file,
            Self::range(&at),
            "expansion-limit",
            message,
        ));
        false
    }

    /// Called for each token that reaches the unit: one that no macro made ends the use.
    pub(super) fn settle_budget(&mut self, token: &PTok) {
        let from_macro = token.expansion != NO_EXPANSION
            && self
                .expansions
                .get(token.expansion as usize)
                .is_some_and(|expansion| !expansion.template);
        if !from_macro {
            self.budget = UseBudget::default();
        }
    }
}
