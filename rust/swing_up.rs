//! Swing-up from hanging to upright under a torque limit: energy shaping with partial
//! feedback linearization while swinging, an LQR catch once the state is in the LQR's basin.
//!
//! Every torque here is a joint torque (`InputKind::Joint`); the passive joint's is exactly
//! 0 and each driven one is clamped at `u_max`. `E` is the model's energy
//! ([`crate::model::energies`]), `E_top = p4 + p5` upright at rest, `E_n = (E_top - E) /
//! (2 E_top)` the energy still missing as a fraction of hanging's (1 hanging, 0 at the top).
//! Angles are wrapped to the nearest upright (`a - 2 pi round(a / 2 pi)`, ties to even), the
//! elbow's relative angle `q2 = a2 - a1` too; `w2 = a2' - a1'` is the elbow's rate. The
//! accelerations without input `a0 = M^-1 h` come from the model's [`accel`].
//!
//! - **Acrobot** (elbow driven): Spong's swing-up as Drake's `AcrobotSpongController` writes it
//!   (`drake` @ 0687b71, `examples/acrobot/spong_controller.h`; Spong, "The swing up control
//!   problem for the acrobot", IEEE CSM 1995): the collocated linearization makes
//!   `q2'' = v = -kp (q2 - q2_kick) - kd w2`, and the pumping torque `ke u_max E_n w2` adds
//!   energy at the rate `ke u_max E_n w2^2 >= 0`. Kick: hanging at rest is an equilibrium
//!   of that law, so while `E` is within `kick_energy (2 E_top)` of hanging the elbow's
//!   set point is `q2_kick = kick` rad instead of 0.
//! - **Pendubot** (shoulder driven): the energy-based law of Fantoni, Lozano and Spong
//!   ("Energy based control of the Pendubot", IEEE TAC 45(4), 2000), from the Lyapunov
//!   function `ke E~^2/2 + (a1'^2 + kp a1^2)/2` with `E~ = -E_n`: with `a1'' = alpha t1 + a0_1`,
//!   `t1 = -(kd a1' + a0_1 + kp a1) / (ke E~ / p1 + alpha)` (`alpha = p2 / det M`), which is
//!   the collocated PD linearization when `ke = 0`. It drives link 1 up and `E` to `E_top`;
//!   the wrapped hanging shoulder angle `pi` is its own kick. `ke < p1 alpha` keeps the
//!   denominator positive on the way (`alpha >= 1 / p1`, so `ke < 1` always does).
//! - **Fully actuated**: Åström and Furuta's energy pumping ("Swinging up a pendulum by
//!   energy control", Automatica 36, 2000) on the arm held straight: computed torque makes
//!   `q2'' = -kp q2 - kd w2` and `a1'' = ke E_n sgn(a1')`, `sgn(0) = +1` (the kick).
//!
//! The catch: `u = -K x` (wrapped `x`) from the LQR at upright with `S` its cost-to-go;
//! a lane switches to it when `x' S x < rho` and back to swinging only when
//! `x' S x > hysteresis rho`. `rho` defaults to a sampled estimate
//! ([`crate::basin::sampled_level`]), raised along the swing's approach where the swing from
//! hanging does not catch with it ([`crate::basin::swing_up_design`]).

use crate::control::Controller;
use crate::error::{Error, Result};
use crate::fastmath::Trig;
use crate::lanes::Real;
use crate::linearize::linearize;
use crate::lqr::lqr;
use crate::model::{accel, energies, mass_off, Actuation, InputKind, Lumped, Model, State};
use crate::plant::Plant;
use nalgebra::{DMatrix, DVector, Matrix2x4, Matrix4};

/// Which swing-up law a model's actuation takes (module notes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SwingLaw {
    Acrobot,
    Pendubot,
    FullyActuated,
}

impl SwingLaw {
    /// `"acrobot"`, `"pendubot"` or `"fully_actuated"`.
    pub fn name(self) -> &'static str {
        match self {
            SwingLaw::Acrobot => "acrobot",
            SwingLaw::Pendubot => "pendubot",
            SwingLaw::FullyActuated => "fully_actuated",
        }
    }

    pub fn of(actuated: Actuation) -> SwingLaw {
        match actuated {
            Actuation::Elbow => SwingLaw::Acrobot,
            Actuation::Shoulder => SwingLaw::Pendubot,
            Actuation::Both => SwingLaw::FullyActuated,
        }
    }
}

