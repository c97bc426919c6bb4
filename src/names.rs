//! Each enum's names written once: [`crate::names!`] gives it `ALL`, `name()` and `FromStr`
//! from one list.

/// A name that none of an enum's values goes by.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown {what} `{got}` ({known})")]
pub struct UnknownName {
    /// What was named (`preset`, `switch rule`, …).
    pub what: &'static str,
    /// The name given.
    pub got: String,
    /// The known names, `|`-separated.
    pub known: String,
}

/// `names!(Type, "what", { Variant => "name", … })`: `Type::ALL` (every value, in the list's
/// order), `Type::name()` (its name in the CLI, the tables, the files and the app) and
/// `FromStr` (the name back, or an [`UnknownName`]). Serde's and clap's spellings of the same
/// enums are held to these names by the tests (`tests/neurohjr/names.rs`).
#[macro_export]
macro_rules! names {
    ($ty:ident, $what:literal, { $($var:ident => $name:literal),+ $(,)? }) => {
        impl $ty {
            /// Every value, in the order of its names' list.
            pub const ALL: [$ty; [$($name),+].len()] = [$($ty::$var),+];

            /// The name in the CLI, the tables, the files and the app.
            pub fn name(self) -> &'static str {
                match self {
                    $($ty::$var => $name),+
                }
            }
        }

        impl std::str::FromStr for $ty {
            type Err = $crate::names::UnknownName;
            fn from_str(s: &str) -> Result<Self, Self::Err> {
                match s {
                    $($name => Ok($ty::$var),)+
                    o => Err($crate::names::UnknownName {
                        what: $what,
                        got: o.to_string(),
                        known: [$($name),+].join("|"),
                    }),
                }
            }
        }
    };
}
