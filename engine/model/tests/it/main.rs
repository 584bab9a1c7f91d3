//! Integration tests of the front end, one binary (each module one concern).

mod catalog_corpus;
mod check_inertia;
mod fuzz_front_end;
mod incremental;