/// The swing-up's gains; what each means depends on the [`SwingLaw`] (module notes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gains {
    /// Position gain, 1/s^2.
    pub kp: f64,
    /// Rate gain, 1/s.
    pub kd: f64,
    /// Energy gain: s/rad (acrobot), dimensionless (pendubot), rad/s^2 (fully actuated).
    pub ke: f64,
    /// The acrobot's elbow set point near hanging, rad.
    pub kick: f64,
    /// How far above hanging the kick stops, as a fraction of `2 E_top`.
    pub kick_energy: f64,
}

impl Gains {
    /// Defaults tested on DFKI's v1 acrobot and pendubot, Drake's acrobot, uniform rods and
    /// the human arm (fully actuated), each with the default level of
    /// [`crate::basin::swing_up_design`]. Gymnasium's acrobot reaches the top's energy with the
    /// acrobot's but does not enter the sampled basin within 10 s: tune `kp`, `kd`, `ke`,
    /// `kick` there.
    pub fn default_for(law: SwingLaw) -> Gains {
        match law {
            SwingLaw::Acrobot => Gains {
                kp: 30.9,
                kd: 15.6,
                ke: 10.0,
                kick: 0.89,
                kick_energy: 0.02,
            },
            SwingLaw::Pendubot => Gains {
                kp: 0.044,
                kd: 1.0,
                ke: 0.556,
                kick: 0.0,
                kick_energy: 0.0,
            },
            SwingLaw::FullyActuated => Gains {
                kp: 50.0,
                kd: 10.0,
                ke: 200.0,
                kick: 0.0,
                kick_energy: 0.0,
            },
        }
    }

    fn validate(&self) -> Result<()> {
        for (name, v) in [
            ("kp", self.kp),
            ("kd", self.kd),
            ("ke", self.ke),
            ("kick_energy", self.kick_energy),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::invalid(name, v, "a finite number >= 0"));
            }
        }
        if !self.kick.is_finite() {
            return Err(Error::invalid("kick", self.kick, "a finite angle, rad"));
        }
        Ok(())
    }
}

/// What a swing-up design may be told besides the model and the torque limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// `None`: [`Gains::default_for`] the model's law.
    pub gains: Option<Gains>,
    /// The catch's LQR weights: `Q = diag(q)` on `[a1, a1', a2, a2']`, `R = diag(r)` on the
    /// joint torques (the driven joints' entries).
    pub q: [f64; 4],
    pub r: [f64; 2],
    /// The catch's entry level; `None`: the `level` estimate of [`SwingUpDesign::new`]
    /// with `samples` states.
    pub rho: Option<f64>,
    pub samples: usize,
    /// The catch is left above `hysteresis rho` (>= 1).
    pub hysteresis: f64,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            gains: None,
            q: [10.0, 1.0, 10.0, 1.0],
            r: [1.0, 1.0],
            rho: None,
            samples: 32,
            hysteresis: 2.0,
        }
    }
}

/// How a design finds its catch's level: `(model, K, S, u_max, samples) -> rho`.
pub type Level = dyn Fn(&Model, &Matrix2x4<f64>, &Matrix4<f64>, f64, usize) -> Result<f64>;

/// `x' S x`, summed in index order.
pub fn cost(s: &Matrix4<f64>, x: &[f64; 4]) -> f64 {
    let mut c = 0.0;
    for i in 0..4 {
        for j in 0..4 {
            c += s[(i, j)] * x[i] * x[j];
        }
    }
    c
}

/// A validated swing-up design for one model (module notes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwingUpDesign {
    pub links: Lumped<f64>,
    pub law: SwingLaw,
    /// Torque limit of each driven joint, N m.
    pub u_max: f64,
    pub gains: Gains,
    /// The catch's gain on joint torques, the passive joint's row zero.
    pub k: [[f64; 4]; 2],
    /// The catch's cost-to-go matrix.
    pub s: [[f64; 4]; 4],
    pub rho: f64,
    pub hysteresis: f64,
}

