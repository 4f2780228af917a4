//! Runs of a batch through the closed loop: one at a time (`f64`), or in lock-step, one run
//! per vector lane (structure of arrays), with the instruction set chosen at run time:
//! AVX-512, AVX2 or SSE2, so that one wheel is fast on every x86-64 CPU.
//!
//! A group holds runs that share one grid, one plant kind (bare links or links with motors)
//! and the controller's structure (reference state, limits, PID loops, period); they differ
//! in their links, motors, initial state, gain, reference input and weights. Each lane is the
//! run done alone through the same generic code ([`crate::closed_loop`]), so its summaries
//! have the bits of the run done alone, on every instruction set (tested).
//!
//! Lanes of a group wait for the group's longest run, which costs little in the sweeps this
//! is for, where most runs either complete or fall at similar times.

use crate::closed_loop::{ClosedLoop, Ended, RunLog};
use crate::control::Controller;
use crate::fastmath::Trig;
use crate::lanes::{Lanes, Real};
use crate::law::{build, Drive};
use crate::plant::{MotorPlant, Plant, PlantKind, RigidPlant};
use crate::sim::{Prepared, Setup, STEPS_PER_POLL};
use crate::summary::{RunSummary, Summary};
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

    /// Runs per group of `plant`. Bare links: two vectors per value on SSE2 and AVX2 (two
    /// independent chains hide the arithmetic's latency), one on AVX-512. With motors one
    /// vector per value everywhere: at two, the six states and the motors' coefficients
    /// spill so much more that the group runs slower per run-step.
    pub fn lanes(self, plant: PlantKind) -> usize {
        match (self, plant) {
            (Isa::Sse2, PlantKind::Rigid) => 4,
            (Isa::Sse2, PlantKind::Motors) => 2,
            (Isa::Avx2, PlantKind::Rigid) => 8,
            (Isa::Avx2, PlantKind::Motors) => 4,
            (Isa::Avx512, _) => 8,
        }
    }
}

/// One run of a group: checked, with its batch weights.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LaneRun<'a> {
    pub prepared: &'a Prepared,
    pub q: [f64; 4],
    pub r: [f64; 2],
}

/// What a group's runs share besides their [`Prepared`] form.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Keep {
    /// The settling ball's radius.
    pub settle_tol: f64,
    /// Whether to keep each run's log (at its `log_every`), and its capacity in samples.
    pub log: Option<usize>,
}

/// A run's ending.
pub(crate) type RunEnd = Ended<RunSummary>;

/// Runs `runs` (at most `isa.lanes(..)` for their plant kind, or one with `isa = None`: `f64`,
/// no lanes) through the closed loop. `None` for a run still going when `stop` was set.
pub(crate) fn run_group(
    isa: Option<Isa>,
    runs: &[LaneRun],
    keep: Keep,
    stop: &AtomicBool,
) -> Vec<Option<RunEnd>> {
    assert!(!runs.is_empty(), "a group holds a run");
    let plant = runs[0].prepared.plant_kind();
    let Some(isa) = isa else {
        assert!(runs.len() == 1, "one run at a time without lanes");
        return match plant {
            PlantKind::Rigid => rigid::<f64>(runs, keep, stop),
            PlantKind::Motors => with_motors::<f64>(runs, keep, stop),
        };
    };
    assert!(runs.len() <= isa.lanes(plant));
    // Checked here, not only where the batch chose `isa`: this is what makes the calls below
    // sound (the detection is cached; one load per group).
    assert!(
        isa.is_available(),
        "{} is not available on this CPU",
        isa.name()
    );
    match (isa, plant) {
        (Isa::Sse2, PlantKind::Rigid) => sse2_rigid(runs, keep, stop),
        (Isa::Sse2, PlantKind::Motors) => sse2_motors(runs, keep, stop),
        // SAFETY (each AVX call): the CPU has every feature the function enables
        // (`is_available` above).
        #[cfg(target_arch = "x86_64")]
        (Isa::Avx2, PlantKind::Rigid) => unsafe { avx2_rigid(runs, keep, stop) },
        #[cfg(target_arch = "x86_64")]
        (Isa::Avx2, PlantKind::Motors) => unsafe { avx2_motors(runs, keep, stop) },
        #[cfg(target_arch = "x86_64")]
        (Isa::Avx512, PlantKind::Rigid) => unsafe { avx512_rigid(runs, keep, stop) },
        #[cfg(target_arch = "x86_64")]
        (Isa::Avx512, PlantKind::Motors) => unsafe { avx512_motors(runs, keep, stop) },
        #[cfg(not(target_arch = "x86_64"))]
        _ => unreachable!("only SSE2 is available off x86-64"),
    }
}

// One function per instruction set and plant kind, at the widths of `Isa::lanes`, each
// holding one copy of the loop.

#[inline(never)]
fn sse2_rigid(runs: &[LaneRun], keep: Keep, stop: &AtomicBool) -> Vec<Option<RunEnd>> {
    rigid::<Lanes<4>>(runs, keep, stop)
}

