//! One module per subcommand: argument parsing and printing only; the work lives in the library crates.

pub mod bench;
pub mod convert;
pub mod demo;
pub mod eval;
pub mod infer;
pub mod inspect;
pub mod metrics;
pub mod model;
pub mod parsers;
pub mod simulate;
pub mod track;
pub mod train;
