//! Batch runs: many closed-loop simulations that differ in any parameter, run in parallel and
//! summarised while they run.
//!
//! A [`Batch`] checks a [`BatchSpec`] ([`crate::batch_spec`]: what every run shares and
//! what varies over the batch shape) and runs any range of its runs; run `i` is the `i`-th
//! multi-index of the broadcast shape in C order.
//!
//! # Same numbers as one by one
//! Each run is the run [`crate::sim::simulate`] does with the same model, initial state and
//! [`crate::sim::SimConfig`], through the same closed loop ([`crate::closed_loop`]): one at
//! a time, or in lock-step groups of runs that share a grid and a plant kind, one run per
//! vector lane ([`crate::lockstep`]). A designed `K` is `lqr(A, B, diag(q), diag(r))` on
//! `linearize(links, x_ref)` (with the motors folded in when there are motors). So every
//! number is bit for bit what a one-by-one run gives, whatever the number of threads or the
//! instruction set: a run is independent of the others and rayon only decides which thread
//! runs it.
//!
//! # Summaries
//! Each run is summarised while it runs ([`crate::summary`]).
//!
//! Memory is what was asked for: the summaries are a few numbers per run, accumulated while
//! it runs; a decimated log (`log_every`) is kept only when asked.

use crate::batch_spec::{broadcast_shapes, shape_text, BatchSpec, Links, Lookup, Swept};
pub use crate::design::design_lqr;
use crate::error::{Error, Result};
use crate::lockstep::{run_group, Isa, Keep, LaneRun, RunEnd};
use crate::model::{Model, State};
use crate::motor::Motor;
use crate::plant::PlantKind;
use crate::pool::thread_pool;
use crate::record::log_samples;
use crate::sim::{prepare, time_grid, Prepared, Setup};
use crate::summary::{Log, Outcome};
use nalgebra::Matrix2x4;
use rayon::prelude::*;
use std::collections::HashMap;
use std::fmt;
use std::hash::{BuildHasherDefault, Hasher};
use std::ops::Range;
use std::sync::atomic::AtomicBool;

/// Runs set up at a time by [`Batch::run_range`]: few enough that their plans (a few kB each)
/// stay within a few hundred MB; blocks of 4,096 cost the lock-step batch 3-8% per run-step
/// (measured), so a block is as large as a Python chunk can be.
const PLAN_BLOCK: usize = 65536;

/// A run that could not be set up, with where it is in the batch.
#[derive(Debug, Clone, PartialEq)]
pub struct RunError {
    /// Flat run index (C order).
    pub run: usize,
    /// Multi-index in the batch shape.
    pub index: Vec<usize>,
    pub error: Error,
}

impl fmt::Display for RunError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.index.len() < 2 {
            return write!(f, "run {}: {}", self.run, self.error);
        }
        write!(
            f,
            "run {} (batch index {}): {}",
            self.run,
            shape_text(&self.index),
            self.error
        )
    }
}

impl std::error::Error for RunError {}

/// A validated batch, ready to run any range of its runs.
#[derive(Debug, Clone)]
pub struct Batch {
    spec: BatchSpec,
    isa: Option<Isa>,
    shape: Vec<usize>,
    len: usize,
    n_steps: usize,
    lookups: Lookups,
}

#[derive(Debug, Clone)]
struct Lookups {
    links: Vec<Lookup>,
    x0: Lookup,
    k: Option<Lookup>,
    q: Lookup,
    r: Lookup,
    control_dt: Option<Lookup>,
    n: Option<Lookup>,
    v_max: Option<Lookup>,
}

/// What one thread runs at a time: consecutive runs of a block (their plans' positions) in
/// lock-step on an instruction set, or one run on its own (`None`).
struct Work(Option<Isa>, Range<usize>);

/// A block's plans, every one checked to be `Ok` before any runs.
type Plans = [std::result::Result<Plan, RunError>];

/// The plan of a checked block.
fn checked(p: &std::result::Result<Plan, RunError>) -> &Plan {
    match p {
        Ok(p) => p,
        Err(_) => unreachable!("a block with a bad run returns its error before running"),
    }
}

/// What a designed gain depends on: offsets into links, n, q, r.
type DesignKey = [usize; 7];

/// The distinct designs of a batch, by key.
type Designs<V> = HashMap<DesignKey, V, BuildHasherDefault<OffsetHasher>>;

/// Multiplicative hashing (Knuth, TAOCP vol. 3, 6.4: the word times 2^64 / φ, rotated in),
/// one multiply per word. The keys are offsets into the caller's own arrays, so there is no
/// adversary for the standard library's SipHash to defend against, and each run's key is
/// hashed twice while the batch is set up.
#[derive(Debug, Default, Clone, Copy)]
struct OffsetHasher(u64);

impl Hasher for OffsetHasher {
    fn write(&mut self, bytes: &[u8]) {
        for chunk in bytes.chunks(8) {
            let mut word = [0u8; 8];
            word[..chunk.len()].copy_from_slice(chunk);
            self.write_u64(u64::from_le_bytes(word));
        }
    }
    fn write_u64(&mut self, n: u64) {
        self.0 = (self.0.rotate_left(26) ^ n).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    }
    fn write_usize(&mut self, n: usize) {
        self.write_u64(n as u64);
    }
    fn finish(&self) -> u64 {
        self.0
    }
}

/// One run, checked and ready to go.
struct Plan {
    run: Prepared,
    q: [f64; 4],
    r: [f64; 2],
}

impl Plan {
    /// Whether `other` can share this plan's lanes: the same grid, plant kind and controller
    /// structure.
    fn shares_lanes_with(&self, other: &Plan) -> bool {
        let (a, b) = (&self.run, &other.run);
        let passive = |s: &Setup| match s {
            Setup::Rigid(p, _) => p.passive,
            Setup::Motors(p, _) => p.passive,
        };
        a.grid == b.grid
            && a.plant_kind() == b.plant_kind()
            && passive(&a.setup) == passive(&b.setup)
            && a.controller.shares_lanes_with(&b.controller)
    }
}

