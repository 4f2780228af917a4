//! Closed-loop simulation of one run: the nonlinear plant (bare links, or links with DC
//! motors) under RK4 at step `dt`, the controller (the [`Feedback`] of `k`, `x_ref`, `u_ref`,
//! `pid`, or any [`Law`]; saturations) sampled every `control_dt` and held in between
//! (zero-order hold), and a
//! decimated log in a preallocated buffer. The loop itself is [`crate::closed_loop`]'s, the
//! same one the lock-step batch runs; this module checks a run's configuration and builds it.
//!
//! Timeline of step `k` (time `t_k = k dt`): if `k` is a control instant the controller reads
//! `x_k` and sets the held input; the sample `(t_k, x_k, u_k)` is logged if `k` is a multiple
//! of `log_every`; then RK4 advances the plant over `[t_k, t_k + dt]` with that input. The
//! last step `n = t_end / dt` is logged too, and so is the step where a run stops early.
//!
//! [`Simulator`] runs in chunks ([`Simulator::advance`]) so a caller can check for
//! interruption between them; [`simulate`] runs to the end.

use crate::closed_loop::{ClosedLoop, Ended, Grid, RunLog};
use crate::control::{Controller, Feedback};
use crate::error::{check_finite, check_finite_matrix, check_positive, Error, Result};
use crate::law::{build, start, Drive, Law, Start, Term};
use crate::model::{InputKind, Model, State, Vec2};
use crate::motor::Motor;
use crate::pid::Pid;
use crate::plant::{unstable_step, MotorPlant, Plant, PlantKind, RigidPlant};
pub use crate::record::MAX_SAMPLES;
use crate::record::{log_buffers, log_samples};
pub use crate::status::{Status, STATUS_NAMES};
use nalgebra::Matrix2x4;

/// Everything that defines one run besides the model and the initial state.
#[derive(Debug, Clone, PartialEq)]
pub struct SimConfig {
    /// End time, s (>= 0, a multiple of `dt`).
    pub t_end: f64,
    /// Plant step, s (> 0).
    pub dt: f64,
    /// Controller period, s: a multiple of `dt`. `None`: every plant step.
    pub control_dt: Option<f64>,
    /// State-feedback gain (2 x 4), in the units of `input`. `None`: open loop.
    pub k: Option<Matrix2x4<f64>>,
    /// Reference state (default upright at rest).
    pub x_ref: State,
    /// Feed-forward input at the reference; `None`: the gravity-holding input at `x_ref`.
    pub u_ref: Option<Vec2>,
    /// Symmetric saturation `|u_i| <= u_max[i]` of the commanded input; `None`: unlimited.
    pub u_max: Option<Vec2>,
    /// Stop when `|a1|` or `|a2|` exceeds this, rad; `None`: never stop on angle.
    pub angle_limit: Option<f64>,
    /// Log every this many plant steps (>= 1).
    pub log_every: usize,
    /// What the controller's output and the logged `u` are; `None`: the model's own inputs
    /// ([`Actuation::input`](crate::model::Actuation::input)).
    pub input: Option<InputKind>,
    /// Per-joint PID on the angles, added to the state feedback.
    pub pid: Option<[Pid; 2]>,
    /// DC motors at the joints; `None`: ideal torque actuators.
    pub motors: Option<[Motor; 2]>,
    /// Initial armature currents with motors, A (`None`: zero). Refused without motors:
    /// there are no currents to start from.
    pub i0: Option<Vec2>,
    /// The controller as a design; `None`: the feedback of `k`, `x_ref`, `u_ref` and `pid`,
    /// which must then be left at their defaults (the law holds its own).
    pub controller: Option<Law>,
}

impl SimConfig {
    /// An open-loop run to `t_end` at step `dt`, logging every step.
    pub fn new(t_end: f64, dt: f64) -> Self {
        SimConfig {
            t_end,
            dt,
            control_dt: None,
            k: None,
            x_ref: State::zeros(),
            u_ref: None,
            u_max: None,
            angle_limit: None,
            log_every: 1,
            input: None,
            pid: None,
            motors: None,
            i0: None,
            controller: None,
        }
    }
}

