//! A sampled estimate of a saturated LQR's region of attraction about upright, as a level of
//! its cost-to-go: the largest `rho` such that every sampled state on the ellipsoid
//! `x' S x = rho` is brought back by `u = -K x`, clamped at the torque limit.
//!
//! How: `samples` directions, uniform on the unit sphere of the `S`-metric (`x = L^-T z / |z|`
//! with `S = L L'`, `z` standard normal from a fixed seed, so the estimate is deterministic);
//! from each, a closed-loop run of [`CHECK_TIME`] s at [`CHECK_DT`] s (RK4, the model's own
//! friction, the passive joint's torque zero) recovers if it completes with no angle past
//! `pi` and ends at a cost below [`RECOVERED`] of where it began. The level is doubled or
//! halved from 1 until it brackets a change, then bisected geometrically [`BISECTIONS`] times;
//! the lower end (every sample recovered) is returned. A sampled estimate is optimistic
//! between samples; the swing-up's hysteresis (see `swing_up`) is what covers a catch
//! that fails.
//!
//! [`swing_up_design`] is the swing-up's design with this level, raised along the swing's
//! approach where the swing from hanging does not catch with it: the sampled directions
//! are all directions, and the swing enters the basin along one path, where the basin
//! can reach much further out (DFKI's v1 pendubot, README "Swing-up"). Its
//! [`approach_level`] runs the swing from hanging at rest (both `a = pi` and `a = -pi`) for
//! [`APPROACH_TIME`] s at [`CHECK_DT`] s with levels `rho_s 2^(j / LEVELS_PER_OCTAVE)` above
//! the sampled `rho_s`, `j = 1..=APPROACH_LEVELS`; a level catches when both runs end with
//! `x' S x` below [`RECOVERED`] `rho`. It takes the geometric middle of the longest run of
//! consecutive levels that catch, the level farthest from both edges of what the path
//! allows.

use crate::error::{Error, Result};
use crate::law::Law;
use crate::model::{InputKind, Model, State, Vec2};
use crate::sim::{simulate, SimConfig, Status};
use crate::swing_up::{cost, Options, SwingUpDesign};
use nalgebra::{Matrix2x4, Matrix4, Vector4};

/// Length of each check run, s.
pub const CHECK_TIME: f64 = 5.0;
/// RK4 step of the check runs, s.
pub const CHECK_DT: f64 = 1e-3;
/// A run recovered when its final cost is below this fraction of its initial cost.
pub const RECOVERED: f64 = 1e-2;
/// Geometric bisections after the bracket: the level is known to a factor `2^(1/2^6)`.
pub const BISECTIONS: usize = 6;
/// Length of the swings from hanging that [`approach_level`] runs, s (the leaderboards' run).
pub const APPROACH_TIME: f64 = 10.0;
/// Levels per doubling that [`approach_level`] tries.
pub const LEVELS_PER_OCTAVE: usize = 8;
/// Levels that [`approach_level`] tries above the sampled one: up to `2^10` times it.
pub const APPROACH_LEVELS: usize = 10 * LEVELS_PER_OCTAVE;

