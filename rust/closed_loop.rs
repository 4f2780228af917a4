//! The closed loop, written once for every plant and controller and for one run or many:
//! RK4 on the plant at step `dt`, the controller sampled every `control_every` steps and
//! held in between (zero-order hold), a decimated log, and the rules that end a run.
//!
//! The number type `T` is `f64` for one run or [`Lanes<L>`](crate::lanes::Lanes) for `L` runs
//! in lock-step (one run per vector lane). Every lane does the operations a single run does,
//! in the same order, so a batch equals its runs one by one bit for bit, by construction.
//!
//! Timeline of step `k` (time `t_k = k dt`): if `k` is a control instant the controller reads
//! `x_k` and sets the held command; the observer sees the sample `(x_k, u_k)`; the sample is
//! logged if `k` is a multiple of `log_every`; then RK4 advances the plant over
//! `[t_k, t_k + dt]`. A run ends
//! - when RK4 gives a non-finite state: status non-finite at `t_k`, the samples end at `x_k`;
//! - when `|a1|` or `|a2|` passes the angle limit at `x_{k+1}`;
//! - at the last step `n`.
//!
//! In the last two cases the controller updates if `k + 1` is a control instant and the
//! final sample is observed and logged, as any other; an input that is not finite there
//! makes the run non-finite (no step follows to carry it into the state).
//!
//! A lane whose run ended is parked: set at rest at the reference angles with no gravity,
//! gain or input, so that its arithmetic stays exactly zero and never trips the group's
//! tests or takes a slow path; its results are no longer touched.

use crate::control::Controller;
use crate::integrate::rk4_step;
use crate::lanes::Real;
use crate::plant::Plant;
use crate::status::{unless_non_finite, Status};

/// The time grid and the stop rule every lane of a loop shares.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    /// Plant step, s.
    pub dt: f64,
    /// Plant steps of a run that completes.
    pub n_steps: usize,
    /// Plant steps per controller sample (>= 1).
    pub control_every: usize,
    /// Plant steps per logged sample; `None`: no log.
    pub log_every: Option<usize>,
    /// Stop when `|a1|` or `|a2|` exceeds this, rad (infinite: never).
    pub angle_limit: f64,
}

/// What a caller watches of a run, sample by sample: every sample, and whether the step that
/// began at it was taken (its end state finite).
pub trait Observer<T: Real, const N: usize>: Copy {
    /// What the observer keeps of one lane at the end of its run.
    type Lane;

    /// The sample at `step`: the state, the input the controller delivered (in its input
    /// kind), the held plant command and the joint torques acting.
    fn sample(&mut self, step: usize, x: &[T; N], u: &[T; 2], cmd: &[T; 2], tau: &[T; 2]);

    /// The step that began at the latest sample was taken.
    fn stepped(&mut self);

    /// Lane `i`'s result.
    fn lane(&self, i: usize) -> Self::Lane;
}

/// Watches nothing.
impl<T: Real, const N: usize> Observer<T, N> for () {
    type Lane = ();
    #[inline(always)]
    fn sample(&mut self, _: usize, _: &[T; N], _: &[T; 2], _: &[T; 2], _: &[T; 2]) {}
    #[inline(always)]
    fn stepped(&mut self) {}
    #[inline(always)]
    fn lane(&self, _: usize) {}
}

/// One run's decimated log, row-major: sample `i` of `x` is `x[4 i .. 4 i + 4]`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RunLog {
    pub t: Vec<f64>,
    /// Mechanical states `[a1, a1', a2, a2']`.
    pub x: Vec<f64>,
    /// The delivered input, in the controller's input kind.
    pub u: Vec<f64>,
    /// Joint torques `[t1, t2]` (kept only by a full log).
    pub torque: Vec<f64>,
    /// Armature currents (a full log with motors).
    pub current: Vec<f64>,
    /// Armature voltages (a full log with motors).
    pub voltage: Vec<f64>,
    /// Whether this log keeps torques (and with motors currents and voltages) too.
    pub full: bool,
}

