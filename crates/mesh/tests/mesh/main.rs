//! Integration tests of motile-mesh.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod generate;