/// `value / dt` as an integer, if `value` is (to rounding) a whole multiple of `dt`.
fn steps_of(name: &str, value: f64, dt: f64) -> Result<usize> {
    let ratio = value / dt;
    let n = ratio.round();
    if !(n.is_finite() && n <= usize::MAX as f64 / 2.0) || (ratio - n).abs() > 1e-9 * n.max(1.0) {
        return Err(Error::invalid(
            name,
            value,
            &format!("a whole multiple of dt = {dt}"),
        ));
    }
    Ok(n as usize)
}

/// A logged run. Arrays are row-major: sample `i` of `x` is `x[4 i .. 4 i + 4]`, of `u`
/// `u[2 i .. 2 i + 2]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    pub t: Vec<f64>,
    /// Mechanical states `[a1, a1', a2, a2']`.
    pub x: Vec<f64>,
    /// The input the controller delivered (after every limit), in the run's input kind.
    pub u: Vec<f64>,
    /// Physical joint torques `[t1, t2]` acting on the links (with motors: `n km i`).
    pub torque: Vec<f64>,
    /// Armature currents, A (empty without motors).
    pub current: Vec<f64>,
    /// Armature voltages, V (empty without motors).
    pub voltage: Vec<f64>,
    pub status: Status,
    /// Plant steps taken.
    pub steps: usize,
    /// Mechanical state where the run ended (the last finite one).
    pub x_final: State,
}

impl Trajectory {
    /// Number of logged samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether nothing was logged (never the case for a finished run).
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

/// Everything checked before a run, shared by both plants.
struct Checked {
    n_steps: usize,
    control_every: usize,
    angle_limit: f64,
    samples: usize,
    u_ref: Vec2,
    input: InputKind,
}

/// The time grid of a run: `dt`, `t_end` and `control_dt` checked, and the number of plant
/// steps and plant steps per controller sample. The one rule for single runs and batches.
pub(crate) fn time_grid(t_end: f64, dt: f64, control_dt: Option<f64>) -> Result<(usize, usize)> {
    check_positive("dt", dt)?;
    if !(t_end.is_finite() && t_end >= 0.0) {
        return Err(Error::invalid("t_end", t_end, "a finite number >= 0"));
    }
    let n_steps = steps_of("t_end", t_end, dt)?;
    let control_every = match control_dt {
        None => 1,
        Some(c) => {
            check_positive("control_dt", c)?;
            match steps_of("control_dt", c, dt)? {
                0 => {
                    return Err(Error::invalid(
                        "control_dt",
                        c,
                        &format!("a whole multiple of dt = {dt} (at least dt)"),
                    ))
                }
                n => n,
            }
        }
    };
    Ok((n_steps, control_every))
}

/// Refuses initial currents without motors: there are none to start, and dropping the
/// caller's `i0` silently would hide a mistake.
pub fn check_i0(cfg: &SimConfig) -> Result<()> {
    if cfg.i0.is_some() && cfg.motors.is_none() {
        return Err(Error::invalid(
            "i0",
            "given",
            "None without motors (there are no currents)",
        ));
    }
    Ok(())
}

fn check(model: &Model, x0: &State, cfg: &SimConfig) -> Result<Checked> {
    check_finite("x0", x0.as_slice())?;
    let input = model.actuated().input(cfg.input)?;
    let (n_steps, control_every) = time_grid(cfg.t_end, cfg.dt, cfg.control_dt)?;
    if cfg.log_every == 0 {
        return Err(Error::invalid("log_every", 0, "an integer >= 1"));
    }
    if let Some(k) = &cfg.k {
        check_finite_matrix("K", k)?;
    }
    check_finite("x_ref", cfg.x_ref.as_slice())?;
    if let Some(u) = cfg.u_ref {
        check_finite("u_ref", u.as_slice())?;
    }
    if let Some(u) = cfg.u_max {
        for i in 0..2 {
            if u[i].is_nan() || u[i] < 0.0 {
                return Err(Error::invalid(
                    &format!("u_max[{i}]"),
                    u[i],
                    "a number >= 0 (or inf for no limit)",
                ));
            }
        }
    }
    if let Some(pid) = &cfg.pid {
        let ts = control_every as f64 * cfg.dt;
        for p in pid {
            p.validate()?;
            // The derivative's gain per sample: inf would turn the first sample's 0 into NaN.
            if !(p.kd / (p.tf + ts)).is_finite() {
                return Err(Error::invalid(
                    "kd",
                    p.kd,
                    &format!(
                        "a gain with kd / (tf + control_dt) finite (tf = {}, control_dt = {ts})",
                        p.tf
                    ),
                ));
            }
        }
    }
    if let Some(motors) = &cfg.motors {
        for m in motors {
            m.validate()?;
        }
    }
    if let Some(i0) = &cfg.i0 {
        check_finite("i0", i0.as_slice())?;
    }
    let angle_limit = match cfg.angle_limit {
        None => f64::INFINITY,
        Some(a) => {
            check_positive("angle_limit", a)?;
            a
        }
    };
    let samples = log_samples(n_steps, cfg.log_every)?;
    let u_ref = cfg
        .u_ref
        .unwrap_or_else(|| model.gravity_input(cfg.x_ref[0], cfg.x_ref[2], input));
    Ok(Checked {
        n_steps,
        control_every,
        angle_limit,
        samples,
        u_ref,
        input,
    })
}

/// The plant of a checked run, with its initial state.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Setup {
    Rigid(RigidPlant, [f64; 4]),
    Motors(MotorPlant, [f64; 6]),
}

