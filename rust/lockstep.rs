//! Runs of a batch in lock-step, one run per vector lane (structure of arrays), with the
//! instruction set chosen at run time: AVX-512, AVX2 or SSE2, so that one wheel is fast on
//! every x86-64 CPU.
//!
//! It covers the runs that share one step schedule: bare links (no motors), LQR state
//! feedback with an optional saturation and the batch's PID loops, if any. Such a group's
//! runs differ in their links, initial state, gain, reference input and weights. The batch
//! ([`crate::sweep`]) sends runs with motors through the one-run simulator.
//!
//! Each lane does the operations `Simulator::advance_observed` does for its run, in the same order,
//! through the same generic formulas ([`crate::model::accel`],
//! [`crate::control::state_feedback`], [`crate::fastmath::sin_cos_lanes`]), so its summaries
//! have the bits of the run done alone, on every instruction set (tested).
//!
//! A run that stops early (non-finite state, angle limit) leaves its lane: the lane is reset
//! to the reference state and its results are no longer read. Lanes of a group wait for the
//! group's longest run, which costs little in the sweeps this is for, where most runs either
//! complete or fall at similar times.

use crate::control::{pid_integrate, pid_outputs, state_feedback};
use crate::fastmath::sin_cos_lanes;
use crate::lanes::{Lanes, Real};
use crate::model::{accel, InputKind, Lumped, Model, State, Vec2};
use crate::pid::{Pid, PidState};
use crate::sim::{unless_non_finite, Status, STEPS_PER_POLL};
use crate::summary::{cost_term, sq_norm, Log, Outcome};
use nalgebra::Matrix2x4;
use std::sync::atomic::{AtomicBool, Ordering};

/// The vector instruction set of a lock-step group.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Isa {
    /// 128-bit vectors, on every x86-64 CPU (and the portable code elsewhere).
    Sse2,
    /// 256-bit vectors.
    Avx2,
    /// 512-bit vectors.
    Avx512,
}

impl Isa {
    /// The widest instruction set this CPU has.
    pub fn detect() -> Isa {
        #[cfg(target_arch = "x86_64")]
        {
            if Isa::Avx512.is_available() {
                return Isa::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                return Isa::Avx2;
            }
        }
        Isa::Sse2
    }

