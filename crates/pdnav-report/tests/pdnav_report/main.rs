//! pdnav-report's integration tests: one binary, one module per concern.

mod aggregate;
mod embedding;
mod render;
mod support;
mod svg;
