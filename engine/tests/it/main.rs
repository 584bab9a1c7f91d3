//! Integration tests across the engine's layers, one binary: seeded mistakes (every layer's
//! diagnostics on models with one mistake each), the registry's examples of the mechanics'
//! codes, motion capture (C3D, model and mechanics; BVH, model) and the tables `AnyInputFile`
//! reads.

mod bvh_input;
mod diagnostic_codes;
mod input_file;
mod mech_mocap;
mod seeded_mistakes;
mod strict;