#[inline(never)]
fn sse2_motors(runs: &[LaneRun], keep: Keep, stop: &AtomicBool) -> Vec<Option<RunEnd>> {
    with_motors::<Lanes<2>>(runs, keep, stop)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn avx2_rigid(runs: &[LaneRun], keep: Keep, stop: &AtomicBool) -> Vec<Option<RunEnd>> {
    rigid::<Lanes<8>>(runs, keep, stop)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn avx2_motors(runs: &[LaneRun], keep: Keep, stop: &AtomicBool) -> Vec<Option<RunEnd>> {
    with_motors::<Lanes<4>>(runs, keep, stop)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl")]
unsafe fn avx512_rigid(runs: &[LaneRun], keep: Keep, stop: &AtomicBool) -> Vec<Option<RunEnd>> {
    rigid::<Lanes<8>>(runs, keep, stop)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl")]
unsafe fn avx512_motors(runs: &[LaneRun], keep: Keep, stop: &AtomicBool) -> Vec<Option<RunEnd>> {
    with_motors::<Lanes<8>>(runs, keep, stop)
}

/// The group's runs on bare links, in the lanes of `T`. Lanes past the last run repeat it:
/// valid numbers, parked before the first step.
#[inline(always)]
fn rigid<T: Trig + Send + 'static>(
    runs: &[LaneRun],
    keep: Keep,
    stop: &AtomicBool,
) -> Vec<Option<RunEnd>> {
    let part = |i: usize| match &runs[i.min(runs.len() - 1)].prepared.setup {
        Setup::Rigid(p, x) => (p, x),
        Setup::Motors(..) => unreachable!("a group holds one plant kind"),
    };
    let plant = RigidPlant::<T>::from_fn(|i| part(i).0);
    drive::<T, 4, _>(runs, plant, |i| *part(i).1, keep, stop)
}

/// The group's runs on links with motors, in the lanes of `T` (as [`rigid`]).
#[inline(always)]
fn with_motors<T: Trig + Send + 'static>(
    runs: &[LaneRun],
    keep: Keep,
    stop: &AtomicBool,
) -> Vec<Option<RunEnd>> {
    let part = |i: usize| match &runs[i.min(runs.len() - 1)].prepared.setup {
        Setup::Motors(p, x) => (p, x),
        Setup::Rigid(..) => unreachable!("a group holds one plant kind"),
    };
    let plant = MotorPlant::<T>::from_fn(|i| part(i).0);
    drive::<T, 6, _>(runs, plant, |i| *part(i).1, keep, stop)
}

/// Builds the loop of `plant` and runs it to its end or to `stop`.
#[inline(always)]
fn drive<T: Trig + Send + 'static, const N: usize, P: Plant<T, N>>(
    runs: &[LaneRun],
    plant: P,
    x0: impl Fn(usize) -> [f64; N],
    keep: Keep,
    stop: &AtomicBool,
) -> Vec<Option<RunEnd>> {
    let run = |i: usize| &runs[i.min(runs.len() - 1)];
    let vec = |f: &dyn Fn(usize) -> [f64; N]| -> [T; N] {
        std::array::from_fn(|j| T::from_fn(|i| f(i)[j]))
    };
    let group = Group {
        runs,
        plant,
        x0: vec(&x0),
        keep,
        stop,
    };
    build(|i| &run(i).prepared.controller, group)
}

/// A group's loop but for its controller: what [`build`] hands the controller to.
struct Group<'a, T, const N: usize, P> {
    runs: &'a [LaneRun<'a>],
    plant: P,
    x0: [T; N],
    keep: Keep,
    stop: &'a AtomicBool,
}

impl<T: Real, const N: usize, P: Plant<T, N>> Drive<T> for Group<'_, T, N, P> {
    type Out = Vec<Option<RunEnd>>;

    #[inline(always)]
    fn drive<C: Controller<T> + Send + 'static>(self, controller: C) -> Self::Out {
        let (runs, keep) = (self.runs, self.keep);
        let run = |i: usize| &runs[i.min(runs.len() - 1)];
        let first = runs[0].prepared;
        let summary = Summary::<T>::from_fn(
            first.controller.x_ref().into(),
            |i| run(i).prepared.controller.u_ref().into(),
            |i| run(i).q,
            |i| run(i).r,
            keep.settle_tol,
        );
        let mut grid = first.grid;
        if keep.log.is_none() {
            grid.log_every = None;
        }
        let logs = runs
            .iter()
            .map(|_| {
                keep.log.map(|n| RunLog {
                    t: Vec::with_capacity(n),
                    x: Vec::with_capacity(4 * n),
                    u: Vec::with_capacity(2 * n),
                    ..RunLog::default()
                })
            })
            .collect();
        let rest: [T; N] = {
            let r = |i: usize| run(i).prepared.rest::<N>();
            std::array::from_fn(|j| T::from_fn(|i| r(i)[j]))
        };
        let u0: [T; 2] =
            std::array::from_fn(|j| T::from_fn(|i| run(i).prepared.controller.u_ref()[j]));
        let mut lp = ClosedLoop::new(
            self.plant, controller, summary, grid, self.x0, rest, u0, logs,
        );
        // As a single run, which looks before its first step even when there is none.
        while !self.stop.load(Ordering::Relaxed) {
            if lp.advance(STEPS_PER_POLL) {
                break;
            }
        }
        lp.into_ended()
    }
}