impl Batch {
    /// Checks the spec (broadcasting, value ranges that do not depend on the run) and fixes
    /// the batch shape.
    pub fn new(spec: BatchSpec) -> Result<Batch> {
        let base = &spec.base;
        if !(spec.settle_tol.is_finite() && spec.settle_tol > 0.0) {
            return Err(Error::invalid(
                "settle_tol",
                spec.settle_tol,
                "a finite number > 0",
            ));
        }
        if spec.log_every == Some(0) {
            return Err(Error::invalid("log_every", 0, "an integer >= 1"));
        }
        crate::sim::check_i0(base)?;
        if let Some(law) = &base.controller {
            // A function is called under its caller's lock, one run at a time: the batch's
            // threads would wait on it, and an executor's processes could not reach it.
            if law.has_function() {
                return Err(Error::invalid(
                    "controller",
                    "a function (a Python callable)",
                    "a dip controller (Lqr, Schedule or a sum of them): a callable runs one \
                     run at a time under the GIL, so simulate_batch refuses it; call \
                     dip.simulate per run",
                ));
            }
            if spec.k.is_some() {
                return Err(Error::invalid(
                    "K",
                    "given",
                    "None when controller is given (the controller holds its own)",
                ));
            }
        }
        if base.motors.is_none() {
            for (name, given) in [("n", spec.n.is_some()), ("v_max", spec.v_max.is_some())] {
                if given {
                    return Err(Error::invalid(
                        name,
                        "given",
                        "None without motors (it sets the motors' gear ratio n / supply limit v_max)",
                    ));
                }
            }
        }
        for s in [&spec.n, &spec.v_max, &spec.control_dt]
            .into_iter()
            .flatten()
        {
            positive_values(s)?;
        }
        if let Links::UniformRods { m1, m2, l1, l2 } = &spec.links {
            for s in [m1, m2, l1, l2] {
                positive_values(s)?;
            }
        }
        for (i, q) in spec.q.values.iter().enumerate() {
            if !q.iter().all(|v| v.is_finite() && *v >= 0.0) {
                return Err(Error::invalid(
                    &element_name(&spec.q, i),
                    format!("{q:?}"),
                    "finite weights >= 0",
                ));
            }
        }
        for (i, r) in spec.r.values.iter().enumerate() {
            if !r.iter().all(|v| v.is_finite() && *v > 0.0) {
                return Err(Error::invalid(
                    &element_name(&spec.r, i),
                    format!("{r:?}"),
                    "finite weights > 0",
                ));
            }
        }

        let mut shapes: Vec<(&str, &[usize])> = Vec::new();
        match &spec.links {
            Links::Models(m) => shapes.push((&m.name, &m.shape)),
            Links::UniformRods { m1, m2, l1, l2 } => {
                for s in [m1, m2, l1, l2] {
                    shapes.push((&s.name, &s.shape));
                }
            }
        }
        shapes.push((&spec.x0.name, &spec.x0.shape));
        if let Some(k) = &spec.k {
            shapes.push((&k.name, &k.shape));
        }
        shapes.push((&spec.q.name, &spec.q.shape));
        shapes.push((&spec.r.name, &spec.r.shape));
        for s in [&spec.control_dt, &spec.n, &spec.v_max]
            .into_iter()
            .flatten()
        {
            shapes.push((&s.name, &s.shape));
        }
        let shape = broadcast_shapes(&shapes)?;
        let len = shape.iter().product();

        let at = |s: &[usize]| Lookup::new(s, &shape);
        let lookups = Lookups {
            links: match &spec.links {
                Links::Models(m) => vec![at(&m.shape)],
                Links::UniformRods { m1, m2, l1, l2 } => {
                    [m1, m2, l1, l2].iter().map(|s| at(&s.shape)).collect()
                }
            },
            x0: at(&spec.x0.shape),
            k: spec.k.as_ref().map(|k| at(&k.shape)),
            q: at(&spec.q.shape),
            r: at(&spec.r.shape),
            control_dt: spec.control_dt.as_ref().map(|s| at(&s.shape)),
            n: spec.n.as_ref().map(|s| at(&s.shape)),
            v_max: spec.v_max.as_ref().map(|s| at(&s.shape)),
        };
        // The time grid is checked here for every run, so that a batch, even an empty one,
        // refuses exactly what its runs one by one would.
        let (n_steps, _) = time_grid(base.t_end, base.dt, base.control_dt)?;
        if let Some(l) = spec.log_every {
            log_samples(n_steps, l)?;
        }
        if let Some(c) = &spec.control_dt {
            for (i, &v) in c.values.iter().enumerate() {
                // dt and t_end passed above: only the element can be wrong here.
                time_grid(base.t_end, base.dt, Some(v))
                    .map_err(|e| e.renamed("control_dt", || element_name(c, i)))?;
            }
        }
        let isa = spec.simd.resolve()?;
        Ok(Batch {
            spec,
            isa,
            shape,
            len,
            n_steps,
            lookups,
        })
    }

    /// The broadcast batch shape.
    pub fn shape(&self) -> &[usize] {
        &self.shape
    }

    /// Number of runs.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether the batch has no run (a zero-length axis).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Plant steps of a run that completes.
    pub fn n_steps(&self) -> usize {
        self.n_steps
    }

    /// The most samples a run logs with `log_every` (0 without a log).
    pub fn samples(&self) -> usize {
        match self.spec.log_every {
            None => 0,
            Some(l) => self.n_steps.div_ceil(l) + 1,
        }
    }

    /// The spec it was built from.
    pub fn spec(&self) -> &BatchSpec {
        &self.spec
    }

    /// The multi-index of run `run` in the batch shape.
    pub fn index_of(&self, run: usize) -> Vec<usize> {
        let mut index = Vec::new();
        self.write_index(run, &mut index);
        index
    }

    /// [`Batch::index_of`] into `index`: planning reuses one buffer per thread rather than
    /// allocating an index per run.
    fn write_index(&self, run: usize, index: &mut Vec<usize>) {
        index.clear();
        index.resize(self.shape.len(), 0);
        let mut rest = run;
        for d in (0..self.shape.len()).rev() {
            index[d] = rest % self.shape[d];
            rest /= self.shape[d];
        }
    }

    fn model_at(&self, index: &[usize]) -> Result<Model> {
        let l = &self.lookups.links;
        match &self.spec.links {
            Links::Models(m) => Ok(m.values[l[0].offset(index)]),
            Links::UniformRods { m1, m2, l1, l2 } => Model::uniform_rods(
                m1.values[l[0].offset(index)],
                m2.values[l[1].offset(index)],
                l1.values[l[2].offset(index)],
                l2.values[l[3].offset(index)],
            ),
        }
    }