impl SwingUpDesign {
    /// The design for `model` under the torque limit `u_max` (N m, each driven joint);
    /// without `options.rho`, the level is `level(model, K, S, u_max, samples)` (the
    /// sampled estimate lives above the simulator: [`crate::basin::swing_up_design`]).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `u_max`, a gain, `q`, `r`, `rho`, `samples` or
    /// `hysteresis` out of range; the LQR's errors for weights it cannot use.
    pub fn new(model: &Model, u_max: f64, options: &Options, level: &Level) -> Result<Self> {
        if !(u_max.is_finite() && u_max > 0.0) {
            return Err(Error::invalid("u_max", u_max, "a finite torque > 0, N m"));
        }
        let law = SwingLaw::of(model.actuated());
        let gains = options.gains.unwrap_or_else(|| Gains::default_for(law));
        gains.validate()?;
        if !(options.hysteresis.is_finite() && options.hysteresis >= 1.0) {
            return Err(Error::invalid(
                "hysteresis",
                options.hysteresis,
                "a finite number >= 1 (the exit level over the entry level)",
            ));
        }
        for (i, &v) in options.q.iter().enumerate() {
            if !(v.is_finite() && v > 0.0) {
                let why = "a finite weight > 0 (the catch's basin is an ellipsoid of S)";
                return Err(Error::invalid(&format!("q[{i}]"), v, why));
            }
        }
        let (k, s) = catch_lqr(model, options.q, options.r)?;
        let rho = match options.rho {
            Some(r) if r.is_finite() && r > 0.0 => r,
            Some(r) => return Err(Error::invalid("rho", r, "a finite level > 0")),
            None => level(model, &k, &s, u_max, options.samples)?,
        };
        Ok(SwingUpDesign {
            links: model.lumped(),
            law,
            u_max,
            gains,
            k: std::array::from_fn(|r| std::array::from_fn(|c| k[(r, c)])),
            s: std::array::from_fn(|r| std::array::from_fn(|c| s[(r, c)])),
            rho,
            hysteresis: options.hysteresis,
        })
    }

    /// The catch's cost-to-go `x' S x` at `x` (angles wrapped to the nearest upright).
    pub fn cost_to_go(&self, x: &State) -> f64 {
        let w = [wrap(x[0]), x[1], wrap(x[2]), x[3]];
        cost(&Matrix4::from_fn(|r, c| self.s[r][c]), &w)
    }
}

/// The LQR at upright on joint torques: `K` (2 x 4, the passive row zero) and `S`.
pub fn catch_lqr(
    model: &Model,
    q: [f64; 4],
    r: [f64; 2],
) -> Result<(Matrix2x4<f64>, Matrix4<f64>)> {
    let lin = linearize(model, &State::zeros(), None, InputKind::Joint)?;
    let driven = model.actuated().driven();
    let r_driven: Vec<f64> = driven.iter().map(|&j| r[j]).collect();
    let qm = DMatrix::from_diagonal(&DVector::from_column_slice(&q));
    let rm = DMatrix::from_diagonal(&DVector::from_vec(r_driven));
    let d = lqr(&lin.a, &lin.b, &qm, &rm)
        .map_err(|e| e.for_diagonal("Q", "q", &q).for_diagonal("R", "r", &r))?;
    let mut k = Matrix2x4::zeros();
    for (row, &j) in driven.iter().enumerate() {
        for c in 0..4 {
            k[(j, c)] = d.k[(row, c)];
        }
    }
    Ok((k, Matrix4::from_fn(|r, c| d.s[(r, c)])))
}

/// `2^52 + 2^51`: adding and subtracting it rounds to the nearest integer, ties to even,
/// for `|v| < 2^51` (two IEEE operations, the same bits in every lane).
const ROUNDER: f64 = 6_755_399_441_055_744.0;

/// `a` wrapped to the nearest multiple of `2 pi`, as an offset from it.
#[inline(always)]
pub fn wrap<T: Real>(a: T) -> T {
    let turns = (a * T::splat(1.0 / std::f64::consts::TAU) + T::splat(ROUNDER)) - T::splat(ROUNDER);
    a - turns * T::splat(std::f64::consts::TAU)
}