/// How one lane's run ended, with what was kept of it.
#[derive(Debug, Clone, PartialEq)]
pub struct Ended<S> {
    pub status: Status,
    /// Plant steps taken.
    pub steps: usize,
    /// The mechanical state where the run ended (the last finite one).
    pub x_final: [f64; 4],
    pub log: Option<RunLog>,
    /// The observer's result for this run.
    pub summary: S,
}

/// Runs (one per lane of `T`) in progress on plant `P` with `N` states under controller `C`,
/// watched by `O`.
#[derive(Debug, Clone)]
pub struct ClosedLoop<T, const N: usize, P, C, O>
where
    T: Real,
    O: Observer<T, N>,
{
    plant: P,
    controller: C,
    observer: O,
    grid: Grid,
    /// Where a parked lane rests: the reference angles, every rate and current zero.
    rest: [T; N],
    x: [T; N],
    cmd: [T; 2],
    u: [T; 2],
    step: usize,
    // The next control and log instants, counted up instead of `step % every` (an integer
    // division per step is a noticeable share of a step).
    next_control: usize,
    next_log: usize,
    /// Lanes that hold a run.
    runs: usize,
    /// Bit `i`: lane `i`'s run is going.
    active: u64,
    logs: Vec<Option<RunLog>>,
    ended: Vec<Option<Ended<O::Lane>>>,
}

