//! Command-line value parsers shared by the subcommands: every named choice (format, orientation
//! source, protocol, alignment, split, stitching) offers exactly the names its type parses.

use std::str::FromStr;

use clap::builder::{PossibleValuesParser, TypedValueParser};

/// A parser for an enum whose variants know their names (`strum`'s `VariantArray` and
/// `IntoStaticStr`) and parse them back.
pub fn named<T>() -> impl TypedValueParser<Value = T>
where
    T: strum::VariantArray + Copy + Into<&'static str> + FromStr + Clone + Send + Sync + 'static,
    <T as FromStr>::Err: std::error::Error + Send + Sync + 'static,
{
    PossibleValuesParser::new(T::VARIANTS.iter().map(|&v| -> &'static str { v.into() }))
        .try_map(|s| s.parse::<T>())
}
