//! Names of the enums that users type (learners, losses, modes, experts): one macro gives
//! each its `ALL`, `name()` and a `FromStr` whose error lists the valid names.

/// An unknown name, with the names that would have been accepted.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown {what} {found:?} (expected {})", list(expected))]
pub struct UnknownName {
    /// What was being named (`learner`, `loss`).
    pub what: &'static str,
    /// The name given.
    pub found: String,
    /// The names known.
    pub expected: Vec<&'static str>,
}

fn list(names: &[&str]) -> String {
    match names {
        [] => String::new(),
        [one] => (*one).to_string(),
        [init @ .., last] => format!("{} or {last}", init.join(", ")),
    }
}

/// `named_enum!(Type, "what", { Variant => "name", ... })`: `Type::ALL`, `Type::name()`,
/// `FromStr` (error [`UnknownName`]) and, with the `cli` feature, `clap::ValueEnum`.
macro_rules! named_enum {
    ($t:ident, $what:literal, { $($v:ident => $n:literal),+ $(,)? }) => {
        impl $t {
            /// Every variant, in the order the documentation lists them.
            pub const ALL: &'static [$t] = &[$($t::$v),+];
            /// The name used on the command line and in files.
            pub fn name(self) -> &'static str {
                match self {
                    $($t::$v => $n),+
                }
            }
        }
        impl std::str::FromStr for $t {
            type Err = $crate::names::UnknownName;
            fn from_str(s: &str) -> Result<Self, Self::Err> {
                Self::ALL
                    .iter()
                    .copied()
                    .find(|v| v.name() == s)
                    .ok_or_else(|| $crate::names::UnknownName {
                        what: $what,
                        found: s.to_string(),
                        expected: Self::ALL.iter().map(|v| v.name()).collect(),
                    })
            }
        }
        // command-line arguments of this type are typed and list their values in --help
        #[cfg(feature = "cli")]
        impl clap::ValueEnum for $t {
            fn value_variants<'a>() -> &'a [Self] {
                Self::ALL
            }
            fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
                Some(clap::builder::PossibleValue::new(self.name()))
            }
        }
    };
}
pub(crate) use named_enum;

#[cfg(test)]
mod tests {
    use crate::train::Algorithm;

    #[test]
    fn names_round_trip_and_errors_list_them() {
        for a in Algorithm::ALL {
            assert_eq!(a.name().parse::<Algorithm>().unwrap(), *a);
        }
        let e = "sgd".parse::<Algorithm>().unwrap_err().to_string();
        assert_eq!(
            e,
            "unknown learner \"sgd\" (expected bundle, subgradient, qp, maxent, projection or learch)"
        );
    }
}
