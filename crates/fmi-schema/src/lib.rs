//! # fmi-schema
//!
//! The words FMI 2.0 and FMI 3.0 describe a variable with — causality, variability,
//! `initial` and the standard's version — as Rust enums with their modelDescription.xml
//! spellings, written once. The FMU exporter (`fmu-export`) writes these strings and the
//! master (`exocosim`) reads them; both use this crate, so a spelling cannot drift between
//! the side that writes an FMU and the side that imports it.
//!
//! Every enum has `as_str` (the attribute value as the standard spells it) and
//! [`std::str::FromStr`] (the inverse; an unknown word is an [`UnknownWord`] naming the
//! attribute and the word).

use std::fmt;
use std::str::FromStr;

/// A word that is not one of an attribute's allowed values.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UnknownWord {
    /// The attribute (`causality`, `variability`, `initial`, `fmiVersion`).
    pub attribute: &'static str,
    pub word: String,
    /// The allowed spellings.
    pub allowed: &'static [&'static str],
}

impl fmt::Display for UnknownWord {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} = \"{}\" is not one of {}",
            self.attribute,
            self.word,
            self.allowed.join(", ")
        )
    }
}

impl std::error::Error for UnknownWord {}

/// Declares an attribute enum with its spellings, `as_str`, `Display`, `FromStr` and `ALL`.
macro_rules! vocabulary {
    ($(#[$meta:meta])* $name:ident, $attribute:literal { $($(#[$vmeta:meta])* $variant:ident => $word:literal,)* }) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        #[cfg_attr(feature = "serde", derive(serde::Serialize))]
        pub enum $name {
            $($(#[$vmeta])* $variant,)*
        }

        impl $name {
            /// Every value, in the standard's order.
            pub const ALL: &'static [$name] = &[$($name::$variant,)*];
            const WORDS: &'static [&'static str] = &[$($word,)*];

            /// The attribute value as modelDescription.xml spells it.
            pub const fn as_str(self) -> &'static str {
                match self {
                    $($name::$variant => $word,)*
                }
            }
        }

        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(self.as_str())
            }
        }

        impl FromStr for $name {
            type Err = UnknownWord;
            fn from_str(s: &str) -> Result<Self, UnknownWord> {
                match s {
                    $($word => Ok($name::$variant),)*
                    _ => Err(UnknownWord {
                        attribute: $attribute,
                        word: s.to_owned(),
                        allowed: $name::WORDS,
                    }),
                }
            }
        }
    };
}

vocabulary! {
    /// FMI `causality`: who computes a variable and who may set it.
    Causality, "causality" {
        Parameter => "parameter",
        CalculatedParameter => "calculatedParameter",
        Input => "input",
        Output => "output",
        Local => "local",
        Independent => "independent",
        /// FMI 3.0 only: a parameter that changes the FMU's structure (array sizes).
        StructuralParameter => "structuralParameter",
    }
}

vocabulary! {
    /// FMI `variability`: when a variable's value may change.
    Variability, "variability" {
        Constant => "constant",
        Fixed => "fixed",
        Tunable => "tunable",
        Discrete => "discrete",
        Continuous => "continuous",
    }
}

vocabulary! {
    /// FMI `initial`: how a variable's start value is used.
    Initial, "initial" {
        Exact => "exact",
        Approx => "approx",
        Calculated => "calculated",
    }
}

vocabulary! {
    /// Which FMI standard a modelDescription (and so the binary) follows; `as_str` is the
    /// `fmiVersion` attribute an exporter writes.
    FmiVersion, "fmiVersion" {
        Fmi2 => "2.0",
        Fmi3 => "3.0",
    }
}

impl Causality {
    /// The `initial` the standard assumes when the attribute is absent (FMI 2.0 §2.2.7
    /// table, FMI 3.0 §2.4.7.5): `None` for the independent variable, which has no start.
    pub const fn default_initial(self) -> Option<Initial> {
        match self {
            Causality::Parameter | Causality::StructuralParameter | Causality::Input => {
                Some(Initial::Exact)
            }
            Causality::Output | Causality::Local | Causality::CalculatedParameter => {
                Some(Initial::Calculated)
            }
            Causality::Independent => None,
        }
    }
}

impl FmiVersion {
    /// Whether an `fmiVersion` attribute belongs to this standard: FMI 3.0 files may say
    /// `3.0` or a pre-release such as `3.0-beta.2`, FMI 2.0 files `2.0`.
    pub fn of_attribute(value: &str) -> Option<FmiVersion> {
        if value.starts_with("3.") {
            Some(FmiVersion::Fmi3)
        } else if value.starts_with("2.") {
            Some(FmiVersion::Fmi2)
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_word_round_trips() {
        for c in Causality::ALL {
            assert_eq!(c.as_str().parse::<Causality>(), Ok(*c));
        }
        for v in Variability::ALL {
            assert_eq!(v.as_str().parse::<Variability>(), Ok(*v));
        }
        for i in Initial::ALL {
            assert_eq!(i.as_str().parse::<Initial>(), Ok(*i));
        }
        for f in FmiVersion::ALL {
            assert_eq!(f.as_str().parse::<FmiVersion>(), Ok(*f));
            assert_eq!(FmiVersion::of_attribute(f.as_str()), Some(*f));
        }
    }

    #[test]
    fn unknown_word_names_the_attribute_and_the_choices() {
        let e = "Parameter".parse::<Causality>().unwrap_err();
        assert_eq!(e.attribute, "causality");
        let text = e.to_string();
        assert!(text.contains("\"Parameter\""), "{text}");
        assert!(text.contains("calculatedParameter"), "{text}");
        assert!("exactly".parse::<Initial>().is_err());
        assert_eq!(FmiVersion::of_attribute("1.0"), None);
    }

    #[test]
    fn default_initial_follows_the_standard_table() {
        assert_eq!(Causality::Input.default_initial(), Some(Initial::Exact));
        assert_eq!(
            Causality::Output.default_initial(),
            Some(Initial::Calculated)
        );
        assert_eq!(Causality::Independent.default_initial(), None);
    }
}
