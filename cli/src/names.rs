//! The command line's view of the library's enums: each has one textual form, its
//! `Display`/`FromStr` pair; clap lists the `Display` names as possible values (for `--help`,
//! the man page and completions) and parses through `FromStr`.

use std::fmt::Display;
use std::str::FromStr;

use clap::builder::{PossibleValuesParser, TypedValueParser};

/// A clap parser accepting exactly the names of `all`.
pub fn enum_parser<T>(all: &'static [T]) -> impl TypedValueParser<Value = T>
where
    T: Display + FromStr + Clone + Send + Sync + 'static,
    T::Err: Display,
{
    PossibleValuesParser::new(all.iter().map(|v| v.to_string()))
        .try_map(|s| s.parse::<T>().map_err(|e| e.to_string()))
}