/// A run checked and ready to build: its grid, controller and plant.
#[derive(Debug, Clone)]
pub(crate) struct Prepared {
    pub(crate) grid: Grid,
    pub(crate) controller: Start,
    pub(crate) setup: Setup,
    /// Samples a log at `cfg.log_every` holds.
    pub(crate) samples: usize,
}

impl Prepared {
    /// Which plant the run has.
    pub(crate) fn plant_kind(&self) -> PlantKind {
        match self.setup {
            Setup::Rigid(..) => PlantKind::Rigid,
            Setup::Motors(..) => PlantKind::Motors,
        }
    }

    /// Where a parked lane of this run rests: at the reference angles, everything else zero.
    pub(crate) fn rest<const N: usize>(&self) -> [f64; N] {
        let r = self.controller.x_ref();
        std::array::from_fn(|j| if j == 0 || j == 2 { r[j] } else { 0.0 })
    }
}

/// What a run of a model with passive joint `j` must have (its inputs joint torques, checked
/// with the grid): nothing asked of the passive joint. With motors, the passive joint has
/// none ([`MotorPlant`]), so it starts with no current either.
fn check_underactuated(cfg: &SimConfig, j: usize) -> Result<()> {
    let joint = ["shoulder", "elbow"][j];
    if let Some(i0) = cfg.i0 {
        if i0[j] != 0.0 {
            return Err(Error::invalid(
                &format!("i0[{j}]"),
                i0[j],
                &format!("0: the {joint} is passive and has no motor"),
            ));
        }
    }
    if let Some(u) = cfg.u_ref {
        if u[j] != 0.0 {
            return Err(Error::invalid(
                &format!("u_ref[{j}]"),
                u[j],
                &format!("0: the {joint} is passive"),
            ));
        }
    }
    if let Some(pid) = &cfg.pid {
        let p = &pid[j];
        if [p.kp, p.ki, p.kd].iter().any(|&v| v != 0.0) {
            return Err(Error::invalid(
                &format!("pid[{j}]"),
                format!("kp = {}, ki = {}, kd = {}", p.kp, p.ki, p.kd),
                &format!("all gains zero: the {joint} is passive (tune_pid gives that)"),
            ));
        }
    }
    if let Some(k) = &cfg.k {
        if k.row(j).iter().any(|&v| v != 0.0) {
            return Err(Error::invalid(
                "K",
                format!("{:?}", k.row(j).iter().collect::<Vec<_>>()),
                &format!("a zero row {j}: the {joint} is passive (one row per driven joint)"),
            ));
        }
    }
    Ok(())
}