/// The running swing-up: the design's numbers, one lane per run, and each lane's mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwingUp<T = f64> {
    links: Lumped<T>,
    law: SwingLaw,
    gains: Gains,
    u_max: T,
    /// The clamp of each joint: `u_max`, or a run's smaller limit.
    limit: [T; 2],
    /// What the controller delivers (computed as joint torques, then converted).
    input: InputKind,
    k: [[T; 4]; 2],
    s: [[T; 4]; 4],
    rho: T,
    rho_exit: T,
    /// `E_top = p4 + p5`.
    e_top: T,
    /// `1 / (2 E_top)`.
    inv_span: T,
    /// 1 where the lane is caught, 0 where it swings.
    caught: T,
}

impl SwingUp<f64> {
    /// One run of `design`, swinging, delivering joint torques.
    pub fn new(design: &SwingUpDesign) -> Self {
        let d = design;
        let e_top = d.links.p4 + d.links.p5;
        SwingUp {
            links: d.links,
            law: d.law,
            gains: d.gains,
            u_max: d.u_max,
            limit: [d.u_max, d.u_max],
            input: InputKind::Joint,
            k: d.k,
            s: d.s,
            rho: d.rho,
            rho_exit: d.hysteresis * d.rho,
            e_top,
            inv_span: 1.0 / (2.0 * e_top),
            caught: 0.0,
        }
    }

    /// This controller delivering inputs of kind `input`, each joint's torque clamped also
    /// at the run's `u_max` where that is smaller.
    pub fn for_run(mut self, input: InputKind, u_max: Option<[f64; 2]>) -> Self {
        self.input = input;
        if let Some(m) = u_max {
            self.limit = [self.limit[0].min(m[0]), self.limit[1].min(m[1])];
        }
        self
    }

    /// Whether `other` can run in lanes beside this one: the same law, gains and input.
    pub fn shares_lanes_with(&self, other: &SwingUp) -> bool {
        self.law == other.law && self.gains == other.gains && self.input == other.input
    }

    /// The catch's gain, as a matrix.
    pub fn gain(&self) -> Matrix2x4<f64> {
        Matrix2x4::from_fn(|r, c| self.k[r][c])
    }

    /// Whether the run is in the catch.
    pub fn is_caught(&self) -> bool {
        self.caught == 1.0
    }
}

impl<T: Real> SwingUp<T> {
    /// 1 where lanes are caught, 0 where they swing.
    pub fn caught(&self) -> T {
        self.caught
    }

    /// Lane `i` from the run's controller `run(i)` (each at its start); the lanes share lane
    /// 0's law, gains and input.
    #[inline(always)]
    pub fn lanes<'a>(run: impl Fn(usize) -> &'a SwingUp) -> Self {
        let first = run(0);
        let lane = |f: &dyn Fn(&SwingUp) -> f64| T::from_fn(|i| f(run(i)));
        SwingUp {
            links: Lumped::from_fn(|i| &run(i).links),
            law: first.law,
            gains: first.gains,
            u_max: lane(&|d| d.u_max),
            limit: [lane(&|d| d.limit[0]), lane(&|d| d.limit[1])],
            input: first.input,
            k: std::array::from_fn(|r| std::array::from_fn(|c| lane(&|d| d.k[r][c]))),
            s: std::array::from_fn(|r| std::array::from_fn(|c| lane(&|d| d.s[r][c]))),
            rho: lane(&|d| d.rho),
            rho_exit: lane(&|d| d.rho_exit),
            e_top: lane(&|d| d.e_top),
            inv_span: lane(&|d| d.inv_span),
            caught: lane(&|d| d.caught),
        }
    }
}

