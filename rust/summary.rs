//! The summary of a finished run: a few numbers accumulated while it runs, the same for
//! the one-run simulator and the lock-step lanes (one formula, generic over [`Real`]).
//!
//! Over the samples at every plant step `k = 0..=steps` (what `simulate` logs with
//! `log_every = 1`), with `e = x - x_ref` and `v = u - u_ref`:
//! - `peak_angle[j] = max |a_j|`, `peak_torque[j] = max |t_j|` (physical joint torques);
//!   with motors `peak_voltage[j]`, `peak_current[j]` (NaN without);
//! - `settle_time = k* dt` for the first `k*` after which every sample has
//!   `e0² + e1² + e2² + e3² < settle_tol²`; NaN if the run did not complete or its last
//!   sample is outside;
//! - `cost = dt Σ_{k < steps} (Σ_i q_i e_i² + Σ_j r_j v_j²)`: the LQR cost with the held
//!   input over each step (left rectangle rule), summed in step order.
//!
//! Memory is a few numbers per run; a decimated log ([`Log`]) only when asked.

use crate::lanes::Real;
use crate::model::{State, Vec2};
use crate::sim::Status;
use nalgebra::{Matrix2x4, SVector};

/// A decimated log: row-major `t (n,)`, `x (n, 4)`, `u (n, 2)` as in [`crate::sim::Trajectory`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Log {
    pub t: Vec<f64>,
    pub x: Vec<f64>,
    pub u: Vec<f64>,
}

/// The summary of one finished run.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    pub status: Status,
    /// Plant steps taken (`t_final = steps dt`).
    pub steps: usize,
    /// The mechanical state where the run ended (the last finite one).
    pub x_final: State,
    pub settle_time: f64,
    pub peak_angle: [f64; 2],
    pub peak_torque: [f64; 2],
    pub peak_voltage: [f64; 2],
    pub peak_current: [f64; 2],
    pub cost: f64,
    /// The gain the run used.
    pub k: Matrix2x4<f64>,
    pub log: Option<Log>,
}

impl Outcome {
    /// `0` completed, `1` non-finite, `2` angle limit, `3` interrupted.
    pub fn status_code(&self) -> i8 {
        status_code(&self.status)
    }
}

/// The run's [`Status::code`] (an index into [`crate::sim::STATUS_NAMES`]).
pub fn status_code(status: &Status) -> i8 {
    status.code()
}

/// `|e|²`, summed in index order (one formula for single runs and lanes).
#[inline(always)]
pub(crate) fn sq_norm<T: Real>(e: &[T; 4]) -> T {
    e[0] * e[0] + e[1] * e[1] + e[2] * e[2] + e[3] * e[3]
}

/// The cost term `Σ q_i e_i² + Σ r_j v_j²` of a sample, in index order.
#[inline(always)]
pub(crate) fn cost_term<T: Real>(q: &[T; 4], r: &[T; 2], e: &[T; 4], v: &[T; 2]) -> T {
    q[0] * e[0] * e[0]
        + q[1] * e[1] * e[1]
        + q[2] * e[2] * e[2]
        + q[3] * e[3] * e[3]
        + r[0] * v[0] * v[0]
        + r[1] * v[1] * v[1]
}

/// Summaries accumulated over the samples of one run.
pub(crate) struct Summaries {
    pub(crate) x_ref: State,
    pub(crate) u_ref: Vec2,
    pub(crate) q: [f64; 4],
    pub(crate) r: [f64; 2],
    pub(crate) tol2: f64,
    pub(crate) peak_angle: [f64; 2],
    pub(crate) peak_torque: [f64; 2],
    pub(crate) peak_voltage: [f64; 2],
    pub(crate) peak_current: [f64; 2],
    /// `Σ` of the cost terms of the completed steps (times `dt` at the end).
    pub(crate) cost: f64,
    /// The cost term of the latest sample, counted once its step is taken.
    pub(crate) term: f64,
    /// The last sample outside the settling ball.
    pub(crate) last_outside: Option<usize>,
    /// Whether the latest sample is inside it.
    pub(crate) inside: bool,
}

impl Summaries {
    pub(crate) fn new(x_ref: State, u_ref: Vec2, q: [f64; 4], r: [f64; 2], tol: f64) -> Self {
        Summaries {
            x_ref,
            u_ref,
            q,
            r,
            tol2: tol * tol,
            peak_angle: [0.0; 2],
            peak_torque: [0.0; 2],
            peak_voltage: [f64::NAN; 2],
            peak_current: [f64::NAN; 2],
            cost: 0.0,
            term: 0.0,
            last_outside: None,
            inside: false,
        }
    }
}

impl<const N: usize> crate::sim::Observer<N> for Summaries {
    #[inline(always)]
    fn sample(&mut self, step: usize, x: &SVector<f64, N>, u: &Vec2, cmd: &Vec2, tau: &Vec2) {
        self.peak_angle[0] = self.peak_angle[0].max(x[0].abs());
        self.peak_angle[1] = self.peak_angle[1].max(x[2].abs());
        self.peak_torque[0] = self.peak_torque[0].max(tau[0].abs());
        self.peak_torque[1] = self.peak_torque[1].max(tau[1].abs());
        if N == 6 {
            // NaN.max(v) is v: the first sample replaces the NaN start.
            self.peak_voltage[0] = self.peak_voltage[0].max(cmd[0].abs());
            self.peak_voltage[1] = self.peak_voltage[1].max(cmd[1].abs());
            self.peak_current[0] = self.peak_current[0].max(x[4].abs());
            self.peak_current[1] = self.peak_current[1].max(x[5].abs());
        }
        let e = [
            x[0] - self.x_ref[0],
            x[1] - self.x_ref[1],
            x[2] - self.x_ref[2],
            x[3] - self.x_ref[3],
        ];
        self.inside = sq_norm(&e) < self.tol2;
        if !self.inside {
            self.last_outside = Some(step);
        }
        let v = [u[0] - self.u_ref[0], u[1] - self.u_ref[1]];
        self.term = cost_term(&self.q, &self.r, &e, &v);
    }

    #[inline(always)]
    fn stepped(&mut self) {
        self.cost += self.term;
    }
}