impl<T, const N: usize, P, C, O> ClosedLoop<T, N, P, C, O>
where
    T: Real,
    P: Plant<T, N>,
    C: Controller<T>,
    O: Observer<T, N>,
{
    /// `runs` runs (`1..=T::LANES`; lanes past them are parked) from `x0`, with `logs[i]` the
    /// empty log of run `i` (`None`s when `grid.log_every` is `None`). `rest` is where
    /// a parked lane rests. The held input before the first sample is `u0` (it is replaced
    /// there).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        plant: P,
        controller: C,
        observer: O,
        grid: Grid,
        x0: [T; N],
        rest: [T; N],
        u0: [T; 2],
        logs: Vec<Option<RunLog>>,
    ) -> Self {
        let runs = logs.len();
        assert!(
            (1..=T::LANES).contains(&runs) && T::LANES <= 64,
            "1 to {} runs",
            T::LANES
        );
        let mut lp = ClosedLoop {
            plant,
            controller,
            observer,
            grid,
            rest,
            x: x0,
            cmd: [T::splat(0.0); 2],
            u: u0,
            step: 0,
            next_control: 0,
            next_log: if grid.log_every.is_some() {
                0
            } else {
                usize::MAX
            },
            runs,
            active: if runs == 64 {
                u64::MAX
            } else {
                (1u64 << runs) - 1
            },
            logs,
            ended: (0..runs).map(|_| None).collect(),
        };
        lp.park_ended();
        lp
    }

    /// Whether every run has ended.
    #[inline(always)]
    pub fn is_done(&self) -> bool {
        self.active == 0
    }

    /// Plant steps taken so far.
    pub fn step(&self) -> usize {
        self.step
    }

    /// The grid the runs share.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// The controller, with its running state.
    pub fn controller(&self) -> &C {
        &self.controller
    }

    /// Lane `i`'s ending (`None` while it runs), taken out.
    pub fn take_ended(&mut self, i: usize) -> Option<Ended<O::Lane>> {
        self.ended[i].take()
    }

    /// Every lane's ending, in lane order (`None` for a run still going).
    pub fn into_ended(self) -> Vec<Option<Ended<O::Lane>>> {
        self.ended
    }

    #[inline(always)]
    fn is_active(&self, i: usize) -> bool {
        self.active & (1u64 << i) != 0
    }

    /// Appends the sample `(x, u, cmd, tau)` at time `t` to lane `i`'s log.
    #[inline(always)]
    fn record(&mut self, i: usize, t: f64, x: &[T; N], u: &[T; 2], cmd: &[T; 2], tau: &[T; 2]) {
        if let Some(log) = &mut self.logs[i] {
            log.t.push(t);
            log.x.extend((0..4).map(|j| x[j].lane(i)));
            log.u.extend(u.iter().map(|v| v.lane(i)));
            if log.full {
                log.torque.extend(tau.iter().map(|v| v.lane(i)));
                if P::MOTORS {
                    log.current.extend((4..N).map(|j| x[j].lane(i)));
                    log.voltage.extend(cmd.iter().map(|v| v.lane(i)));
                }
            }
        }
    }

    /// Ends lane `i` at the current step with `status`, keeping `obs`'s result for it.
    fn finish(&mut self, i: usize, status: Status, obs: &O) {
        self.ended[i] = Some(Ended {
            status,
            steps: self.step,
            x_final: std::array::from_fn(|j| self.x[j].lane(i)),
            log: self.logs[i].take(),
            summary: obs.lane(i),
        });
        self.active &= !(1u64 << i);
    }

    /// Parks every lane that holds no running run.
    // Out of line, as every path that ends a run: kept apart, the hot loop is smaller and
    // each copy of the loop (plant x controller x lane width) compiles in less time. Bits are
    // unchanged: `Lanes` is plain arrays, whatever instruction set compiles it.
    #[cold]
    #[inline(never)]
    fn park_ended(&mut self) {
        for i in 0..T::LANES {
            if !self.is_active(i) {
                for j in 0..N {
                    self.x[j].set_lane(i, self.rest[j].lane(i));
                }
                for j in 0..2 {
                    self.u[j].set_lane(i, 0.0);
                    self.cmd[j].set_lane(i, 0.0);
                }
                self.plant.park_lane(i);
                self.controller.park_lane(i);
            }
        }
    }

    /// Ends the running lanes for which `status` says how, at the current step: the
    /// controller updates if it is due (on a copy: the lanes that go on take their own
    /// update), and the sample goes into the observer (a copy too) and the log.
    #[cold]
    #[inline(never)]
    fn end_lanes(&mut self, status: impl Fn(usize) -> Option<Status>) {
        let (cmd, u) = if self.step == self.next_control {
            let mut c = self.controller.clone();
            c.update(&self.plant, self.step as f64 * self.grid.dt, &self.x)
        } else {
            (self.cmd, self.u)
        };
        let x = self.x;
        let tau = self.plant.joint_torques(&x, &cmd);
        let mut obs = self.observer;
        obs.sample(self.step, &x, &u, &cmd, &tau);
        let t = self.step as f64 * self.grid.dt;
        for i in 0..self.runs {
            if let (true, Some(status)) = (self.is_active(i), status(i)) {
                self.record(i, t, &x, &u, &cmd, &tau);
                let inputs = [u[0].lane(i), u[1].lane(i), cmd[0].lane(i), cmd[1].lane(i)];
                let status = unless_non_finite(status, inputs.iter(), t);
                self.finish(i, status, &obs);
            }
        }
    }

    /// Ends the running lanes whose step from the current sample (in `self`) gave the
    /// non-finite state `next`, at the current step; `logged`: the sample is in the log.
    // `next` by value and the sample read back from `self`: a reference to one of the loop's
    // locals handed to a call left out of line keeps that local in memory for the whole
    // loop, not in registers.
    #[cold]
    #[inline(never)]
    fn end_non_finite(&mut self, next: [T; N], logged: bool) {
        let t = self.step as f64 * self.grid.dt;
        let (x, u, cmd) = (self.x, self.u, self.cmd);
        let tau = self.plant.joint_torques(&x, &cmd);
        let obs = self.observer;
        for i in 0..self.runs {
            if self.is_active(i) && !next.iter().all(|v| v.lane(i).is_finite()) {
                if !logged {
                    self.record(i, t, &x, &u, &cmd, &tau);
                }
                self.finish(i, Status::NonFinite { t }, &obs);
            }
        }
    }

    /// Advances at most `max_steps` plant steps; returns whether every run has ended.
    #[inline(always)]
    pub fn advance(&mut self, max_steps: usize) -> bool {
        if self.is_done() {
            return true;
        }
        let g = self.grid;
        let end = g.n_steps.min(self.step.saturating_add(max_steps));
        let log_every = g.log_every.unwrap_or(usize::MAX);
        let lim = T::splat(g.angle_limit);
        // What changes every step lives in locals, written back to `self` only before the
        // rare calls that read it there (runs ending, lanes parked): kept in `self`, the
        // state went through memory every step, and the next step's load of it, in other
        // widths than it was stored in, waited for the store (no store-to-load forwarding).
        let (mut x, mut u, mut cmd) = (self.x, self.u, self.cmd);
        let (mut step, mut next_control, mut next_log) =
            (self.step, self.next_control, self.next_log);
        macro_rules! store {
            () => {
                (self.x, self.u, self.cmd) = (x, u, cmd);
                (self.step, self.next_control, self.next_log) = (step, next_control, next_log);
            };
        }
        while step < end {
            if step == next_control {
                let t = step as f64 * g.dt;
                (cmd, u) = self.controller.update(&self.plant, t, &x);
                next_control += g.control_every;
            }
            let tau = self.plant.joint_torques(&x, &cmd);
            self.observer.sample(step, &x, &u, &cmd, &tau);
            let logged = step == next_log;
            if logged {
                let t = step as f64 * g.dt;
                for i in 0..self.runs {
                    if self.is_active(i) {
                        self.record(i, t, &x, &u, &cmd, &tau);
                    }
                }
                next_log = next_log.saturating_add(log_every);
            }
            let plant = &self.plant;
            // Inlined: a closure left out of line returns its state through memory and
            // stalls every RK4 stage.
            let next = rk4_step(
                #[inline(always)]
                |y| plant.deriv(y, &cmd),
                &x,
                g.dt,
            );
            let ended_non_finite = !T::all_finite(&next);
            if ended_non_finite {
                store!();
                self.end_non_finite(next, logged);
            }
            self.observer.stepped();
            x = next;
            step += 1;
            let (a1, a2) = (x[0].abs(), x[2].abs());
            let ended_on_angle = a1.any_gt(lim) | a2.any_gt(lim);
            if ended_on_angle {
                store!();
                let t = step as f64 * g.dt;
                let lim = g.angle_limit;
                // `move`: by reference, the closure would take the locals' addresses (see
                // `end_non_finite`).
                self.end_lanes(move |i| {
                    let (over1, over2) = (a1.lane(i) > lim, a2.lane(i) > lim);
                    let joint = if over1 { 1 } else { 2 };
                    (over1 || over2).then_some(Status::AngleLimit { t, joint })
                });
            }
            if ended_non_finite || ended_on_angle {
                store!();
                if self.is_done() {
                    return true;
                }
                self.park_ended();
                (x, u, cmd) = (self.x, self.u, self.cmd);
            }
        }
        store!();
        if self.step == g.n_steps {
            self.end_lanes(|_| Some(Status::Completed));
            return true;
        }
        false
    }

    /// Stops every run still going here with [`Status::Interrupted`], keeping what was
    /// logged and the sample where it stopped.
    pub fn interrupt(&mut self) {
        let t = self.step as f64 * self.grid.dt;
        let (x, u, cmd) = (self.x, self.u, self.cmd);
        let tau = self.plant.joint_torques(&x, &cmd);
        let obs = self.observer;
        for i in 0..self.runs {
            if self.is_active(i) {
                let logged = self.logs[i]
                    .as_ref()
                    .is_some_and(|l| l.t.last() == Some(&t));
                if !logged {
                    self.record(i, t, &x, &u, &cmd, &tau);
                }
                self.finish(i, Status::Interrupted { t }, &obs);
            }
        }
    }
}