impl<T: Trig> SwingUp<T> {
    /// The swinging law's joint torques at `x` (before the limit).
    #[inline(always)]
    fn swing(&self, x: &[T; 4]) -> [T; 2] {
        let p = &self.links;
        let g = self.gains;
        let zero = T::splat(0.0);
        let (w1, w2) = (x[1], x[3]);
        let (sc1, sc2) = T::sin_cos_pair(x[0], x[2]);
        let ((s1, c1), (s2, c2)) = (sc1, sc2);
        let c12 = c1 * c2 + s1 * s2;
        let (a01, a02) = accel(p, sc1, sc2, w1, w2, zero, zero);
        let off = mass_off(p, c12);
        let det = p.p1 * p.p2 - off * off;
        let (kin, pot) = energies(p, c1, c2, c12, w1, w2);
        let missing = (self.e_top - (kin + pot)) * self.inv_span;
        let rel = w2 - w1;
        match self.law {
            SwingLaw::Acrobot => {
                let q2 = wrap(x[2] - x[0]);
                let near_hanging = T::splat(1.0 - g.kick_energy);
                let set = T::select_lt(near_hanging, missing, T::splat(g.kick), zero);
                let v = -(T::splat(g.kp) * (q2 - set)) - T::splat(g.kd) * rel;
                // q2'' = (a0_2 - a0_1) + t2 (p1 + p2 + 2 off) / det for t = [0, t2].
                let gain = (p.p1 + p.p2 + T::splat(2.0) * off) / det;
                let pump = T::splat(g.ke) * self.u_max * missing * rel;
                [zero, (v - (a02 - a01)) / gain + pump]
            }
            SwingLaw::Pendubot => {
                let a1 = wrap(x[0]);
                let alpha = p.p2 / det;
                let num = T::splat(g.kd) * w1 + a01 + T::splat(g.kp) * a1;
                let den = -(T::splat(g.ke) * missing) / p.p1 + alpha;
                [-(num / den), zero]
            }
            SwingLaw::FullyActuated => {
                let q2 = wrap(x[2] - x[0]);
                let sign = T::select_lt(w1, zero, T::splat(-1.0), T::splat(1.0));
                let d1 = T::splat(g.ke) * missing * sign;
                let d2 = d1 - T::splat(g.kp) * q2 - T::splat(g.kd) * rel;
                // M (a''_wanted - a0): generalized torques, then joint torques.
                let (e1, e2) = (d1 - a01, d2 - a02);
                let m1 = p.p1 * e1 + off * e2;
                let m2 = off * e1 + p.p2 * e2;
                [m1 + m2, m2]
            }
        }
    }
}

impl<T: Trig> Controller<T> for SwingUp<T> {
    #[inline(always)]
    fn update<const N: usize, P: Plant<T, N>>(
        &mut self,
        plant: &P,
        _t: f64,
        x: &[T; N],
    ) -> ([T; 2], [T; 2]) {
        let xm = [x[0], x[1], x[2], x[3]];
        let xw = [wrap(xm[0]), xm[1], wrap(xm[2]), xm[3]];
        let mut c = T::splat(0.0);
        for i in 0..4 {
            for j in 0..4 {
                c = c + self.s[i][j] * xw[i] * xw[j];
            }
        }
        let (one, zero) = (T::splat(1.0), T::splat(0.0));
        let kept = T::select_lt(self.rho_exit, c, zero, self.caught);
        self.caught = T::select_lt(c, self.rho, one, kept);
        let row = |k: [T; 4]| -(k[0] * xw[0] + k[1] * xw[1] + k[2] * xw[2] + k[3] * xw[3]);
        let catch = [row(self.k[0]), row(self.k[1])];
        let swing = self.swing(&xm);
        let half = T::splat(0.5);
        let mut u = [zero; 2];
        for j in 0..2 {
            let pick = T::select_lt(half, self.caught, catch[j], swing[j]);
            u[j] = pick.clamp_sym(self.limit[j]);
        }
        match self.law {
            SwingLaw::Acrobot => u[0] = zero,
            SwingLaw::Pendubot => u[1] = zero,
            SwingLaw::FullyActuated => {}
        }
        // Joint torques to the plant, so that a clamped torque reaches it (and the log)
        // exactly as clamped; the delivered input in the run's kind.
        let (cmd, t) = plant.actuate(x, u, InputKind::Joint);
        match self.input {
            InputKind::Joint => (cmd, t),
            InputKind::Generalized => (cmd, [t[0] - t[1], t[1]]),
        }
    }

