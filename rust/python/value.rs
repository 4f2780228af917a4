//! Value semantics of the Python classes: hashing floats consistently with `==`.
//!
//! The classes compare by value (`__eq__` on their numbers). Python requires `a == b` to
//! imply `hash(a) == hash(b)`; for floats that means `0.0` and `-0.0` must hash alike, and
//! (for the containers that compare NaN equal to NaN) every NaN too.

use std::hash::{Hash, Hasher};

/// Feeds `values` to `state` so that numbers equal under `==` (and NaNs) hash alike.
pub(crate) fn hash_floats<H: Hasher>(state: &mut H, values: impl IntoIterator<Item = f64>) {
    for v in values {
        let canonical = if v.is_nan() {
            f64::NAN.to_bits()
        } else {
            // -0.0 + 0.0 is +0.0; every other value is unchanged.
            (v + 0.0).to_bits()
        };
        canonical.hash(state);
    }
}

/// `v` to six significant digits, for a repr people read (`0.333333`, `1e100`).
pub(crate) fn short_float(v: f64) -> String {
    // Rounding through the exponent form keeps six significant digits at any magnitude;
    // Debug then prints the shortest form of that number.
    let rounded: f64 = format!("{v:.5e}").parse().unwrap_or(v);
    format!("{rounded:?}")
}
