//! The sampled controller: LQR state feedback plus optional per-joint PID on the angles,
//! a torque limit, and the plant's actuator (ideal torque, or motor voltage at the supply).
//!
//! At each sample, with the measured mechanical state `x`:
//! ```text
//! u = u_ref - K (x - x_ref) + [PID1(a1_ref - a1), PID2(a2_ref - a2)]
//! u = clamp(u, -u_max, u_max); (command, delivered) = plant.actuate(x, u)
//! ```
//! The PID loops see what the saturations took from them (`delivered - wanted`), which is
//! what their back-calculation anti-windup needs. The paper's structure, PID in front of the
//! LQR-stabilized pendulum, is this with `K` from `lqr` and the PID output as the loop's
//! reference input.

use crate::lanes::Real;
use crate::model::{InputKind, State, Vec2};
use crate::pid::{Pid, PidState};
use crate::plant::{mechanical, Plant};
use nalgebra::{Matrix2x4, SVector};

/// `u_ref - K e`, each row summed in index order: the one formula for single runs and for
/// runs in lock-step (so that both give the same bits).
#[inline(always)]
pub fn state_feedback<T: Real>(k: [[T; 4]; 2], u_ref: (T, T), e: [T; 4]) -> (T, T) {
    let row = |k: [T; 4]| k[0] * e[0] + k[1] * e[1] + k[2] * e[2] + k[3] * e[3];
    (u_ref.0 - row(k[0]), u_ref.1 - row(k[1]))
}

/// The PID loops' part of a sample, before the saturations: adds each loop's limited output
/// to `u` and returns `(wanted, output, error)` per loop (see [`pid_integrate`]). Generic,
/// so that the lock-step batch runs the operations of [`Controller::update`].
#[inline(always)]
pub fn pid_outputs<T: Real>(
    pid: &[Pid; 2],
    state: &mut [PidState<T>; 2],
    ts: f64,
    x_ref: &[T; 4],
    x: &[T; 4],
    u: &mut [T; 2],
) -> [(T, T, T); 2] {
    let mut sample = |j: usize| {
        let (o, e) = state[j].output(&pid[j], ts, x_ref[2 * j], x[2 * j]);
        let wanted = T::splat(pid[j].kp) * e + state[j].integral + state[j].derivative;
        u[j] = u[j] + o;
        (wanted, o, e)
    };
    [sample(0), sample(1)]
}

/// The PID loops' back-calculation after the saturations: each loop really got its output
/// less what came off downstream, `out + (delivered - wanted)` (`wanted`: the summed input
/// before the saturations).
#[inline(always)]
pub fn pid_integrate<T: Real>(
    pid: &[Pid; 2],
    state: &mut [PidState<T>; 2],
    ts: f64,
    pid_out: &[(T, T, T); 2],
    wanted: &[T; 2],
    delivered: &[T; 2],
) {
    for j in 0..2 {
        let (pid_wanted, out, e) = pid_out[j];
        let applied = out + (delivered[j] - wanted[j]);
        state[j].integrate(&pid[j], ts, e, pid_wanted, applied);
    }
}

/// A validated controller with its running state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Controller {
    pub k: Option<Matrix2x4<f64>>,
    pub x_ref: State,
    pub u_ref: Vec2,
    pub u_max: Option<Vec2>,
    pub pid: Option<[Pid; 2]>,
    pub input: InputKind,
    /// Sample period, s.
    pub ts: f64,
    pid_state: [PidState; 2],
}

impl Controller {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        k: Option<Matrix2x4<f64>>,
        x_ref: State,
        u_ref: Vec2,
        u_max: Option<Vec2>,
        pid: Option<[Pid; 2]>,
        input: InputKind,
        ts: f64,
    ) -> Self {
        Controller {
            k,
            x_ref,
            u_ref,
            u_max,
            pid,
            input,
            ts,
            pid_state: [PidState::default(); 2],
        }
    }

    /// The PID integrals (zero without PID).
    pub fn integrals(&self) -> Vec2 {
        Vec2::new(self.pid_state[0].integral, self.pid_state[1].integral)
    }

    /// One sample: returns the plant command to hold and the input it delivers.
    #[inline(always)]
    pub fn update<const N: usize, P: Plant<N>>(
        &mut self,
        plant: &P,
        x: &SVector<f64, N>,
    ) -> (Vec2, Vec2) {
        let xm = mechanical(x);
        let mut u = match &self.k {
            Some(k) => {
                let e = xm - self.x_ref;
                let (u1, u2) = state_feedback(
                    [
                        [k[(0, 0)], k[(0, 1)], k[(0, 2)], k[(0, 3)]],
                        [k[(1, 0)], k[(1, 1)], k[(1, 2)], k[(1, 3)]],
                    ],
                    (self.u_ref[0], self.u_ref[1]),
                    [e[0], e[1], e[2], e[3]],
                );
                Vec2::new(u1, u2)
            }
            None => self.u_ref,
        };
        let mut uu = [u[0], u[1]];
        let pid_out = match &self.pid {
            Some(pid) => {
                let (r, y) = (self.x_ref.into(), xm.into());
                pid_outputs(pid, &mut self.pid_state, self.ts, &r, &y, &mut uu)
            }
            None => [(0.0, 0.0, 0.0); 2],
        };
        let wanted = uu;
        u = Vec2::new(uu[0], uu[1]);
        if let Some(lim) = self.u_max {
            u = Vec2::new(u[0].clamp(-lim[0], lim[0]), u[1].clamp(-lim[1], lim[1]));
        }
        let (cmd, delivered) = plant.actuate(x, u, self.input);
        if let Some(pid) = &self.pid {
            let delivered = [delivered[0], delivered[1]];
            pid_integrate(
                pid,
                &mut self.pid_state,
                self.ts,
                &pid_out,
                &wanted,
                &delivered,
            );
        }
        (cmd, delivered)
    }
}