    fn motors_at(&self, index: &[usize]) -> Result<Option<[Motor; 2]>> {
        let Some(mut motors) = self.spec.base.motors else {
            return Ok(None);
        };
        if let (Some(g), Some(l)) = (&self.spec.n, &self.lookups.n) {
            let n = g.values[l.offset(index)];
            motors = [motors[0].with_gear(n)?, motors[1].with_gear(n)?];
        }
        if let (Some(v), Some(l)) = (&self.spec.v_max, &self.lookups.v_max) {
            let v = v.values[l.offset(index)];
            motors = [motors[0].with_supply(v)?, motors[1].with_supply(v)?];
        }
        Ok(Some(motors))
    }

    fn design_key(&self, index: &[usize]) -> DesignKey {
        let mut key = [usize::MAX; 7];
        for (slot, l) in key.iter_mut().zip(&self.lookups.links) {
            *slot = l.offset(index);
        }
        key[4] = self.lookups.n.as_ref().map_or(0, |l| l.offset(index));
        key[5] = self.lookups.q.offset(index);
        key[6] = self.lookups.r.offset(index);
        key
    }

    fn run_error(&self, run: usize, error: Error) -> RunError {
        let index = self.index_of(run);
        // The motors' gear ratio `n` is the caller's swept `n` here: named by its element.
        let error = match (&self.spec.n, &self.lookups.n) {
            (Some(g), Some(l)) => error.renamed("n", || element_name(g, l.offset(&index))),
            _ => error,
        };
        RunError { run, index, error }
    }

    /// The LQR gain of each distinct design among `runs`, designed in parallel; a failure
    /// is reported for the first run that needs it.
    fn designs(
        &self,
        runs: &Range<usize>,
    ) -> std::result::Result<Designs<Matrix2x4<f64>>, RunError> {
        let mut first: Designs<usize> = Designs::default();
        let mut order: Vec<(DesignKey, usize)> = Vec::new();
        let mut index = Vec::new();
        for run in runs.clone() {
            self.write_index(run, &mut index);
            let key = self.design_key(&index);
            if let std::collections::hash_map::Entry::Vacant(e) = first.entry(key) {
                e.insert(run);
                order.push((key, run));
            }
        }
        let gains: Vec<std::result::Result<Matrix2x4<f64>, RunError>> = order
            .par_iter()
            .map(|&(_, run)| {
                let index = self.index_of(run);
                let model = self.model_at(&index);
                let motors = self.motors_at(&index);
                let (q, r) = (
                    self.spec.q.values[self.lookups.q.offset(&index)],
                    self.spec.r.values[self.lookups.r.offset(&index)],
                );
                model
                    .and_then(|m| {
                        design_lqr(
                            &m,
                            motors?.as_ref(),
                            &self.spec.base.x_ref,
                            self.spec.base.input,
                            q,
                            r,
                        )
                    })
                    .map_err(|e| self.run_error(run, e))
            })
            .collect();
        let mut out = Designs::with_capacity_and_hasher(order.len(), Default::default());
        for ((key, _), k) in order.into_iter().zip(gains) {
            out.insert(key, k?);
        }
        Ok(out)
    }

    /// Run `run`'s plan (`index`: a buffer for its index).
    fn plan(
        &self,
        run: usize,
        index: &mut Vec<usize>,
        designs: &Designs<Matrix2x4<f64>>,
    ) -> std::result::Result<Plan, RunError> {
        self.write_index(run, index);
        let index: &[usize] = index;
        let lk = &self.lookups;
        let setup = || -> Result<Plan> {
            let model = self.model_at(index)?;
            let x0 = self.spec.x0.values[lk.x0.offset(index)];
            let mut cfg = self.spec.base.clone();
            cfg.motors = self.motors_at(index)?;
            if let (Some(c), Some(l)) = (&self.spec.control_dt, &lk.control_dt) {
                cfg.control_dt = Some(c.values[l.offset(index)]);
            }
            // A controller holds its own gain (or none).
            if cfg.controller.is_none() {
                cfg.k = Some(match (&self.spec.k, &lk.k) {
                    (Some(k), Some(l)) => k.values[l.offset(index)],
                    _ => designs[&self.design_key(index)],
                });
            }
            // usize::MAX: the simulator keeps only its first and last samples.
            cfg.log_every = self.spec.log_every.unwrap_or(usize::MAX);
            Ok(Plan {
                run: prepare(&model, &x0, &cfg)?,
                q: self.spec.q.values[lk.q.offset(index)],
                r: self.spec.r.values[lk.r.offset(index)],
            })
        };
        setup().map_err(|e| self.run_error(run, e))
    }

    /// Runs `runs` (a range of flat run indices) on `threads` threads (`None`: one per core),
    /// in a pool kept for the next call (see [`thread_pool`]). Runs are set up and validated a
    /// block of 65,536 at a time, each block before any of its runs starts; a bad run is reported
    /// (the first one, in run order) and no outcome is returned. Setting `stop` abandons the
    /// runs still going: their entries are `None`; the others are complete.
    pub fn run_range(
        &self,
        runs: Range<usize>,
        threads: Option<usize>,
        stop: &AtomicBool,
    ) -> std::result::Result<Vec<Option<Outcome>>, RunError> {
        if runs.end > self.len || runs.start > runs.end {
            let e = Error::invalid(
                "runs",
                format!("{}..{}", runs.start, runs.end),
                &format!("a range within 0..{}", self.len),
            );
            return Err(RunError {
                run: runs.start,
                index: Vec::new(),
                error: e,
            });
        }
        let work = || {
            let designs = if self.spec.k.is_none() && self.spec.base.controller.is_none() {
                self.designs(&runs)?
            } else {
                Designs::default()
            };
            // Set up and run in blocks: a run's plan (its simulator, a few kB) lives only
            // while its block runs, so memory in flight is bounded by the block, not by the
            // range (1e7 one-step runs needed 34 GiB of plans at once).
            let mut outcomes = Vec::with_capacity(runs.len());
            for start in runs.clone().step_by(PLAN_BLOCK) {
                let block = start..(start + PLAN_BLOCK).min(runs.end);
                // The plans stay where the parallel collect wrote them: groups are ranges of
                // them, not copies.
                let mut plans: Vec<std::result::Result<Plan, RunError>> = block
                    .into_par_iter()
                    .map_init(Vec::new, |index, run| self.plan(run, index, &designs))
                    .collect();
                // The first bad run in run order is the error returned.
                if let Some(bad) = plans.iter().position(|p| p.is_err()) {
                    plans.swap_remove(bad)?;
                }
                let work = self.work_items(&plans);
                let done: Vec<Vec<Option<Outcome>>> = work
                    .into_par_iter()
                    .with_max_len(1)
                    .map(|Work(isa, range)| self.execute(isa, &plans[range], stop))
                    .collect();
                outcomes.extend(done.into_iter().flatten());
            }
            Ok(outcomes)
        };
        // Our own pool even for "all cores" (not rayon's global one): it is rebuilt in a
        // forked child, the global pool would hang there.
        let n =
            threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
        let pool = thread_pool(n).map_err(|e| RunError {
            run: runs.start,
            index: Vec::new(),
            error: e,
        })?;
        pool.install(work)
    }