/// Directions with `x' S x = 1`, from a fixed-seed xorshift generator and Box-Muller.
fn directions(s: &Matrix4<f64>, samples: usize) -> Result<Vec<[f64; 4]>> {
    let chol = s.cholesky().ok_or_else(|| {
        Error::invalid(
            "S",
            format!("{s:?}"),
            "a positive definite cost-to-go matrix (the LQR's Q must weigh every state)",
        )
    })?;
    let l = chol.l();
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut uniform = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        // 53 random bits in (0, 1).
        ((state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    let mut out = Vec::with_capacity(samples);
    for _ in 0..samples {
        let mut z = Vector4::zeros();
        for k in 0..2 {
            let (u1, u2) = (uniform(), uniform());
            let r = (-2.0 * u1.ln()).sqrt();
            let a = std::f64::consts::TAU * u2;
            z[2 * k] = r * a.cos();
            z[2 * k + 1] = r * a.sin();
        }
        z /= z.norm();
        // x = L^-T z: x' S x = z' L^-1 L L' L^-T z = |z|^2 = 1.
        let x = l
            .transpose()
            .solve_upper_triangular(&z)
            .expect("a Cholesky factor is invertible");
        out.push([x[0], x[1], x[2], x[3]]);
    }
    Ok(out)
}

/// Whether the saturated LQR brings `model` back from `x0`.
fn recovers(
    model: &Model,
    k: &Matrix2x4<f64>,
    s: &Matrix4<f64>,
    u_max: f64,
    x0: &[f64; 4],
) -> bool {
    let mut cfg = SimConfig::new(CHECK_TIME, CHECK_DT);
    cfg.k = Some(*k);
    cfg.u_ref = Some(Vec2::zeros());
    cfg.u_max = Some(Vec2::new(u_max, u_max));
    cfg.input = Some(InputKind::Joint);
    cfg.angle_limit = Some(std::f64::consts::PI);
    cfg.log_every = (CHECK_TIME / CHECK_DT).round() as usize;
    match simulate(model, &State::from(*x0), &cfg) {
        Ok(tr) if tr.status == Status::Completed => {
            let end: [f64; 4] = tr.x_final.into();
            cost(s, &end) < RECOVERED * cost(s, x0)
        }
        _ => false,
    }
}

/// The largest level `rho` of `x' S x` whose `samples` sampled states the LQR `u = -K x`
/// (joint torques, the passive row zero), clamped at `u_max`, brings back (module notes).
///
/// # Errors
/// [`Error::InvalidParameter`] naming `samples` (0), `S` (not positive definite), or `rho`
/// when no level between `2^-60` and `2^60` has every sample recovered (or all are).
pub fn sampled_level(
    model: &Model,
    k: &Matrix2x4<f64>,
    s: &Matrix4<f64>,
    u_max: f64,
    samples: usize,
) -> Result<f64> {
    if samples == 0 {
        return Err(Error::invalid("samples", 0, "at least 1 sampled state"));
    }
    let dirs = directions(s, samples)?;
    let ok = |rho: f64| {
        let r = rho.sqrt();
        dirs.iter()
            .all(|d| recovers(model, k, s, u_max, &d.map(|v| v * r)))
    };
    let (mut lo, mut hi) = if ok(1.0) { (1.0, 2.0) } else { (0.5, 1.0) };
    let mut steps = 0;
    if lo == 1.0 {
        while ok(hi) {
            lo = hi;
            hi *= 2.0;
            steps += 1;
            if steps > 60 {
                return Err(Error::invalid(
                    "rho",
                    "every level up to 2^60",
                    "a torque limit under which some sampled state is not recovered",
                ));
            }
        }
    } else {
        while !ok(lo) {
            hi = lo;
            lo *= 0.5;
            steps += 1;
            if steps > 60 {
                return Err(Error::invalid(
                    "rho",
                    "no level down to 2^-60",
                    "an LQR that recovers states near upright under the torque limit \
                     (raise u_max or change q, r)",
                ));
            }
        }
    }
    for _ in 0..BISECTIONS {
        let mid = (lo * hi).sqrt();
        if ok(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(lo)
}

/// The swing-up design of `model` under `u_max` (see [`SwingUpDesign::new`]), its level,
/// unless `options.rho` gives one, from [`sampled_level`].
///
/// # Errors
/// As [`SwingUpDesign::new`] and [`sampled_level`].
pub fn swing_up_design(model: &Model, u_max: f64, options: &Options) -> Result<SwingUpDesign> {
    let design = SwingUpDesign::new(model, u_max, options, &sampled_level)?;
    if options.rho.is_some() {
        return Ok(design);
    }
    Ok(approach_level(model, design))
}

/// Whether `design` swings `model` up from hanging at rest (both signs of `pi`) and ends
/// caught, `x' S x` below [`RECOVERED`] `rho`, after [`APPROACH_TIME`] s.
pub fn catches_from_hanging(model: &Model, design: &SwingUpDesign) -> bool {
    let mut cfg = SimConfig::new(APPROACH_TIME, CHECK_DT);
    cfg.controller = Some(Law::SwingUp(*design));
    cfg.log_every = (APPROACH_TIME / CHECK_DT).round() as usize;
    let pi = std::f64::consts::PI;
    [pi, -pi].iter().all(
        |&a| match simulate(model, &State::new(a, 0.0, a, 0.0), &cfg) {
            Ok(tr) if tr.status == Status::Completed => {
                design.cost_to_go(&tr.x_final) < RECOVERED * design.rho
            }
            _ => false,
        },
    )
}

/// `design` with its level raised along the swing's approach when it does not catch from
/// hanging (module notes); unchanged when it does, or when no level tried catches.
pub fn approach_level(model: &Model, design: SwingUpDesign) -> SwingUpDesign {
    if catches_from_hanging(model, &design) {
        return design;
    }
    let level = |j: f64| design.rho * (j / LEVELS_PER_OCTAVE as f64).exp2();
    let catches: Vec<bool> = (1..=APPROACH_LEVELS)
        .map(|j| {
            let rho = level(j as f64);
            catches_from_hanging(model, &SwingUpDesign { rho, ..design })
        })
        .collect();
    // The longest run of consecutive levels that catch, the lowest first on ties.
    let (mut best, mut start) = (None::<(usize, usize)>, None);
    for (i, &c) in catches.iter().chain([&false]).enumerate() {
        match (c, start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                if best.is_none_or(|(b0, b1)| i - s > b1 - b0) {
                    best = Some((s, i));
                }
                start = None;
            }
            _ => {}
        }
    }
    match best {
        // Levels j = first + 1 ..= end (the vector holds j = 1..).
        Some((first, end)) => SwingUpDesign {
            rho: level((first + end + 1) as f64 / 2.0),
            ..design
        },
        None => design,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn directions_lie_on_the_unit_level_and_are_deterministic() {
        let s = Matrix4::from_diagonal(&Vector4::new(4.0, 1.0, 9.0, 0.25));
        let d = directions(&s, 16).unwrap();
        for x in &d {
            assert!((cost(&s, x) - 1.0).abs() < 1e-12);
        }
        assert_eq!(d, directions(&s, 16).unwrap());
        assert!(directions(&Matrix4::zeros(), 4).is_err());
    }
}
