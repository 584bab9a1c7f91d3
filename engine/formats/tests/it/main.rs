//! Integration tests of the data file formats, one binary (each module one concern).

mod c3d_corpus;