/// `cfg` with the feedback of its controller `law` in `k`, `x_ref`, `u_ref` and `pid` (so
/// that one set of checks holds for both ways of giving it), and the law's feed-forward
/// terms.
fn unfold(model: &Model, cfg: &SimConfig, law: &Law) -> Result<(SimConfig, Vec<Term>)> {
    let given = [
        ("K", cfg.k.is_some()),
        ("x_ref", cfg.x_ref != State::zeros()),
        ("u_ref", cfg.u_ref.is_some()),
        ("pid", cfg.pid.is_some()),
    ];
    if let Some((name, _)) = given.iter().find(|(_, g)| *g) {
        return Err(Error::invalid(
            name,
            "given",
            "None when controller is given (the controller holds its own)",
        ));
    }
    let (lqr, terms) = law.parts();
    let mut out = cfg.clone();
    out.controller = None;
    match lqr {
        Some(l) => {
            out.k = l.gain_for(model)?;
            out.x_ref = l.x_ref;
            out.u_ref = l.u_ref;
            out.pid = l.pid;
        }
        // Feed-forward alone: its input and nothing else.
        None => out.u_ref = Some(Vec2::zeros()),
    }
    if let Some(j) = model.actuated().passive() {
        for term in &terms {
            if let Term::Schedule(s) = term {
                if let Some(i) = s.inputs().iter().position(|u| u[j] != 0.0) {
                    return Err(Error::invalid(
                        &format!("u[{i}, {j}]"),
                        s.inputs()[i][j],
                        &format!(
                            "0: the {} is passive (a schedule gives joint torques, the \
                             passive column zero)",
                            ["shoulder", "elbow"][j]
                        ),
                    ));
                }
            }
        }
    }
    Ok((out, terms))
}

/// Checks a run and builds its plant and controller: every rule a run must pass, for single
/// runs and batches alike (the batch plans its runs with this).
pub(crate) fn prepare(model: &Model, x0: &State, cfg: &SimConfig) -> Result<Prepared> {
    check_i0(cfg)?;
    let law = cfg.controller.clone();
    // Without a controller, `cfg` itself: a batch plans each of its runs through here.
    let unfolded;
    let (cfg, terms) = match &law {
        None => (cfg, Vec::new()),
        Some(l) => {
            let (c, terms) = unfold(model, cfg, l)?;
            unfolded = c;
            (&unfolded, terms)
        }
    };
    let mut c = check(model, x0, cfg)?;
    if let Some(j) = model.actuated().passive() {
        check_underactuated(cfg, j)?;
        // The reference input of the driven joint alone: a posture whose passive joint
        // needs a torque is no equilibrium of this plant, and the loop cannot hold it.
        c.u_ref[j] = 0.0;
    }
    let ts = c.control_every as f64 * cfg.dt;
    let feedback = Feedback::new(cfg.k, cfg.x_ref, c.u_ref, cfg.u_max, cfg.pid, c.input, ts);
    let controller = start(law.as_ref(), feedback, terms);
    let x = [x0[0], x0[1], x0[2], x0[3]];
    let setup = match cfg.motors {
        None => Setup::Rigid(RigidPlant::new(model), x),
        Some(motors) => {
            let i0 = cfg.i0.unwrap_or_else(Vec2::zeros);
            let plant = MotorPlant::new(model, motors)?;
            Setup::Motors(plant, [x[0], x[1], x[2], x[3], i0[0], i0[1]])
        }
    };
    let unstable = match &setup {
        Setup::Rigid(p, x) => unstable_step(p, x, &[0.0; 2], cfg.dt),
        Setup::Motors(p, x) => unstable_step(p, x, &[0.0; 2], cfg.dt),
    };
    if let Some(limit) = unstable {
        return Err(Error::invalid(
            "dt",
            cfg.dt,
            &format!(
                "<= {limit:.4e} s, the largest step at which RK4 is stable for this plant's \
                 fastest decaying mode (at x0){}",
                if cfg.motors.is_some() {
                    "; the motors' electrical poles set it"
                } else {
                    ""
                }
            ),
        ));
    }
    Ok(Prepared {
        grid: Grid {
            dt: cfg.dt,
            n_steps: c.n_steps,
            control_every: c.control_every,
            log_every: Some(cfg.log_every),
            angle_limit: c.angle_limit,
        },
        controller,
        setup,
        samples: c.samples,
    })
}

