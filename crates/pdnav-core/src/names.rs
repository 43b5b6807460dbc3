//! The names of an enum's values, listed for messages.
//!
//! Each named enum writes its names once, in its strum attributes: `IntoStaticStr` gives a
//! value's name, `EnumString` parses it (with any aliases) and `VariantArray` lists the values.
//! Error messages that list the valid names take them from there.

use strum::VariantArray;

/// The name of every value of `T`, in declaration order.
pub fn names<T>() -> impl Iterator<Item = &'static str>
where
    T: VariantArray + Copy + Into<&'static str>,
{
    T::VARIANTS.iter().map(|&v| v.into())
}

/// Every name of `T`, comma separated: `a, b, c`.
pub fn comma_separated<T>() -> String
where
    T: VariantArray + Copy + Into<&'static str>,
{
    names::<T>().collect::<Vec<_>>().join(", ")
}

/// Every name of `T` as alternatives: `a, b or c`.
pub fn alternatives<T>() -> String
where
    T: VariantArray + Copy + Into<&'static str>,
{
    let names: Vec<_> = names::<T>().collect();
    match names.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
        Some((last, _)) => (*last).to_string(),
        None => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Clone, Copy, strum::IntoStaticStr, strum::VariantArray)]
    #[strum(serialize_all = "kebab-case")]
    enum Three {
        First,
        TwoWords,
        Last,
    }

    #[derive(Debug, Clone, Copy, strum::IntoStaticStr, strum::VariantArray)]
    #[strum(serialize_all = "kebab-case")]
    enum Single {
        Only,
    }

    #[test]
    fn lists_names_in_declaration_order() {
        assert_eq!(
            names::<Three>().collect::<Vec<_>>(),
            ["first", "two-words", "last"]
        );
        assert_eq!(comma_separated::<Three>(), "first, two-words, last");
        assert_eq!(alternatives::<Three>(), "first, two-words or last");
        assert_eq!(alternatives::<Single>(), "only");
    }
}
