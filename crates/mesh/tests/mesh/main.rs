//! Integration tests of motile-mesh: generators, construction errors, geometry, motion, files.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod construct;
mod generate;
mod geometry;
mod io;
mod motion;