/// A single run's loop, whatever its plant and controller: the loop is compiled for each,
/// and called through this once per chunk of steps.
trait Run: Send {
    fn advance(&mut self, max_steps: usize) -> bool;
    fn interrupt(&mut self);
    fn take_ended(&mut self) -> Option<Ended<()>>;
    fn n_steps(&self) -> usize;
    fn is_done(&self) -> bool;
    fn clone_box(&self) -> Box<dyn Run>;
}

impl<const N: usize, P, C> Run for ClosedLoop<f64, N, P, C, ()>
where
    P: Plant<f64, N> + Send + 'static,
    C: Controller<f64> + Send + 'static,
{
    fn advance(&mut self, max_steps: usize) -> bool {
        ClosedLoop::advance(self, max_steps)
    }
    fn interrupt(&mut self) {
        ClosedLoop::interrupt(self)
    }
    fn take_ended(&mut self) -> Option<Ended<()>> {
        ClosedLoop::take_ended(self, 0)
    }
    fn n_steps(&self) -> usize {
        self.grid().n_steps
    }
    fn is_done(&self) -> bool {
        ClosedLoop::is_done(self)
    }
    fn clone_box(&self) -> Box<dyn Run> {
        Box::new(self.clone())
    }
}

/// A run in progress: validated configuration, current state, controller, preallocated log.
pub struct Simulator(Box<dyn Run>);

impl Clone for Simulator {
    fn clone(&self) -> Self {
        Simulator(self.0.clone_box())
    }
}

impl std::fmt::Debug for Simulator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulator")
            .field("n_steps", &self.n_steps())
            .field("done", &self.is_done())
            .finish_non_exhaustive()
    }
}

/// Builds a single run's loop on `plant` from `x0`, with the full log, for any controller.
struct Single<'a, const N: usize, P> {
    prepared: &'a Prepared,
    plant: P,
    x0: [f64; N],
    log: RunLog,
}

impl<const N: usize, P: Plant<f64, N> + Send + 'static> Drive<f64> for Single<'_, N, P> {
    type Out = Box<dyn Run>;
    fn drive<C: Controller<f64> + Send + 'static>(self, controller: C) -> Box<dyn Run> {
        let p = self.prepared;
        Box::new(ClosedLoop::new(
            self.plant,
            controller,
            (),
            p.grid,
            self.x0,
            p.rest(),
            p.controller.u_ref(),
            vec![Some(self.log)],
        ))
    }
}

/// A single run's loop from its checked form, with the full log.
fn single<const N: usize, P: Plant<f64, N> + Send + 'static>(
    p: &Prepared,
    plant: P,
    x0: [f64; N],
    log_every: usize,
) -> Result<Box<dyn Run>> {
    let n = p.samples;
    let two = if P::MOTORS { 2 * n } else { 0 };
    let [t, x, u, torque, current, voltage] =
        log_buffers([n, 4 * n, 2 * n, 2 * n, two, two], log_every)?;
    let log = RunLog {
        t,
        x,
        u,
        torque,
        current,
        voltage,
        full: true,
    };
    let d = Single {
        prepared: p,
        plant,
        x0,
        log,
    };
    Ok(build(|_| &p.controller, d))
}

impl Simulator {
    /// Validates and allocates a run of `model` (the bare links) from `x0`, with the DC
    /// motors of `cfg.motors` if any.
    pub fn new(model: &Model, x0: &State, cfg: &SimConfig) -> Result<Self> {
        let p = prepare(model, x0, cfg)?;
        Ok(Simulator(match p.setup {
            Setup::Rigid(plant, x) => single(&p, plant, x, cfg.log_every)?,
            Setup::Motors(plant, x) => single(&p, plant, x, cfg.log_every)?,
        }))
    }

    /// Total plant steps of the run.
    pub fn n_steps(&self) -> usize {
        self.0.n_steps()
    }

    /// Whether the run has ended.
    pub fn is_done(&self) -> bool {
        self.0.is_done()
    }