    #[inline(always)]
    fn park_lane(&mut self, i: usize) {
        // Caught with no gain: a lane at rest at upright gets exactly zero.
        self.caught.set_lane(i, 1.0);
        for r in 0..2 {
            for c in 0..4 {
                self.k[r][c].set_lane(i, 0.0);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::closed_loop::{ClosedLoop, Grid, RunLog};
    use crate::error::Error;
    use crate::plant::RigidPlant;

    const HANGING: [f64; 4] = [std::f64::consts::PI, 0.0, std::f64::consts::PI, 0.0];

    /// No estimate: every design here is given its level.
    fn given(_: &Model, _: &Matrix2x4<f64>, _: &Matrix4<f64>, _: f64, _: usize) -> Result<f64> {
        Err(Error::invalid(
            "rho",
            "None",
            "a level (these tests give one)",
        ))
    }

    fn dfki_robot(design: &str, set: &str, actuated: Actuation) -> Model {
        crate::presets::dfki_simplified(design, set)
            .unwrap()
            .with_actuation(actuated)
    }

    #[test]
    fn wrap_takes_angles_to_the_nearest_upright() {
        use std::f64::consts::{PI, TAU};
        for (a, w) in [
            (0.1, 0.1),
            (TAU + 0.1, 0.1),
            (-3.0 * TAU - 0.2, -0.2),
            (PI, PI),
        ] {
            assert!((wrap(a) - w).abs() < 1e-12, "{a}: {}", wrap(a));
        }
        let lanes = wrap(crate::lanes::Lanes::new([0.1, TAU + 0.1, -PI, 7.0]));
        for (i, a) in [0.1, TAU + 0.1, -PI, 7.0].into_iter().enumerate() {
            assert_eq!(lanes.0[i].to_bits(), wrap(a).to_bits());
        }
    }

    /// Runs of `designs[i]` from `x0s[i]` (one model) in the lanes of `T`, logged every step.
    #[inline(always)]
    fn lanes_runs<T: Trig>(
        model: &Model,
        designs: &[SwingUpDesign],
        x0s: &[[f64; 4]],
        steps: usize,
    ) -> Vec<RunLog> {
        let pick = |i: usize| i.min(x0s.len() - 1);
        let single = RigidPlant::new(model);
        let plant = RigidPlant::<T>::from_fn(|_| &single);
        let runs: Vec<SwingUp> = designs.iter().map(SwingUp::new).collect();
        let ctl = SwingUp::<T>::lanes(|i| &runs[pick(i)]);
        let grid = Grid {
            dt: 2e-3,
            n_steps: steps,
            control_every: 1,
            log_every: Some(1),
            angle_limit: f64::INFINITY,
        };
        let logs = x0s
            .iter()
            .map(|_| {
                Some(RunLog {
                    full: true,
                    ..RunLog::default()
                })
            })
            .collect();
        let x0: [T; 4] = std::array::from_fn(|j| T::from_fn(|i| x0s[pick(i)][j]));
        let zero = T::splat(0.0);
        let mut lp = ClosedLoop::new(plant, ctl, (), grid, x0, [zero; 4], [zero; 2], logs);
        while !lp.advance(100_000) {}
        lp.into_ended()
            .into_iter()
            .map(|e| e.unwrap().log.unwrap())
            .collect()
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn lanes_avx2(m: &Model, d: &[SwingUpDesign], x: &[[f64; 4]], n: usize) -> Vec<RunLog> {
        lanes_runs::<crate::lanes::Lanes<8>>(m, d, x, n)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx512dq,avx512vl")]
    unsafe fn lanes_avx512(
        m: &Model,
        d: &[SwingUpDesign],
        x: &[[f64; 4]],
        n: usize,
    ) -> Vec<RunLog> {
        lanes_runs::<crate::lanes::Lanes<8>>(m, d, x, n)
    }

    #[test]
    fn swing_up_lanes_equal_single_runs_bit_for_bit_on_every_instruction_set() {
        for actuated in [Actuation::Elbow, Actuation::Shoulder, Actuation::Both] {
            let m = dfki_robot("C.0", "3.0", actuated);
            // Two designs (limits and levels differ per lane).
            let designs: Vec<SwingUpDesign> = [(6.0, 2.5), (4.0, 0.5)]
                .iter()
                .map(|&(u, rho)| {
                    let o = Options {
                        rho: Some(rho),
                        ..Options::default()
                    };
                    SwingUpDesign::new(&m, u, &o, &given).unwrap()
                })
                .collect();
            let x0s = [
                HANGING,
                [0.05, 0.1, -0.02, 0.0],
                [3.0, 0.5, -2.9, 1.0],
                [-0.4, 2.0, 0.3, -1.5],
                [1.0, 0.0, 1.2, 0.0],
            ];
            let per_lane: Vec<SwingUpDesign> = (0..x0s.len()).map(|i| designs[i % 2]).collect();
            let steps = 1500;
            let single: Vec<RunLog> = (0..x0s.len())
                .map(|i| lanes_runs::<f64>(&m, &per_lane[i..=i], &x0s[i..=i], steps).remove(0))
                .collect();
            let bits = |l: &RunLog| {
                let b = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                (b(&l.x), b(&l.u), b(&l.torque))
            };
            type L4 = crate::lanes::Lanes<4>;
            let mut sse2 = lanes_runs::<L4>(&m, &per_lane[..4], &x0s[..4], steps);
            sse2.extend(lanes_runs::<L4>(&m, &per_lane[4..], &x0s[4..], steps));
            let mut groups: Vec<(&str, Vec<RunLog>)> = vec![("sse2", sse2)];
            #[cfg(target_arch = "x86_64")]
            {
                if std::arch::is_x86_feature_detected!("avx2") {
                    // SAFETY: the CPU has AVX2 (checked above).
                    groups.push(("avx2", unsafe { lanes_avx2(&m, &per_lane, &x0s, steps) }));
                }
                if std::arch::is_x86_feature_detected!("avx512f")
                    && std::arch::is_x86_feature_detected!("avx512dq")
                    && std::arch::is_x86_feature_detected!("avx512vl")
                {
                    // SAFETY: the CPU has every feature enabled (checked above).
                    groups.push(("avx512", unsafe {
                        lanes_avx512(&m, &per_lane, &x0s, steps)
                    }));
                }
            }
            for (isa, logs) in &groups {
                for (i, log) in logs.iter().enumerate() {
                    assert!(bits(log) == bits(&single[i]), "{actuated:?} {isa} run {i}");
                }
            }
            // Both modes are exercised: some lane ends caught, the hanging one swings.
            let (mut caught, mut swung) = (false, false);
            for (i, log) in single.iter().enumerate() {
                let n = log.t.len() - 1;
                let x = State::from_column_slice(&log.x[4 * n..4 * n + 4]);
                caught |= per_lane[i].cost_to_go(&x) < per_lane[i].rho;
                swung |= i == 0 && log.u.iter().any(|u| *u != 0.0);
            }
            assert!(caught && swung, "{actuated:?}");
            println!("{actuated:?}: {} instruction sets", groups.len());
        }
    }

    #[test]
    fn bad_design_arguments_are_named() {
        let m = dfki_robot("C.0", "3.0", Actuation::Elbow);
        let name = |u: f64, o: Options| match SwingUpDesign::new(&m, u, &o, &given) {
            Err(Error::InvalidParameter { name, .. }) => name,
            other => panic!("{other:?}"),
        };
        let rho = Some(1.0);
        let d = Options {
            rho,
            ..Options::default()
        };
        assert_eq!(name(0.0, d), "u_max");
        assert_eq!(name(f64::NAN, d), "u_max");
        let mut g = Gains::default_for(SwingLaw::Acrobot);
        g.kd = -1.0;
        assert_eq!(
            name(
                6.0,
                Options {
                    gains: Some(g),
                    ..d
                }
            ),
            "kd"
        );
        assert_eq!(
            name(
                6.0,
                Options {
                    hysteresis: 0.5,
                    ..d
                }
            ),
            "hysteresis"
        );
        assert_eq!(
            name(
                6.0,
                Options {
                    rho: Some(-1.0),
                    ..d
                }
            ),
            "rho"
        );
        let q = [1.0, 0.0, 1.0, 1.0];
        assert_eq!(name(6.0, Options { q, ..d }), "q[1]");
    }
}
