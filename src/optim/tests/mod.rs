//! Reference tests of the solver against outside truth: NIST StRD certified
//! values, the Moré–Garbow–Hillstrom test set, analytic bounded optima,
//! closed-form OLS statistics, and behaviour tests (limits, failures,
//! determinism).
// Test code transcribes formulas with explicit indices on purpose.
#![allow(clippy::needless_range_loop)]

mod behaviour;
mod bounded;
mod deck_table;
mod mgh;
mod nist;
mod support;
mod survey;
