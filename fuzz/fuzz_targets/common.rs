//! Shared by the fuzz targets: floats that reach the interesting magnitudes, and the one
//! contract (an `Ok` that is finite where it must be, or a `dip::Error`; never a panic).
#![allow(dead_code)] // each target uses part of it

use arbitrary::{Arbitrary, Result, Unstructured};

/// A float drawn so that the fuzzer meets sane values, decades, special values and raw bit
/// patterns alike (raw bits alone almost never give a plain `0.5`).
#[derive(Debug, Clone, Copy)]
pub struct F(pub f64);

const SPECIAL: [f64; 14] = [
    0.0,
    -0.0,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::MAX,
    f64::MIN,
    5e-324,
    f64::MIN_POSITIVE,
    1e-300,
    1e300,
    1e154,
    -1.0,
    1.0,
];

impl<'a> Arbitrary<'a> for F {
    fn arbitrary(u: &mut Unstructured<'a>) -> Result<Self> {
        Ok(F(match u.int_in_range(0u8..=3)? {
            // Sane: -4..4 in steps of 1/64.
            0 => f64::from(u.int_in_range(-256i16..=256)?) / 64.0,
            // A decade 1e-30..1e30, either sign.
            1 => {
                let e = f64::from(u.int_in_range(-300i16..=300)?) / 10.0;
                let s = if bool::arbitrary(u)? { -1.0 } else { 1.0 };
                s * 10f64.powf(e)
            }
            2 => SPECIAL[usize::from(u.int_in_range(0u8..=13)?)],
            _ => f64::from_bits(u64::arbitrary(u)?),
        }))
    }
}

/// A positive float in `[10^lo, 10^hi]`.
pub fn decade(u: &mut Unstructured<'_>, lo: f64, hi: f64) -> Result<f64> {
    let t = f64::from(u.int_in_range(0u16..=1000)?) / 1000.0;
    Ok(10f64.powf(lo + (hi - lo) * t))
}

pub fn finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// An `Ok` must satisfy `ok`; an `Err` is always acceptable here (what it names is the
/// property tests' job, tests/api_props.rs). Panics (fails the run) otherwise.
pub fn expect<T: std::fmt::Debug>(
    what: &str,
    r: &dip::Result<T>,
    ok: impl FnOnce(&T) -> bool,
    input: &dyn std::fmt::Debug,
) {
    if let Ok(v) = r {
        assert!(ok(v), "{what}: Ok({v:?}) breaks the contract for {input:?}");
    }
}
