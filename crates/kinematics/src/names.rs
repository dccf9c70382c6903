//! Command-line and file names of the library's option enums ([`crate::Density`],
//! [`crate::InputRepr`], [`crate::MfKind`]): `FromStr` and `Display` over one table per
//! enum, so a front end can parse them without the library knowing its argument parser.

use std::fmt;

/// A name that is not one of an enum's names.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UnknownName {
    /// What was being named (`"density"`, …).
    pub what: &'static str,
    /// The name given.
    pub given: String,
    /// The accepted names.
    pub expected: &'static [&'static str],
}

impl fmt::Display for UnknownName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "unknown {} `{}`; expected one of {}",
            self.what,
            self.given,
            self.expected.join(", ")
        )
    }
}

impl std::error::Error for UnknownName {}

/// Implements `NAMES`, `name()`, `Display` and `FromStr` for a fieldless enum from a table
/// `Variant => "name"`.
macro_rules! named_enum {
    ($ty:ident, $what:literal, { $($variant:ident => $name:literal),+ $(,)? }) => {
        impl $ty {
            /// Every variant, in declaration order.
            pub const ALL: &'static [$ty] = &[$($ty::$variant),+];
            /// The variants' names, in the order of [`Self::ALL`].
            pub const NAMES: &'static [&'static str] = &[$($name),+];

            /// The variant's name (as parsed by `FromStr`, and as in files).
            pub fn name(self) -> &'static str {
                match self {
                    $($ty::$variant => $name),+
                }
            }
        }

        impl std::fmt::Display for $ty {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.name())
            }
        }

        impl std::str::FromStr for $ty {
            type Err = $crate::names::UnknownName;

            fn from_str(s: &str) -> Result<Self, Self::Err> {
                match s {
                    $($name => Ok($ty::$variant),)+
                    _ => Err($crate::names::UnknownName {
                        what: $what,
                        given: s.to_owned(),
                        expected: Self::NAMES,
                    }),
                }
            }
        }
    };
}

pub(crate) use named_enum;

#[cfg(test)]
mod tests {
    use crate::{Density, InputRepr, MfKind};

    #[test]
    fn names_round_trip_and_unknown_names_list_the_choices() {
        for d in Density::ALL {
            assert_eq!(d.name().parse::<Density>().unwrap(), *d);
        }
        for r in InputRepr::ALL {
            assert_eq!(r.to_string().parse::<InputRepr>().unwrap(), *r);
        }
        assert_eq!("gaussian".parse::<MfKind>().unwrap(), MfKind::Gaussian);
        let e = "dense".parse::<Density>().unwrap_err().to_string();
        assert_eq!(e, "unknown density `dense`; expected one of sds, bds");
    }
}