    /// Advances at most `max_steps` plant steps; returns whether the run has ended.
    #[inline(always)]
    pub fn advance(&mut self, max_steps: usize) -> bool {
        self.0.advance(max_steps)
    }

    /// Stops the run here with [`Status::Interrupted`], keeping what was logged.
    pub fn interrupt(&mut self) {
        self.0.interrupt()
    }

    /// The log (the run is interrupted first if it has not ended).
    pub fn into_trajectory(mut self) -> Trajectory {
        self.interrupt();
        trajectory(self.0.take_ended().expect("an interrupted run has ended"))
    }
}

fn trajectory(e: Ended<()>) -> Trajectory {
    let log = e.log.expect("a single run keeps its log");
    Trajectory {
        t: log.t,
        x: log.x,
        u: log.u,
        torque: log.torque,
        current: log.current,
        voltage: log.voltage,
        status: e.status,
        steps: e.steps,
        x_final: State::from(e.x_final),
    }
}

/// Runs a whole simulation.
pub fn simulate(model: &Model, x0: &State, cfg: &SimConfig) -> Result<Trajectory> {
    simulate_with(model, x0, cfg, &mut || false)
}

/// Plant steps between two calls of a `stop` poll: a millisecond or two of work.
pub const STEPS_PER_POLL: usize = 20_000;

