//! Integration tests of the front end, one binary (each module one concern).

mod catalog_corpus;
mod check_evidence;
mod check_inertia;
mod diagnostic_codes;
mod fuzz_found;
mod fuzz_front_end;
mod incremental;
mod limits;
mod parallel;
