//! What a run may record: the cap on logged samples and the buffers that hold them, shared
//! by the simulator, the batch and the motor's step response (below all of them).

use crate::error::{Error, Result};

/// The most samples one run may log: 9 values each (`t`, `x`, `u`, `torque`; 13 with motors,
/// which log `current` and `voltage` too), so about 4.5 GiB (6.5 GiB with motors). A log that
/// is allowed but does not fit in memory is refused when it is allocated, before the run
/// starts, with the size it would need.
pub const MAX_SAMPLES: usize = 1 << 26;

/// The samples a run of `n_steps` logs every `log_every` steps (its first and last state
/// included), or the error naming `log_every` when that passes [`MAX_SAMPLES`]: the one cap
/// for single runs and batches.
pub(crate) fn log_samples(n_steps: usize, log_every: usize) -> Result<usize> {
    let samples = n_steps / log_every + 2;
    if samples > MAX_SAMPLES {
        return Err(Error::invalid(
            "log_every",
            log_every,
            &format!(
                "at most {MAX_SAMPLES} logged samples; t_end / dt = {n_steps} steps needs \
                 log_every >= {}",
                n_steps / MAX_SAMPLES + 1
            ),
        ));
    }
    Ok(samples)
}

/// Empty buffers with room for `lens` values each, or, where the memory cannot be had, an
/// error naming `log_every` that says how much the log needs: a refusal before the run
/// instead of an abort in the middle of it.
pub(crate) fn log_buffers<const K: usize>(
    lens: [usize; K],
    log_every: usize,
) -> Result<[Vec<f64>; K]> {
    let mut out: [Vec<f64>; K] = std::array::from_fn(|_| Vec::new());
    for (v, &len) in out.iter_mut().zip(&lens) {
        if v.try_reserve_exact(len).is_err() {
            let total: usize = lens.iter().sum();
            return Err(Error::invalid(
                "log_every",
                log_every,
                &format!(
                    "a decimation whose log fits in memory: {total} values x 8 bytes = {:.2} GiB \
                     could not be allocated; raise log_every (or shorten t_end)",
                    total as f64 * 8.0 / (1u64 << 30) as f64
                ),
            ));
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_log_that_cannot_be_allocated_is_refused_with_its_size() {
        let e = log_buffers([8, usize::MAX / 16], 3).unwrap_err();
        let Error::InvalidParameter {
            name,
            value,
            expected,
        } = &e
        else {
            panic!("{e}")
        };
        assert_eq!((name.as_str(), value.as_str()), ("log_every", "3"));
        assert!(expected.contains("GiB could not be allocated"), "{e}");
        let [a, b] = log_buffers([8, 16], 3).unwrap();
        assert!(a.capacity() >= 8 && b.capacity() >= 16 && a.is_empty());
    }
}