/// Runs a whole simulation, asking `stop` every [`STEPS_PER_POLL`] steps whether to give up
/// (the run then ends with [`Status::Interrupted`], keeping its samples).
pub fn simulate_with(
    model: &Model,
    x0: &State,
    cfg: &SimConfig,
    stop: &mut dyn FnMut() -> bool,
) -> Result<Trajectory> {
    let mut run = Simulator::new(model, x0, cfg)?;
    while !run.advance(STEPS_PER_POLL) {
        if stop() {
            break;
        }
    }
    Ok(run.into_trajectory())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn i0_without_motors_is_refused_by_the_core() {
        let mut cfg = SimConfig::new(1e-4, 1e-5);
        cfg.i0 = Some(Vec2::new(0.1, 0.0));
        let e = simulate(&Model::paper(), &State::zeros(), &cfg).unwrap_err();
        assert!(e.to_string().contains("i0"), "{e}");
        let e = Simulator::new(&Model::paper(), &State::zeros(), &cfg).unwrap_err();
        assert!(e.to_string().contains("i0"), "{e}");
        cfg.motors = Some([Motor::maxon_re25_gp32a(); 2]);
        let traj = simulate(&Model::paper(), &State::zeros(), &cfg).unwrap();
        assert_eq!(traj.current[0], 0.1);
    }

    #[test]
    fn status_codes_index_the_names() {
        let all = [
            Status::Completed,
            Status::NonFinite { t: 0.0 },
            Status::AngleLimit { t: 0.0, joint: 1 },
            Status::Interrupted { t: 0.0 },
        ];
        for (i, s) in all.iter().enumerate() {
            assert_eq!(s.code() as usize, i);
            assert_eq!(STATUS_NAMES[i], s.name());
        }
    }

    fn energy_drift(dt: f64) -> f64 {
        let m = Model::uniform_rods(0.5, 0.5, 1.0, 1.0).unwrap();
        let x0 = State::new(0.5, 0.0, 0.0, 0.0);
        let mut cfg = SimConfig::new(10.0, dt);
        cfg.log_every = 10;
        let traj = simulate(&m, &x0, &cfg).unwrap();
        assert_eq!(traj.status, Status::Completed);
        let e0 = m.energy(&x0);
        traj.x
            .chunks(4)
            .map(|x| ((m.energy(&State::from_column_slice(x)) - e0) / e0).abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn rk4_energy_drift_is_small_and_fourth_order() {
        let d1 = energy_drift(1e-3);
        let d2 = energy_drift(5e-4);
        assert!(d1 < 1e-7, "drift {d1}");
        assert!((10.0..20.0).contains(&(d1 / d2)), "ratio {}", d1 / d2);
    }

    #[test]
    fn samples_land_on_the_log_grid() {
        let m = Model::paper();
        let mut cfg = SimConfig::new(0.01, 1e-4);
        cfg.log_every = 30;
        let traj = simulate(&m, &State::new(0.01, 0.0, 0.0, 0.0), &cfg).unwrap();
        assert_eq!(traj.steps, 100);
        // 0, 30, 60, 90 and the final step 100.
        assert_eq!(traj.len(), 5);
        assert!((traj.t[4] - 0.01).abs() < 1e-15);
        assert_eq!(traj.x.len(), 20);
    }

    #[test]
    fn a_falling_run_stops_at_the_angle_limit_and_keeps_its_samples() {
        let m = Model::paper();
        let mut cfg = SimConfig::new(10.0, 1e-3);
        cfg.angle_limit = Some(1.0);
        let traj = simulate(&m, &State::new(0.1, 0.0, 0.0, 0.0), &cfg).unwrap();
        match traj.status {
            Status::AngleLimit { t, .. } => assert!(t > 0.1 && t < 10.0),
            s => panic!("{s:?}"),
        }
        let last = traj.len() - 1;
        assert!(traj.x[4 * last].abs() > 1.0 || traj.x[4 * last + 2].abs() > 1.0);
        assert!(traj.x.iter().all(|v| v.is_finite()));
    }

    #[test]
    fn saturation_bounds_the_input() {
        let m = Model::paper();
        let mut cfg = SimConfig::new(1.0, 1e-3);
        cfg.k = Some(Matrix2x4::from_element(50.0));
        cfg.u_max = Some(Vec2::new(0.5, 0.25));
        let traj = simulate(&m, &State::new(0.2, 0.0, -0.1, 0.0), &cfg).unwrap();
        assert!(traj
            .u
            .chunks(2)
            .all(|u| u[0].abs() <= 0.5 && u[1].abs() <= 0.25));
        assert!(traj.u.chunks(2).any(|u| u[0].abs() == 0.5));
    }

    #[test]
    fn a_non_finite_input_at_the_last_sample_is_not_a_completed_run() {
        // Found by fuzzing: with no step after the last sample, a NaN or infinite input
        // there never reached the state, and the run said "completed".
        let m = Model::paper();
        let mut cfg = SimConfig::new(0.0, 1e-3);
        cfg.k = Some(Matrix2x4::from_element(1e308));
        let tr = simulate(&m, &State::new(10.0, 0.0, 0.0, 0.0), &cfg).unwrap();
        assert_eq!(tr.status, Status::NonFinite { t: 0.0 });
        assert!(tr.x.iter().all(|v| v.is_finite()) && !tr.u[0].is_finite());
        // The same run over a step stops in that step, at the same sample.
        cfg.t_end = 1e-3;
        let tr = simulate(&m, &State::new(10.0, 0.0, 0.0, 0.0), &cfg).unwrap();
        assert_eq!((tr.status, tr.steps), (Status::NonFinite { t: 0.0 }, 0));
        // A derivative gain whose per-sample factor kd / (tf + control_dt) overflows.
        let mut cfg = SimConfig::new(0.0, 1e-5);
        cfg.pid = Some([Pid::new(1e-300, 0.0, f64::MAX, 0.0).unwrap(); 2]);
        match Simulator::new(&m, &State::zeros(), &cfg) {
            Err(Error::InvalidParameter { name, .. }) => assert_eq!(name, "kd"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn bad_configuration_is_named() {
        let m = Model::paper();
        let x0 = State::zeros();
        let name_of = |cfg: &SimConfig| match Simulator::new(&m, &x0, cfg) {
            Err(Error::InvalidParameter { name, .. }) => name,
            other => panic!("{other:?}"),
        };
        let mut cfg = SimConfig::new(1.0, 0.0);
        assert_eq!(name_of(&cfg), "dt");
        cfg.dt = 1e-3;
        cfg.control_dt = Some(1.5e-3);
        assert_eq!(name_of(&cfg), "control_dt");
        cfg.control_dt = None;
        cfg.t_end = f64::NAN;
        assert_eq!(name_of(&cfg), "t_end");
        cfg.t_end = 1.0;
        cfg.log_every = 0;
        assert_eq!(name_of(&cfg), "log_every");
    }
}
