//! Names of the option enums in configuration files, and (`serde` feature) their
//! `Deserialize`: [`AllocationStrategy`] is `"clip"` (paper eq. 43) or `"desaturate"`
//! (bounded least squares), a scenario's `plant.allocation`.

use crate::AllocationStrategy;

impl AllocationStrategy {
    /// The strategy named `"clip"` or `"desaturate"`; `None` for any other name.
    pub fn from_name(name: &str) -> Option<AllocationStrategy> {
        match name {
            "clip" => Some(AllocationStrategy::Clip),
            "desaturate" => Some(AllocationStrategy::BoundedLeastSquares),
            _ => None,
        }
    }
}

/// With the `serde` feature: deserializes from the names of [`AllocationStrategy::from_name`].
#[cfg(feature = "serde")]
impl<'de> serde::Deserialize<'de> for AllocationStrategy {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        const NAMES: &[&str] = &["clip", "desaturate"];
        let name = <std::borrow::Cow<'de, str>>::deserialize(d)?;
        AllocationStrategy::from_name(&name)
            .ok_or_else(|| serde::de::Error::unknown_variant(&name, NAMES))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names() {
        assert_eq!(
            AllocationStrategy::from_name("clip"),
            Some(AllocationStrategy::Clip)
        );
        assert_eq!(
            AllocationStrategy::from_name("desaturate"),
            Some(AllocationStrategy::BoundedLeastSquares)
        );
        assert_eq!(AllocationStrategy::from_name("Clip"), None);
    }
}