    /// Whether this CPU can run code for `self`.
    pub fn is_available(self) -> bool {
        match self {
            Isa::Sse2 => true,
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
            #[cfg(target_arch = "x86_64")]
            // Every feature `run_avx512` compiles for (Knights Landing has F without DQ, VL).
            Isa::Avx512 => {
                std::arch::is_x86_feature_detected!("avx512f")
                    && std::arch::is_x86_feature_detected!("avx512dq")
                    && std::arch::is_x86_feature_detected!("avx512vl")
            }
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// `"sse2"`, `"avx2"` or `"avx512"`.
    pub fn name(self) -> &'static str {
        match self {
            Isa::Sse2 => "sse2",
            Isa::Avx2 => "avx2",
            Isa::Avx512 => "avx512",
        }
    }

    /// Runs per group: eight 8-byte lanes fill one AVX-512 vector and two AVX2 ones; with
    /// SSE2's sixteen 128-bit registers, four lanes keep the state out of memory.
    pub fn lanes(self) -> usize {
        match self {
            Isa::Sse2 => 4,
            Isa::Avx2 | Isa::Avx512 => 8,
        }
    }
}

/// What every run of a group shares.
#[derive(Debug, Clone)]
pub(crate) struct Schedule {
    pub n_steps: usize,
    pub control_every: usize,
    pub dt: f64,
    pub angle_limit: f64,
    pub x_ref: State,
    pub u_max: Option<Vec2>,
    pub input: InputKind,
    /// The PID loops every run shares, and the controller period they integrate over.
    pub pid: Option<[Pid; 2]>,
    pub ts: f64,
    /// `settle_tol²`.
    pub tol2: f64,
    pub log_every: Option<usize>,
    /// Capacity of a log.
    pub samples: usize,
}

/// One run of a group.
#[derive(Debug, Clone)]
pub(crate) struct LaneRun {
    pub model: Model,
    pub x0: State,
    pub k: Matrix2x4<f64>,
    pub u_ref: Vec2,
    pub q: [f64; 4],
    pub r: [f64; 2],
}

/// Runs `runs` (at most `isa.lanes()`) in lock-step. `None` for a run still going when
/// `stop` was set.
pub(crate) fn run_group(
    isa: Isa,
    s: &Schedule,
    runs: &[LaneRun],
    stop: &AtomicBool,
) -> Vec<Option<Outcome>> {
    assert!(runs.len() <= isa.lanes() && !runs.is_empty());
    // Checked here, not only where the batch chose `isa`: this is what makes the calls below
    // sound (the detection is cached; one load per group).
    assert!(
        isa.is_available(),
        "{} is not available on this CPU",
        isa.name()
    );
    match isa {
        Isa::Sse2 => Group::<4>::new(s, runs).run(s, stop),
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the CPU has every feature `run_avx512` enables (`is_available` above).
        Isa::Avx512 => unsafe { run_avx512(s, runs, stop) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the CPU has AVX2 (`is_available` above).
        Isa::Avx2 => unsafe { run_avx2(s, runs, stop) },
        #[cfg(not(target_arch = "x86_64"))]
        _ => unreachable!("only SSE2 is available off x86-64"),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl")]
unsafe fn run_avx512(s: &Schedule, runs: &[LaneRun], stop: &AtomicBool) -> Vec<Option<Outcome>> {
    Group::<8>::new(s, runs).run(s, stop)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn run_avx2(s: &Schedule, runs: &[LaneRun], stop: &AtomicBool) -> Vec<Option<Outcome>> {
    Group::<8>::new(s, runs).run(s, stop)
}

type State4<const L: usize> = [Lanes<L>; 4];
type Pair<const L: usize> = [Lanes<L>; 2];

/// What `sweep`'s observer accumulates, one lane per run.
#[derive(Clone, Copy)]
struct Summary<const L: usize> {
    peak_angle: Pair<L>,
    peak_torque: Pair<L>,
    /// `Σ` of the cost terms of the completed steps.
    cost: Lanes<L>,
    /// One past the last step outside the settling ball (0: none).
    outside_until: Lanes<L>,
    /// `|x - x_ref|²` of the latest sample (inside the ball if `< settle_tol²`).
    n2: Lanes<L>,
}

struct Group<const L: usize> {
    n: usize,
    p: Lumped<Lanes<L>>,
    k: [[Lanes<L>; 4]; 2],
    x_ref: State4<L>,
    u_ref: Pair<L>,
    u_max: Option<Pair<L>>,
    q: [Lanes<L>; 4],
    r: Pair<L>,
    gains: Vec<Matrix2x4<f64>>,
    x: State4<L>,
    cmd: Pair<L>,
    u: Pair<L>,
    pid: [PidState<Lanes<L>>; 2],
    sum: Summary<L>,
    active: [bool; L],
    logs: Vec<Option<Log>>,
    out: Vec<Option<Outcome>>,
}

/// `a - b`, component by component (`std::array::from_fn` is not always inlined, and code
/// left out of line loses the caller's instruction set).
#[inline(always)]
fn sub4<const L: usize>(a: &State4<L>, b: &State4<L>) -> State4<L> {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2], a[3] - b[3]]
}

/// Lane `i` of each of `v`.
#[inline(always)]
fn lane<const L: usize, const M: usize>(v: &[Lanes<L>; M], i: usize) -> [f64; M] {
    std::array::from_fn(|j| v[j].0[i])
}

impl<const L: usize> Group<L> {
    #[inline(always)]
    fn new(s: &Schedule, runs: &[LaneRun]) -> Self {
        // Lanes past the last run repeat it: valid numbers, never read.
        let run = |i: usize| &runs[i.min(runs.len() - 1)];
        let v = |f: &dyn Fn(&LaneRun) -> f64| Lanes::<L>::from_fn(|i| f(run(i)));
        let x_ref = std::array::from_fn(|j| Lanes::splat(s.x_ref[j]));
        Group {
            n: runs.len(),
            p: Lumped::from_fn(|i| &run(i).model),
            k: std::array::from_fn(|r| std::array::from_fn(|c| v(&|l| l.k[(r, c)]))),
            x_ref,
            u_ref: std::array::from_fn(|j| v(&|l| l.u_ref[j])),
            u_max: s.u_max.map(|m| [Lanes::splat(m[0]), Lanes::splat(m[1])]),
            q: std::array::from_fn(|j| v(&|l| l.q[j])),
            r: std::array::from_fn(|j| v(&|l| l.r[j])),
            gains: runs.iter().map(|l| l.k).collect(),
            x: std::array::from_fn(|j| v(&|l| l.x0[j])),
            cmd: [Lanes::splat(0.0); 2],
            pid: [PidState::zero(); 2],
            u: std::array::from_fn(|j| v(&|l| l.u_ref[j])),
            sum: Summary {
                peak_angle: [Lanes::splat(0.0); 2],
                peak_torque: [Lanes::splat(0.0); 2],
                cost: Lanes::splat(0.0),
                outside_until: Lanes::splat(0.0),
                n2: Lanes::splat(f64::NAN),
            },
            active: std::array::from_fn(|i| i < runs.len()),
            logs: (0..runs.len())
                .map(|_| {
                    s.log_every.map(|_| Log {
                        t: Vec::with_capacity(s.samples),
                        x: Vec::with_capacity(4 * s.samples),
                        u: Vec::with_capacity(2 * s.samples),
                    })
                })
                .collect(),
            out: vec![None; runs.len()],
        }
    }

    /// `Controller::update` for bare links, with the PID loops' state `pid`:
    /// `(command, delivered input)`.
    #[inline(always)]
    fn control(
        &self,
        s: &Schedule,
        x: &State4<L>,
        pid: &mut [PidState<Lanes<L>>; 2],
    ) -> (Pair<L>, Pair<L>) {
        let e = sub4(x, &self.x_ref);
        let (u1, u2) = state_feedback(self.k, (self.u_ref[0], self.u_ref[1]), e);
        let mut wanted = [u1, u2];
        let pid_out = s
            .pid
            .map(|gains| pid_outputs(&gains, pid, s.ts, &self.x_ref, x, &mut wanted));
        let [mut u1, mut u2] = wanted;
        if let Some(lim) = self.u_max {
            u1 = u1.clamp_sym(lim[0]);
            u2 = u2.clamp_sym(lim[1]);
        }
        // `RigidPlant::actuate`: the command is the generalized torque, delivered as asked.
        let cmd = match s.input {
            InputKind::Generalized => [u1, u2],
            InputKind::Joint => [u1 - u2, u2],
        };
        if let (Some(gains), Some(out)) = (&s.pid, &pid_out) {
            pid_integrate(gains, pid, s.ts, out, &wanted, &[u1, u2]);
        }
        (cmd, [u1, u2])
    }

    /// `control` on the group's own PID state.
    #[inline(always)]
    fn control_step(&mut self, s: &Schedule) -> (Pair<L>, Pair<L>) {
        let mut pid = self.pid;
        let out = self.control(s, &self.x, &mut pid);
        self.pid = pid;
        out
    }

    /// `RigidPlant::deriv`.
    #[inline(always)]
    fn deriv(&self, x: &State4<L>, cmd: &Pair<L>) -> State4<L> {
        let sc1 = sin_cos_lanes(x[0]);
        let sc2 = sin_cos_lanes(x[2]);
        let (a1, a2) = accel(&self.p, sc1, sc2, x[1], x[3], cmd[0], cmd[1]);
        [x[1], a1, x[3], a2]
    }

    /// `integrate::rk4_step`, component by component.
    #[inline(always)]
    fn rk4(&self, x: &State4<L>, cmd: &Pair<L>, h: f64) -> State4<L> {
        let half = Lanes::splat(0.5 * h);
        let at = |k: &State4<L>, f: Lanes<L>| {
            [
                x[0] + k[0] * f,
                x[1] + k[1] * f,
                x[2] + k[2] * f,
                x[3] + k[3] * f,
            ]
        };
        let k1 = self.deriv(x, cmd);
        let k2 = self.deriv(&at(&k1, half), cmd);
        let k3 = self.deriv(&at(&k2, half), cmd);
        let k4 = self.deriv(&at(&k3, Lanes::splat(h)), cmd);
        let (two, sixth) = (Lanes::splat(2.0), Lanes::splat(h / 6.0));
        let step = |j: usize| x[j] + (k1[j] + (k2[j] + k3[j]) * two + k4[j]) * sixth;
        [step(0), step(1), step(2), step(3)]
    }

    /// The batch observer's `sample` for every lane at `step`, under the held `cmd`: returns
    /// the cost term.
    #[inline(always)]
    fn observe(
        &self,
        sum: &mut Summary<L>,
        tol2: f64,
        step: usize,
        x: &State4<L>,
        u: &Pair<L>,
        cmd: &Pair<L>,
    ) -> Lanes<L> {
        // `RigidPlant::joint_torques`: `Joint.from_generalized(cmd)`.
        let tau = [cmd[0] + cmd[1], cmd[1]];
        sum.peak_angle[0] = sum.peak_angle[0].max(x[0].abs());
        sum.peak_angle[1] = sum.peak_angle[1].max(x[2].abs());
        sum.peak_torque[0] = sum.peak_torque[0].max(tau[0].abs());
        sum.peak_torque[1] = sum.peak_torque[1].max(tau[1].abs());
        let e = sub4(x, &self.x_ref);
        let n2 = sq_norm(&e);
        sum.n2 = n2;
        sum.outside_until = Lanes::select_lt(
            n2,
            Lanes::splat(tol2),
            sum.outside_until,
            Lanes::splat(step as f64 + 1.0),
        );
        let v = [u[0] - self.u_ref[0], u[1] - self.u_ref[1]];
        cost_term(&self.q, &self.r, &e, &v)
    }

    /// `Simulator::record`'s `t`, `x`, `u` for lane `i`.
    #[inline(always)]
    fn record(&mut self, i: usize, step: usize, dt: f64, x: &State4<L>, u: &Pair<L>) {
        if let Some(log) = &mut self.logs[i] {
            log.t.push(step as f64 * dt);
            log.x.extend_from_slice(&lane(x, i));
            log.u.extend_from_slice(&lane(u, i));
        }
    }

    /// Ends lane `i` with the summaries `sum` (its lane).
    #[inline(always)]
    fn finish(&mut self, i: usize, s: &Schedule, sum: &Summary<L>, status: Status, step: usize) {
        let x_final = State::from(lane(&self.x, i));
        let settled = status == Status::Completed && sum.n2.0[i] < s.tol2;
        self.out[i] = Some(Outcome {
            status,
            steps: step,
            x_final,
            settle_time: if settled {
                sum.outside_until.0[i] * s.dt
            } else {
                f64::NAN
            },
            peak_angle: lane(&sum.peak_angle, i),
            peak_torque: lane(&sum.peak_torque, i),
            peak_voltage: [f64::NAN; 2],
            peak_current: [f64::NAN; 2],
            cost: sum.cost.0[i] * s.dt,
            k: self.gains[i],
            log: self.logs[i].take(),
        });
        self.active[i] = false;
    }

    /// Freezes the lanes that hold no run: upright at rest, no gravity, no gain, no input,
    /// so that their accelerations are exactly zero from here on and they never trip the
    /// group's tests (a finite state, an angle below the limit) or take a slow sine.
    #[inline(always)]
    fn park_ended(&mut self) {
        for i in 0..L {
            if !self.active[i] {
                for j in 0..4 {
                    // At the reference angles, so that the PID loops see no error.
                    self.x[j].0[i] = if j % 2 == 0 { self.x_ref[j].0[i] } else { 0.0 };
                    self.k[0][j].0[i] = 0.0;
                    self.k[1][j].0[i] = 0.0;
                }
                for j in 0..2 {
                    (self.u_ref[j].0[i], self.u[j].0[i], self.cmd[j].0[i]) = (0.0, 0.0, 0.0);
                    self.pid[j].park_lane(i, self.x_ref[2 * j].0[i]);
                }
                (self.p.p4.0[i], self.p.p5.0[i]) = (0.0, 0.0);
            }
        }
    }

    /// `Simulator::advance_observed` with the batch's observer, for every lane.
    #[inline(always)]
    fn run(mut self, s: &Schedule, stop: &AtomicBool) -> Vec<Option<Outcome>> {
        let mut step = 0usize;
        let mut next_control = 0usize;
        let logging = s.log_every.is_some();
        let log_every = s.log_every.unwrap_or(usize::MAX);
        let mut next_log = if logging { 0 } else { usize::MAX };
        self.park_ended();
        // As the one-run path, which looks before its first step even when there is none.
        if stop.load(Ordering::Relaxed) {
            return self.out;
        }
        while step < s.n_steps {
            if step % STEPS_PER_POLL == 0 && stop.load(Ordering::Relaxed) {
                return self.out;
            }
            if step == next_control {
                (self.cmd, self.u) = self.control_step(s);
                next_control += s.control_every;
            }
            let mut sum = self.sum;
            let term = self.observe(&mut sum, s.tol2, step, &self.x, &self.u, &self.cmd);
            self.sum = sum;
            let logged = step == next_log;
            if logged {
                let (x, u) = (self.x, self.u);
                for i in 0..self.n {
                    if self.active[i] {
                        self.record(i, step, s.dt, &x, &u);
                    }
                }
                next_log = next_log.saturating_add(log_every);
            }
            let next = self.rk4(&self.x, &self.cmd, s.dt);
            let ended_non_finite = !Lanes::all_finite(&next);
            if ended_non_finite {
                let (x, u, sum) = (self.x, self.u, self.sum);
                for i in 0..self.n {
                    if self.active[i] && !next.iter().all(|v| v.0[i].is_finite()) {
                        if !logged {
                            self.record(i, step, s.dt, &x, &u);
                        }
                        let t = step as f64 * s.dt;
                        self.finish(i, s, &sum, Status::NonFinite { t }, step);
                    }
                }
            }
            self.sum.cost = self.sum.cost + term;
            self.x = next;
            step += 1;
            let lim = Lanes::splat(s.angle_limit);
            let (a1, a2) = (self.x[0].abs(), self.x[2].abs());
            let ended_on_angle = a1.any_gt(lim) | a2.any_gt(lim);
            if ended_on_angle {
                let (over1, over2) = (a1.gt(lim), a2.gt(lim));
                let t = step as f64 * s.dt;
                self.end_lanes(s, step, step == next_control, |i| {
                    let joint = if over1[i] { 1 } else { 2 };
                    (over1[i] || over2[i]).then_some(Status::AngleLimit { t, joint })
                });
            }
            if ended_non_finite || ended_on_angle {
                if !self.active.iter().any(|&a| a) {
                    return self.out;
                }
                self.park_ended();
            }
        }
        self.end_lanes(s, step, step == next_control, |_| Some(Status::Completed));
        self.out
    }

    /// Ends the active lanes for which `status` says how, at `step`, as the simulator ends a
    /// run there: the controller updates if it is due, and the sample (never observed before)
    /// goes into the summaries and the log.
    #[inline(always)]
    fn end_lanes(
        &mut self,
        s: &Schedule,
        step: usize,
        control_due: bool,
        status: impl Fn(usize) -> Option<Status>,
    ) {
        let (cmd, u) = if control_due {
            // On a copy of the PID state: the lanes that go on take their own update.
            let mut pid = self.pid;
            self.control(s, &self.x, &mut pid)
        } else {
            (self.cmd, self.u)
        };
        let x = self.x;
        let mut sum = self.sum;
        self.observe(&mut sum, s.tol2, step, &x, &u, &cmd);
        for i in 0..self.n {
            if let (true, Some(status)) = (self.active[i], status(i)) {
                self.record(i, step, s.dt, &x, &u);
                let (ui, ci) = (lane(&u, i), lane(&cmd, i));
                let t = step as f64 * s.dt;
                let status = unless_non_finite(status, ui.iter().chain(&ci), t);
                self.finish(i, s, &sum, status, step);
            }
        }
    }
}
