//! Which caller argument to blame when a coefficient derived from it leaves f64's range.
//!
//! The model's lumped coefficients `p1`..`p6` are sums of products of the parameters the caller
//! passed (masses, lengths, inertias, gravity); when one over- or underflows, "p1 is inf" helps
//! nobody. These errors name the argument with the largest (or, for an underflow, smallest)
//! share of the offending term, show its value and the bound that keeps the coefficient in
//! range with the others as given.

use crate::error::Error;

/// One term `k * prod(value^exponent)` of a derived coefficient, over named caller arguments.
pub(crate) type Term<'a> = (f64, &'a [(&'static str, f64, i32)]);

/// The error for a derived coefficient `formula` (a sum of `terms`) that overflowed: it names
/// the argument with the largest share (in decades) of the largest term, shows its value and
/// the bound below which the coefficient stays finite, the other arguments as given.
pub(crate) fn overflow_error(formula: &str, terms: &[Term]) -> Error {
    range_error(formula, terms, None)
}

/// [`overflow_error`], or for a coefficient below `floor` (`Some`): then the argument with
/// the smallest share of the largest term is named, with the bound above which the
/// coefficient reaches the floor.
pub(crate) fn range_error(formula: &str, terms: &[Term], floor: Option<f64>) -> Error {
    let underflow = floor.is_some();
    // In log2, so that a product beyond f64 still compares.
    let factor_log = |&(_, v, e): &(&str, f64, i32)| f64::from(e) * v.log2();
    let term_log = |t: &Term| t.0.log2() + t.1.iter().map(factor_log).sum::<f64>();
    let big = terms
        .iter()
        .max_by(|a, b| term_log(a).total_cmp(&term_log(b)))
        .expect("a coefficient has terms");
    let share = |a: &&(&str, f64, i32), b: &&(&str, f64, i32)| {
        let order = factor_log(a).total_cmp(&factor_log(b));
        if underflow {
            order.reverse()
        } else {
            order
        }
    };
    let &(name, value, _) = big.1.iter().max_by(share).expect("a term has factors");
    // log2 of the coefficient with `name` set to 2^lv (in every term it enters).
    let coefficient_log = |lv: f64| {
        let logs = terms.iter().map(|t| {
            t.0.log2()
                + t.1
                    .iter()
                    .map(|&(n, v, e)| f64::from(e) * if n == name { lv } else { v.log2() })
                    .sum::<f64>()
        });
        let top = logs.clone().fold(f64::NEG_INFINITY, f64::max);
        if top == f64::NEG_INFINITY {
            return top;
        }
        top + logs.map(|l| (l - top).exp2()).sum::<f64>().log2()
    };
    // The coefficient is increasing in the named argument: bisect on its log2 for the edge.
    let bisect = |mut lo: f64, mut hi: f64, edge: f64| {
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if coefficient_log(mid) > edge {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        (lo, hi)
    };
    if let Some(floor) = floor {
        let min_log = floor.log2();
        let (_, hi) = bisect(value.log2().min(1100.0), 1100.0, min_log);
        let bound = if coefficient_log(1100.0) <= min_log {
            "(the other parameters keep it below too)".to_owned()
        } else {
            format!(
                "{name} above about {:.3e} with the other parameters as given",
                hi.exp2()
            )
        };
        return Error::invalid(
            name,
            value,
            &format!("a number large enough that {formula} >= {floor:.3e}: {bound}"),
        );
    }
    let max_log = f64::MAX.log2();
    let bound = if coefficient_log(f64::NEG_INFINITY) > max_log {
        "(the other parameters overflow it too)".to_owned()
    } else {
        let (lo, _) = bisect(-1100.0, value.log2().max(-1100.0), max_log);
        format!(
            "{name} below about {:.3e} with the other parameters as given",
            lo.exp2()
        )
    };
    Error::invalid(
        name,
        value,
        &format!("a finite number >= 0 small enough that {formula} stays finite: {bound}"),
    )
}