    /// Runs everything (see [`Batch::run_range`]).
    pub fn run(&self, threads: Option<usize>) -> std::result::Result<Vec<Outcome>, RunError> {
        let stop = AtomicBool::new(false);
        Ok(self
            .run_range(0..self.len, threads, &stop)?
            .into_iter()
            .map(|o| o.expect("nothing stops a run without the stop flag"))
            .collect())
    }

    /// The plans cut into what one thread runs at a time: lock-step groups of consecutive
    /// runs that can share lanes, in run order (one run each without lanes).
    fn work_items(&self, plans: &Plans) -> Vec<Work> {
        let Some(isa) = self.isa else {
            return (0..plans.len()).map(|i| Work(None, i..i + 1)).collect();
        };
        let mut work: Vec<Work> =
            Vec::with_capacity(plans.len().div_ceil(isa.lanes(PlantKind::Rigid)));
        for (i, p) in plans.iter().enumerate() {
            match work.last_mut() {
                Some(Work(_, g))
                    if g.len() < isa.lanes(checked(&plans[g.start]).run.plant_kind())
                        && checked(&plans[g.start]).shares_lanes_with(checked(p)) =>
                {
                    g.end = i + 1
                }
                _ => work.push(Work(Some(isa), i..i + 1)),
            }
        }
        work
    }

    /// Runs `plans` (one group) and summarises them; `None` for a run still going when `stop`
    /// was set.
    fn execute(&self, isa: Option<Isa>, plans: &Plans, stop: &AtomicBool) -> Vec<Option<Outcome>> {
        let runs: Vec<LaneRun> = plans
            .iter()
            .map(checked)
            .map(|p| LaneRun {
                prepared: &p.run,
                q: p.q,
                r: p.r,
            })
            .collect();
        let keep = Keep {
            settle_tol: self.spec.settle_tol,
            log: self.spec.log_every.map(|_| self.samples()),
        };
        run_group(isa, &runs, keep, stop)
            .into_iter()
            .zip(plans.iter().map(checked))
            .map(|(end, p)| end.map(|e| outcome(e, p)))
            .collect()
    }
}

/// A batch run's outcome from its ending.
fn outcome(e: RunEnd, p: &Plan) -> Outcome {
    let s = e.summary;
    let (peak_voltage, peak_current) = s.motor_peaks();
    Outcome {
        status: e.status,
        steps: e.steps,
        x_final: State::from(e.x_final),
        settle_time: s.settle_time(&e.status, p.run.grid.dt),
        peak_angle: s.peak_angle,
        peak_torque: s.peak_torque,
        peak_voltage,
        peak_current,
        cost: s.cost_sum * p.run.grid.dt,
        k: p.run.controller.gain(),
        log: e.log.map(|l| Log {
            t: l.t,
            x: l.x,
            u: l.u,
        }),
    }
}

/// Every value of a swept scalar argument finite and `> 0`, or an error naming the element.
fn positive_values(s: &Swept<f64>) -> Result<()> {
    match s.values.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
        None => Ok(()),
        Some(i) => Err(Error::invalid(
            &element_name(s, i),
            s.values[i],
            "a finite number > 0",
        )),
    }
}

