//! Integration tests across the engine's layers, one binary: seeded mistakes (every layer's
//! diagnostics on models with one mistake each) and motion capture (C3D, model and mechanics).

mod mech_mocap;
mod seeded_mistakes;