/// `name[i, j]` for flat element `i` of a swept argument (`name` for a scalar).
fn element_name<T>(s: &Swept<T>, i: usize) -> String {
    if s.shape.is_empty() {
        return s.name.clone();
    }
    let mut index = vec![0; s.shape.len()];
    let mut rest = i;
    for d in (0..s.shape.len()).rev() {
        index[d] = rest % s.shape[d];
        rest /= s.shape[d];
    }
    let parts: Vec<String> = index.iter().map(|i| i.to_string()).collect();
    format!("{}[{}]", s.name, parts.join(", "))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::batch_spec::{Simd, DEFAULT_Q, DEFAULT_R};
    use crate::model::{InputKind, Vec2};
    use crate::pid::Pid;
    use crate::sim::SimConfig;
    use crate::sim::{simulate, Status};
    use std::collections::HashSet;

    fn lqr_k(model: &Model) -> Matrix2x4<f64> {
        design_lqr(model, None, &State::zeros(), None, DEFAULT_Q, DEFAULT_R).unwrap()
    }

    /// The summaries of a run computed from its full log (`log_every = 1`), as a user would.
    fn from_log(
        model: &Model,
        x0: &State,
        cfg: &SimConfig,
        q: [f64; 4],
        r: [f64; 2],
        tol: f64,
    ) -> Outcome {
        let mut cfg = cfg.clone();
        cfg.log_every = 1;
        let tr = simulate(model, x0, &cfg).unwrap();
        let n = tr.len();
        let u_ref = cfg.u_ref.unwrap_or_else(|| {
            let input = model.actuated().input(cfg.input).unwrap();
            model.gravity_input(cfg.x_ref[0], cfg.x_ref[2], input)
        });
        let mut out = Outcome {
            status: tr.status,
            steps: tr.steps,
            x_final: tr.x_final,
            settle_time: f64::NAN,
            peak_angle: [0.0; 2],
            peak_torque: [0.0; 2],
            peak_voltage: [f64::NAN; 2],
            peak_current: [f64::NAN; 2],
            cost: 0.0,
            k: cfg.k,
            log: None,
        };
        let mut last_out = None;
        let mut inside = false;
        for i in 0..n {
            let x = &tr.x[4 * i..4 * i + 4];
            let u = &tr.u[2 * i..2 * i + 2];
            for j in 0..2 {
                out.peak_angle[j] = out.peak_angle[j].max(x[2 * j].abs());
                out.peak_torque[j] = out.peak_torque[j].max(tr.torque[2 * i + j].abs());
                if !tr.voltage.is_empty() {
                    out.peak_voltage[j] = out.peak_voltage[j].max(tr.voltage[2 * i + j].abs());
                    out.peak_current[j] = out.peak_current[j].max(tr.current[2 * i + j].abs());
                }
            }
            let e: Vec<f64> = (0..4).map(|k| x[k] - cfg.x_ref[k]).collect();
            let n2 = e[0] * e[0] + e[1] * e[1] + e[2] * e[2] + e[3] * e[3];
            inside = n2 < tol * tol;
            if !inside {
                last_out = Some(i);
            }
            if i < tr.steps {
                let v = [u[0] - u_ref[0], u[1] - u_ref[1]];
                out.cost += q[0] * e[0] * e[0]
                    + q[1] * e[1] * e[1]
                    + q[2] * e[2] * e[2]
                    + q[3] * e[3] * e[3]
                    + r[0] * v[0] * v[0]
                    + r[1] * v[1] * v[1];
            }
        }
        out.cost *= cfg.dt;
        if tr.status == Status::Completed && inside {
            out.settle_time = last_out.map_or(0, |k| k + 1) as f64 * cfg.dt;
        }
        out
    }

    fn same(a: &Outcome, b: &Outcome) {
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(a.status, b.status);
        assert_eq!(a.steps, b.steps);
        assert_eq!(bits(a.x_final.as_slice()), bits(b.x_final.as_slice()));
        assert_eq!(a.settle_time.to_bits(), b.settle_time.to_bits(), "settle");
        assert_eq!(bits(&a.peak_angle), bits(&b.peak_angle));
        assert_eq!(bits(&a.peak_torque), bits(&b.peak_torque));
        assert_eq!(bits(&a.peak_voltage), bits(&b.peak_voltage));
        assert_eq!(bits(&a.peak_current), bits(&b.peak_current));
        assert_eq!(
            a.cost.to_bits(),
            b.cost.to_bits(),
            "cost {} {}",
            a.cost,
            b.cost
        );
        assert_eq!(
            a.k.map(|k| bits(k.as_slice())),
            b.k.map(|k| bits(k.as_slice()))
        );
    }

    #[test]
    fn each_run_equals_simulate_and_its_log_bit_for_bit() {
        let model = Model::uniform_rods(0.5, 0.5, 1.0, 1.0).unwrap();
        let mut base = SimConfig::new(4.0, 1e-3);
        base.angle_limit = Some(1.2);
        base.u_max = Some(Vec2::new(3.0, 3.0));
        base.control_dt = Some(5e-3);
        let x0s = [
            State::new(0.1, 0.0, -0.1, 0.0),
            State::new(0.3, 0.5, 0.2, 0.0),
            State::new(0.6, 0.0, 0.6, 0.0), // falls
        ];
        let mut spec = BatchSpec::new(model, State::zeros(), base.clone());
        spec.x0 = Swept::new("x0", vec![3], x0s.to_vec()).unwrap();
        spec.log_every = Some(7);
        let batch = Batch::new(spec).unwrap();
        let out = batch.run(Some(2)).unwrap();
        let k = lqr_k(&model);
        let mut cfg = base.clone();
        cfg.k = Some(k);
        for (o, x0) in out.iter().zip(&x0s) {
            same(o, &from_log(&model, x0, &cfg, DEFAULT_Q, DEFAULT_R, 1e-3));
            cfg.log_every = 7;
            let tr = simulate(&model, x0, &cfg).unwrap();
            let log = o.log.as_ref().unwrap();
            assert_eq!(log.t, tr.t);
            assert_eq!(log.x, tr.x);
            assert_eq!(log.u, tr.u);
        }
        assert_eq!(out[0].status, Status::Completed);
        assert!(out[0].settle_time > 1.0 && out[0].settle_time < 4.0);
        assert!(matches!(out[2].status, Status::AngleLimit { .. }));
        assert!(out[2].settle_time.is_nan());
    }

    #[test]
    fn motors_pid_and_gear_ratio_sweep_equal_simulate() {
        let model = Model::uniform_rods(0.5, 0.5, 1.0, 1.0).unwrap();
        let motor = Motor::maxon_re25_gp32a();
        let mut base = SimConfig::new(0.5, 1e-4);
        base.control_dt = Some(1e-3);
        base.input = Some(InputKind::Joint);
        base.motors = Some([motor; 2]);
        base.pid = Some([Pid::new(1.0, 0.5, 0.0, 0.0).unwrap(); 2]);
        let mut spec = BatchSpec::new(model, State::new(0.1, 0.0, 0.0, 0.0), base.clone());
        spec.n = Some(Swept::new("n", vec![2], vec![40.0, 86.0]).unwrap());
        spec.v_max = Some(Swept::new("v_max", vec![2, 1], vec![6.0, 12.0]).unwrap());
        let batch = Batch::new(spec).unwrap();
        assert_eq!(batch.shape(), &[2, 2]);
        let out = batch.run(Some(1)).unwrap();
        for (i, o) in out.iter().enumerate() {
            let (v, n) = ([6.0, 12.0][i / 2], [40.0, 86.0][i % 2]);
            let m = motor.with_gear(n).unwrap().with_supply(v).unwrap();
            let mut cfg = base.clone();
            cfg.motors = Some([m; 2]);
            cfg.k = Some(
                design_lqr(
                    &model,
                    Some(&[m; 2]),
                    &State::zeros(),
                    Some(InputKind::Joint),
                    DEFAULT_Q,
                    DEFAULT_R,
                )
                .unwrap(),
            );
            same(
                o,
                &from_log(
                    &model,
                    &State::new(0.1, 0.0, 0.0, 0.0),
                    &cfg,
                    DEFAULT_Q,
                    DEFAULT_R,
                    1e-3,
                ),
            );
            assert!(o.peak_voltage[0] > 0.0 && o.peak_current[0] > 0.0);
        }
    }

    #[test]
    fn lock_step_groups_equal_simulate_on_every_instruction_set() {
        lock_step_case(None);
    }

    #[test]
    fn lock_step_groups_with_pid_equal_simulate_on_every_instruction_set() {
        // An output limit and the default anti-windup: both back-calculation paths.
        let mut pid = Pid::new(3.0, 2.0, 0.4, 0.02).unwrap();
        pid.out_max = 1.5;
        lock_step_case(Some([pid, Pid::new(1.0, 4.0, 0.0, 0.0).unwrap()]));
    }

    /// Runs that complete, settle, fall past the angle limit at different times, saturate,
    /// and one whose gain makes the state overflow (non-finite), over several models, in
    /// joint input, with a controller slower than the plant and a log: the same bits from
    /// every path.
    fn lock_step_case(pid: Option<[Pid; 2]>) {
        let mut base = SimConfig::new(1.5, 1e-3);
        base.pid = pid;
        base.angle_limit = Some(1.0);
        base.u_max = Some(Vec2::new(2.0, f64::INFINITY));
        base.control_dt = Some(2e-3);
        base.input = Some(InputKind::Joint);
        base.x_ref = State::new(0.05, 0.0, -0.02, 0.0);
        let a: Vec<State> = (0..11)
            .map(|i| State::new(-0.9 + 0.17 * i as f64, 0.1, 0.4 - 0.05 * i as f64, -0.2))
            .collect();
        let model = Model::uniform_rods(0.5, 0.4, 1.0, 0.8).unwrap();
        let k = design_lqr(
            &model,
            None,
            &base.x_ref,
            Some(InputKind::Joint),
            DEFAULT_Q,
            DEFAULT_R,
        )
        .unwrap();
        let mut spec = BatchSpec::new(model, State::zeros(), base.clone());
        spec.x0 = Swept::new("x0", vec![11, 1], a.clone()).unwrap();
        spec.links = Links::UniformRods {
            m1: Swept::new("m1", vec![2], vec![0.5, 0.7]).unwrap(),
            m2: Swept::scalar("m2", 0.4),
            l1: Swept::scalar("l1", 1.0),
            l2: Swept::scalar("l2", 0.8),
        };
        spec.k = Some(Swept::new("K", vec![2], vec![k, k * 1e150]).unwrap());
        spec.log_every = Some(13);
        let mut isas = vec![Simd::Off];
        isas.extend(
            [Isa::Sse2, Isa::Avx2, Isa::Avx512]
                .into_iter()
                .filter(|i| i.is_available())
                .map(Simd::Isa),
        );
        let mut statuses = std::collections::HashSet::new();
        for simd in isas {
            spec.simd = simd;
            let batch = Batch::new(spec.clone()).unwrap();
            let out = batch.run(Some(2)).unwrap();
            assert_eq!(out.len(), 22);
            for (i, o) in out.iter().enumerate() {
                let (x0, m1, gain) = (a[i / 2], [0.5, 0.7][i % 2], [k, k * 1e150][i % 2]);
                let model = Model::uniform_rods(m1, 0.4, 1.0, 0.8).unwrap();
                let mut cfg = base.clone();
                cfg.k = Some(gain);
                same(o, &from_log(&model, &x0, &cfg, DEFAULT_Q, DEFAULT_R, 1e-3));
                cfg.log_every = 13;
                let tr = simulate(&model, &x0, &cfg).unwrap();
                let log = o.log.as_ref().unwrap();
                // Bits, not values: a NaN input (inf - inf in K e before an overflow) is
                // equal to itself here.
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(
                    (bits(&log.t), bits(&log.x), bits(&log.u)),
                    (bits(&tr.t), bits(&tr.x), bits(&tr.u)),
                    "{simd:?} run {i}"
                );
                statuses.insert(o.status_code());
            }
        }
        // Every way a lane can end was exercised.
        assert_eq!(statuses, [0, 1, 2].into_iter().collect());
    }

    #[test]
    fn motor_lanes_equal_simulate_on_every_instruction_set() {
        motor_lane_case(None);
    }

    #[test]
    fn motor_lanes_with_pid_equal_simulate_on_every_instruction_set() {
        motor_lane_case(Some(
            [Pid::with_anti_windup(1.5, 2.0, 0.05, 0.01, true, None).unwrap(); 2],
        ));
    }

    /// Runs with motors in lanes against the same runs one by one: completed (settled and
    /// not), fallen, non-finite; a supply low enough to saturate; PID; logs.
    fn motor_lane_case(pid: Option<[Pid; 2]>) {
        let motor = Motor::maxon_re25_gp32a();
        let mut base = SimConfig::new(0.3, 2e-5);
        base.pid = pid;
        base.angle_limit = Some(0.8);
        base.control_dt = Some(2e-4);
        base.input = Some(InputKind::Joint);
        base.motors = Some([motor; 2]);
        base.x_ref = State::new(0.02, 0.0, -0.01, 0.0);
        // The last two fall (fast, near the limit) and overflow (a rate whose square does).
        let a: Vec<State> = (0..4)
            .map(|i| State::new(-0.5 + 0.23 * i as f64, 0.1, 0.3 - 0.1 * i as f64, -0.2))
            .chain([
                base.x_ref,
                State::new(0.75, 6.0, 0.0, 0.0),
                State::new(0.1, 1e200, 0.0, 0.0),
            ])
            .collect();
        let model = Model::uniform_rods(0.5, 0.4, 1.0, 0.8).unwrap();
        let k = design_lqr(
            &model,
            Some(&[motor; 2]),
            &base.x_ref,
            Some(InputKind::Joint),
            DEFAULT_Q,
            DEFAULT_R,
        )
        .unwrap();
        let mut spec = BatchSpec::new(model, State::zeros(), base.clone());
        spec.x0 = Swept::new("x0", vec![7, 1, 1], a.clone()).unwrap();
        spec.k = Some(Swept::new("K", vec![1, 2, 1], vec![k, k * 1e150]).unwrap());
        spec.v_max = Some(Swept::new("v_max", vec![2], vec![24.0, 1.5]).unwrap());
        spec.log_every = Some(997);
        spec.settle_tol = 0.2;
        let mut isas = vec![Simd::Off];
        isas.extend(
            [Isa::Sse2, Isa::Avx2, Isa::Avx512]
                .into_iter()
                .filter(|i| i.is_available())
                .map(Simd::Isa),
        );
        let (mut statuses, mut settled, mut saturated) = (HashSet::new(), false, false);
        for simd in isas {
            spec.simd = simd;
            let out = Batch::new(spec.clone()).unwrap().run(Some(2)).unwrap();
            assert_eq!(out.len(), 28);
            for (i, o) in out.iter().enumerate() {
                let (x0, gain, v) = (a[i / 4], [k, k * 1e150][(i / 2) % 2], [24.0, 1.5][i % 2]);
                let m = motor.with_supply(v).unwrap();
                let mut cfg = base.clone();
                cfg.k = Some(gain);
                cfg.motors = Some([m; 2]);
                same(o, &from_log(&model, &x0, &cfg, DEFAULT_Q, DEFAULT_R, 0.2));
                cfg.log_every = 997;
                let tr = simulate(&model, &x0, &cfg).unwrap();
                let log = o.log.as_ref().unwrap();
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(
                    (bits(&log.t), bits(&log.x), bits(&log.u)),
                    (bits(&tr.t), bits(&tr.x), bits(&tr.u)),
                    "{simd:?} run {i}"
                );
                statuses.insert(o.status_code());
                settled |= o.settle_time.is_finite();
                saturated |= tr.voltage.iter().any(|u| u.abs() == v);
            }
        }
        assert_eq!(statuses, [0, 1, 2].into_iter().collect());
        assert!(
            settled && saturated,
            "settled {settled}, saturated {saturated}"
        );
    }

    #[test]
    fn a_non_finite_last_input_ends_a_lane_as_it_ends_a_run() {
        let model = Model::paper();
        let huge = Matrix2x4::from_element(1e308);
        let x0s = vec![
            State::new(0.1, 0.0, 0.0, 0.0),
            State::new(10.0, 0.0, 0.0, 0.0),
        ];
        for t_end in [0.0, 2e-3] {
            let mut base = SimConfig::new(t_end, 1e-3);
            base.angle_limit = Some(5.0);
            let mut spec = BatchSpec::new(model, State::zeros(), base.clone());
            spec.x0 = Swept::new("x0", vec![2, 1], x0s.clone()).unwrap();
            spec.k = Some(Swept::new("K", vec![2], vec![lqr_k(&model), huge]).unwrap());
            for simd in [Simd::Off, Simd::Auto] {
                spec.simd = simd;
                let out = Batch::new(spec.clone()).unwrap().run(Some(1)).unwrap();
                for (i, o) in out.iter().enumerate() {
                    let mut cfg = base.clone();
                    cfg.k = Some([lqr_k(&model), huge][i % 2]);
                    same(
                        o,
                        &from_log(&model, &x0s[i / 2], &cfg, DEFAULT_Q, DEFAULT_R, 1e-3),
                    );
                }
                // x0 = 10 rad under the huge gain: the first input overflows; the run ends there.
                assert!(
                    matches!(out[3].status, Status::NonFinite { t } if t == 0.0),
                    "{simd:?}"
                );
            }
        }
    }

    #[test]
    fn thread_count_does_not_change_a_bit() {
        let mut base = SimConfig::new(1.0, 1e-3);
        base.angle_limit = Some(1.5);
        let mut spec = BatchSpec::new(Model::paper(), State::zeros(), base);
        let a: Vec<State> = (0..40)
            .map(|i| State::new(-1.0 + 0.05 * i as f64, 0.0, 0.3, 0.0))
            .collect();
        spec.x0 = Swept::new("x0", vec![40], a).unwrap();
        spec.links = Links::UniformRods {
            m1: Swept::new("m1", vec![1], vec![0.5]).unwrap(),
            m2: Swept::scalar("m2", 0.4),
            l1: Swept::scalar("l1", 1.0),
            l2: Swept::scalar("l2", 0.8),
        };
        let batch = Batch::new(spec).unwrap();
        let one = batch.run(Some(1)).unwrap();
        let two = batch.run(Some(2)).unwrap();
        let all = batch.run(None).unwrap();
        for ((a, b), c) in one.iter().zip(&two).zip(&all) {
            same(a, b);
            same(a, c);
        }
    }

    #[test]
    fn shapes_broadcast_and_mismatches_name_both_arguments() {
        assert_eq!(
            broadcast_shapes(&[("a", &[3, 1]), ("b", &[1, 4]), ("c", &[])]).unwrap(),
            vec![3, 4]
        );
        assert_eq!(
            broadcast_shapes(&[("a", &[2, 1, 5]), ("b", &[3, 1])]).unwrap(),
            vec![2, 3, 5]
        );
        match broadcast_shapes(&[("x0", &[3]), ("m1", &[1]), ("n", &[4])]) {
            Err(e @ Error::DimensionMismatch { .. }) => {
                let msg = e.to_string();
                assert!(msg.starts_with("n has shape (4,) (batch axes)"), "{msg}");
                assert!(msg.contains("x0's (3,)"), "{msg}");
            }
            other => panic!("{other:?}"),
        }
        // Run order is C order over the broadcast shape.
        let mut spec = BatchSpec::new(Model::paper(), State::zeros(), SimConfig::new(0.0, 1e-3));
        spec.control_dt =
            Some(Swept::new("control_dt", vec![3, 1], vec![1e-3, 2e-3, 3e-3]).unwrap());
        spec.x0 = Swept::new(
            "x0",
            vec![1, 4],
            (0..4)
                .map(|i| State::new(0.01 * i as f64, 0.0, 0.0, 0.0))
                .collect(),
        )
        .unwrap();
        let batch = Batch::new(spec).unwrap();
        assert_eq!(batch.len(), 12);
        assert_eq!(batch.index_of(7), vec![1, 3]);
        let out = batch.run(None).unwrap();
        assert_eq!(out[7].x_final[0], 0.03);
    }

    #[test]
    fn a_bad_run_is_named_by_its_index_before_anything_runs() {
        let mut base = SimConfig::new(1.0, 1e-3);
        base.motors = Some([Motor::maxon_re25_gp32a(); 2]);
        let mut spec = BatchSpec::new(Model::paper(), State::zeros(), base);
        spec.n = Some(Swept::new("n", vec![2], vec![86.0, -1.0]).unwrap());
        match Batch::new(spec.clone()) {
            Err(Error::InvalidParameter { name, .. }) => assert_eq!(name, "n[1]"),
            other => panic!("{other:?}"),
        }
        // dt = 1e-3 is beyond RK4's stable step for the motors' electrical pole.
        spec.n = None;
        let e = Batch::new(spec).unwrap().run(None).unwrap_err();
        assert_eq!(e.run, 0);
        assert!(
            matches!(&e.error, Error::InvalidParameter { name, .. } if name == "dt"),
            "{e}"
        );
    }

    #[test]
    fn a_gear_ratio_that_overflows_the_fold_is_named_as_the_swept_n() {
        let mut base = SimConfig::new(0.01, 1e-5);
        base.motors = Some([Motor::maxon_re25_gp32a(); 2]);
        base.input = Some(InputKind::Joint);
        let mut spec = BatchSpec::new(Model::paper(), State::zeros(), base);
        spec.n = Some(Swept::new("n", vec![2], vec![86.0, 1e150]).unwrap());
        let e = Batch::new(spec).unwrap().run(None).unwrap_err();
        assert_eq!(e.run, 1);
        assert!(
            matches!(&e.error, Error::InvalidParameter { name, .. } if name == "n[1]"),
            "{e}"
        );
    }

    #[test]
    fn a_batch_refuses_i0_without_motors_as_a_single_run_does() {
        let mut base = SimConfig::new(0.01, 1e-3);
        base.i0 = Some(Vec2::new(0.1, 0.0));
        let single =
            crate::sim::Simulator::new(&Model::paper(), &State::zeros(), &base).unwrap_err();
        let batch = Batch::new(BatchSpec::new(Model::paper(), State::zeros(), base)).unwrap_err();
        assert_eq!(batch, single);
        assert!(matches!(batch, Error::InvalidParameter { ref name, .. } if name == "i0"));
    }

    #[test]
    fn an_empty_batch_refuses_the_time_grid_its_runs_would() {
        let empty = |base: SimConfig, control_dt: Option<Swept<f64>>| {
            let mut spec = BatchSpec::new(Model::paper(), State::zeros(), base);
            spec.x0 = Swept::new("x0", vec![0, 1], Vec::new()).unwrap();
            spec.control_dt = control_dt;
            Batch::new(spec)
        };
        let mut base = SimConfig::new(0.0, 1e-3);
        base.control_dt = Some(1.5e-3);
        let single =
            crate::sim::Simulator::new(&Model::paper(), &State::zeros(), &base).unwrap_err();
        assert_eq!(empty(base.clone(), None).unwrap_err(), single);
        base.control_dt = None;
        let swept = Swept::new("control_dt", vec![2], vec![2e-3, 1.5e-3]).unwrap();
        match empty(base, Some(swept)) {
            Err(Error::InvalidParameter { name, .. }) => assert_eq!(name, "control_dt[1]"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn model_params_round_trip_exactly() {
        let motors = [Motor::maxon_re25_gp32a(); 2];
        let arm = Model::uniform_rods(0.7, 0.3, 1.1, 0.9).unwrap();
        for m in [
            Model::paper(),
            arm,
            crate::plant::fold_motors(&arm, &motors).unwrap(),
        ] {
            let back = Model::from_params(&m.params()).unwrap();
            assert_eq!(back.params(), m.params());
            let x = State::new(0.3, -0.2, 0.1, 0.4);
            assert_eq!(
                back.deriv(&x, Vec2::new(0.1, 0.2)),
                m.deriv(&x, Vec2::new(0.1, 0.2))
            );
        }
        let mut bad = Model::paper().params();
        bad[7] = 1.0;
        assert!(Model::from_params(&bad).is_err());
    }

    #[test]
    fn the_stop_flag_abandons_runs() {
        let mut spec = BatchSpec::new(
            Model::paper(),
            State::new(0.1, 0.0, 0.0, 0.0),
            SimConfig::new(1.0, 1e-3),
        );
        spec.x0 = Swept::new("x0", vec![4], vec![State::new(0.1, 0.0, 0.0, 0.0); 4]).unwrap();
        let batch = Batch::new(spec).unwrap();
        let stop = AtomicBool::new(true);
        let out = batch.run_range(1..3, Some(1), &stop).unwrap();
        assert_eq!(out.len(), 2);
        assert!(out.iter().all(|o| o.is_none()));
    }

    /// Open-loop schedules, and LQR + PID with a schedule as feed-forward, in lanes against
    /// the same runs one by one: completed and fallen runs, logs and summaries, bit for bit.
    #[test]
    fn scheduled_lanes_equal_simulate_on_every_instruction_set() {
        use crate::law::{Hold, Law, Lqr, Schedule};
        use std::sync::Arc;
        let model = Model::uniform_rods(0.5, 0.5, 1.0, 1.0).unwrap();
        let times: Vec<f64> = (0..11).map(|i| i as f64 * 0.05).collect();
        let inputs = (0..11)
            .map(|i| [(i as f64).sin() * 0.3, (0.7 * i as f64).cos() * 0.2])
            .collect();
        let sched = Arc::new(Schedule::new(times, inputs, Hold::Linear).unwrap());
        let k = lqr_k(&model);
        let rows = (0..2).map(|r| std::array::from_fn(|c| k[(r, c)])).collect();
        let pid = Pid::with_anti_windup(1.5, 2.0, 0.05, 0.01, true, None).unwrap();
        let lqr = Lqr::new(Some(rows), State::zeros(), None, Some([pid; 2])).unwrap();
        let laws = [
            Law::Schedule(sched.clone()),
            Law::sum(vec![Law::Lqr(lqr), Law::Schedule(sched)]).unwrap(),
        ];
        // The last one falls fast, whatever the controller.
        let x0s: Vec<State> = (0..6)
            .map(|i| State::new(-0.3 + 0.1 * i as f64, 0.2, 0.05 * i as f64, -0.1))
            .chain([State::new(0.55, 6.0, 0.0, 0.0)])
            .collect();
        let mut isas = vec![Simd::Off];
        isas.extend(
            [Isa::Sse2, Isa::Avx2, Isa::Avx512]
                .into_iter()
                .filter(|i| i.is_available())
                .map(Simd::Isa),
        );
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        for law in laws {
            let mut base = SimConfig::new(0.5, 1e-3);
            base.control_dt = Some(2e-3);
            base.angle_limit = Some(0.6);
            base.controller = Some(law);
            let mut spec = BatchSpec::new(model, State::zeros(), base.clone());
            spec.x0 = Swept::new("x0", vec![7], x0s.clone()).unwrap();
            spec.log_every = Some(3);
            let mut statuses = HashSet::new();
            for &simd in &isas {
                spec.simd = simd;
                let out = Batch::new(spec.clone()).unwrap().run(Some(2)).unwrap();
                for (o, x0) in out.iter().zip(&x0s) {
                    let mut cfg = base.clone();
                    cfg.log_every = 3;
                    let tr = simulate(&model, x0, &cfg).unwrap();
                    let log = o.log.as_ref().unwrap();
                    assert_eq!(o.status, tr.status, "{simd:?}");
                    assert_eq!(bits(&log.t), bits(&tr.t));
                    assert_eq!(bits(&log.x), bits(&tr.x), "{simd:?}");
                    assert_eq!(bits(&log.u), bits(&tr.u), "{simd:?}");
                    assert_eq!(bits(o.x_final.as_slice()), bits(tr.x_final.as_slice()));
                    statuses.insert(tr.status.name());
                }
            }
            assert!(statuses.contains("angle_limit"), "{statuses:?}");
        }
    }
}
