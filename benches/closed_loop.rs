//! Closed-loop RK4 cost: steps of the LQR loop on the nonlinear uniform-rod model (bare
//! links, and links driven by two geared DC motors), a whole 1 s run and a 10 s run at
//! dt = 1e-4, and the sine/cosine pair of the hot path (the standard library's against
//! `dip::fastmath::sin_cos`).
//!
//! Also a batch of 10,000 runs of 1 s on 1 thread and on all cores (`batch/`), on each
//! instruction set with bare links and with DC motors, and the batch's set-up per run; and
//! a swing-up sweep over initial states in lock-step lanes against that LQR batch and
//! against its own catch over the same initial states.
//!
//! `cargo bench --bench closed_loop` prints criterion's figures and then a summary in
//! nanoseconds per plant step and per sine/cosine pair (throughput over an array, and latency
//! along a chain of dependent calls, which is what an RK4 stage waits for), with the CPU.
//!
//! Every step benchmark starts from `x0 = [0.1, 0, -0.1, 0]` each iteration: a simulator left
//! running for the millions of steps criterion takes would decay into subnormal numbers,
//! whose arithmetic is some 20x slower (2 µs per step after 1,000 s simulated), and measure
//! that instead.

use criterion::{black_box, BatchSize, BenchmarkId, Criterion, Throughput};
use dip::basin::swing_up_design;
use dip::batch_spec::{BatchSpec, Simd, Swept};
use dip::fastmath;
use dip::law::Law;
use dip::linearize::linearize;
use dip::lockstep::Isa;
use dip::lqr::lqr;
use dip::model::{InputKind, Model, State};
use dip::motor::Motor;
use dip::sim::{simulate, SimConfig, Simulator};
use dip::sweep::Batch;
use dip::swing_up::Options;
use nalgebra::{DMatrix, Matrix2x4};
use std::time::Instant;

fn lqr_config(model: &Model, t_end: f64, dt: f64, log_every: usize) -> SimConfig {
    let lin = linearize(model, &State::zeros(), None, InputKind::Generalized).unwrap();
    let q = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![1.0, 0.0, 1.0, 0.0]));
    let k = lqr(&lin.a, &lin.b, &q, &DMatrix::identity(2, 2)).unwrap().k;
    let mut cfg = SimConfig::new(t_end, dt);
    cfg.k = Some(Matrix2x4::from_iterator(k.iter().copied()));
    cfg.log_every = log_every;
    cfg
}

const X0: [f64; 4] = [0.1, 0.0, -0.1, 0.0];
const CHUNK: usize = 1000;
/// Logging off: one sample per 1e9 steps.
const NO_LOG: usize = 1_000_000_000;

/// `n` angles spread over `[-half_width, half_width]` by a fixed xorshift stream.
fn angles(n: usize, half_width: f64) -> Vec<f64> {
    let mut s = 0x9E3779B97F4A7C15u64;
    (0..n)
        .map(|_| {
            s ^= s >> 12;
            s ^= s << 25;
            s ^= s >> 27;
            let u = (s.wrapping_mul(0x2545F4914F6CDD1D) >> 11) as f64 / (1u64 << 53) as f64;
            (2.0 * u - 1.0) * half_width
        })
        .collect()
}

fn sum_std(xs: &[f64]) -> f64 {
    xs.iter().fold(0.0, |acc, &x| {
        let (s, c) = black_box(x).sin_cos();
        acc + s + c
    })
}

fn sum_fast(xs: &[f64]) -> f64 {
    xs.iter().fold(0.0, |acc, &x| {
        let (s, c) = fastmath::sin_cos(black_box(x));
        acc + s + c
    })
}

/// `n` dependent calls, each argument computed from the previous result (stays in
/// [-0.15, 0.15]): the latency that an RK4 stage waits for.
fn chain_std(n: usize) -> f64 {
    let mut x = 0.1f64;
    for _ in 0..n {
        let (s, c) = black_box(x).sin_cos();
        x = (s + c) * 0.1;
    }
    x
}

fn chain_fast(n: usize) -> f64 {
    let mut x = 0.1f64;
    for _ in 0..n {
        let (s, c) = fastmath::sin_cos(black_box(x));
        x = (s + c) * 0.1;
    }
    x
}

fn step_benches(c: &mut Criterion) {
    let model = Model::uniform_rods(0.5, 0.5, 1.0, 1.0).unwrap();
    let x0 = State::from(X0);

    let mut group = c.benchmark_group("closed_loop");
    group.throughput(Throughput::Elements(CHUNK as u64));
    // A run long enough never to end inside the benchmark, restarted from x0 every iteration.
    let cfg = lqr_config(&model, 1e5, 1e-4, NO_LOG);
    let sim = Simulator::new(&model, &x0, &cfg).unwrap();
    group.bench_function(BenchmarkId::new("rk4_lqr_steps", CHUNK), |b| {
        b.iter_batched(
            || sim.clone(),
            |mut s| {
                s.advance(black_box(CHUNK));
                s
            },
            BatchSize::SmallInput,
        )
    });
    let mut mcfg = cfg.clone();
    mcfg.motors = Some([Motor::maxon_re25_gp32a(); 2]);
    let msim = Simulator::new(&model, &x0, &mcfg).unwrap();
    group.bench_function(BenchmarkId::new("rk4_lqr_motor_steps", CHUNK), |b| {
        b.iter_batched(
            || msim.clone(),
            |mut s| {
                s.advance(black_box(CHUNK));
                s
            },
            BatchSize::SmallInput,
        )
    });
    group.finish();

    let mut group = c.benchmark_group("closed_loop");
    group.sample_size(30);
    group.throughput(Throughput::Elements(10_000));
    let cfg1 = lqr_config(&model, 1.0, 1e-4, NO_LOG);
    group.bench_function("1s_dt1e-4_lqr_nolog", |b| {
        b.iter(|| simulate(&model, black_box(&x0), &cfg1).unwrap())
    });
    group.finish();

    let cfg = lqr_config(&model, 10.0, 1e-4, 10);
    let mut group = c.benchmark_group("closed_loop");
    group.sample_size(20);
    group.throughput(Throughput::Elements(100_000));
    group.bench_function("10s_dt1e-4_lqr", |b| {
        b.iter(|| simulate(&model, black_box(&x0), &cfg).unwrap())
    });
    group.finish();
}

fn sin_cos_benches(c: &mut Criterion) {
    // Large enough that the branch predictor cannot learn the quadrant pattern of std's path.
    const N: usize = 1 << 16;
    let mut group = c.benchmark_group("sin_cos");
    group.throughput(Throughput::Elements(N as u64));
    for (name, half_width) in [("4pi", 4.0 * std::f64::consts::PI), ("0.2rad", 0.2)] {
        let xs = angles(N, half_width);
        group.bench_with_input(BenchmarkId::new("std", name), &xs, |b, xs| {
            b.iter(|| sum_std(xs))
        });
        group.bench_with_input(BenchmarkId::new("fast", name), &xs, |b, xs| {
            b.iter(|| sum_fast(xs))
        });
    }
    group.bench_function(BenchmarkId::new("std", "latency"), |b| {
        b.iter(|| chain_std(black_box(N)))
    });
    group.bench_function(BenchmarkId::new("fast", "latency"), |b| {
        b.iter(|| chain_fast(black_box(N)))
    });
    group.finish();
}

fn cpu_name() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_owned())
        })
        .unwrap_or_else(|| "unknown CPU".to_owned())
}

/// Best of 5 of `f`, in seconds.
fn best_of_5(f: impl FnMut()) -> f64 {
    best_of(5, f)
}

/// Best of `rounds` of `f`, in seconds.
fn best_of(rounds: usize, mut f: impl FnMut()) -> f64 {
    (0..rounds)
        .map(|_| {
            let start = Instant::now();
            f();
            start.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

/// A plain-timer summary, so the figures read in ns per step without criterion's units.
fn summary() {
    let model = Model::uniform_rods(0.5, 0.5, 1.0, 1.0).unwrap();
    let x0 = State::from(X0);
    let cfg10 = lqr_config(&model, 10.0, 1e-4, 10);
    let t10 = best_of_5(|| {
        black_box(simulate(&model, &x0, &cfg10).unwrap());
    });
    let cfg1 = lqr_config(&model, 1.0, 1e-4, NO_LOG);
    let t1 = best_of_5(|| {
        black_box(simulate(&model, &x0, &cfg1).unwrap());
    });
    let mut mcfg = cfg1.clone();
    mcfg.motors = Some([Motor::maxon_re25_gp32a(); 2]);
    let tm = best_of_5(|| {
        black_box(simulate(&model, &x0, &mcfg).unwrap());
    });
    let xs = angles(1 << 16, 4.0 * std::f64::consts::PI);
    let ts = best_of_5(|| {
        black_box(sum_std(&xs));
    });
    let tf = best_of_5(|| {
        black_box(sum_fast(&xs));
    });
    println!(
        "summary on {} ({} logical CPUs), LQR on uniform rods at dt = 1e-4, best of 5:",
        cpu_name(),
        std::thread::available_parallelism().map_or(0, |n| n.get())
    );
    println!(
        "  10 s logged every 10th step: {:.1} ns per RK4 step",
        t10 / 1e5 * 1e9
    );
    println!(
        "  1 s, no logging:             {:.1} ns per RK4 step",
        t1 / 1e4 * 1e9
    );
    println!(
        "  1 s, no logging, DC motors:  {:.1} ns per RK4 step ({:.2}x the bare links)",
        tm / 1e4 * 1e9,
        tm / t1
    );
    println!(
        "  sin_cos over [-4pi, 4pi]:    std {:.2} ns, fastmath {:.2} ns per pair ({:.2}x)",
        ts / xs.len() as f64 * 1e9,
        tf / xs.len() as f64 * 1e9,
        ts / tf
    );
    let n = 1 << 16;
    let ls = best_of_5(|| {
        black_box(chain_std(n));
    });
    let lf = best_of_5(|| {
        black_box(chain_fast(n));
    });
    println!(
        "  sin_cos latency (|x| < 0.15): std {:.2} ns, fastmath {:.2} ns per dependent pair",
        ls / n as f64 * 1e9,
        lf / n as f64 * 1e9
    );
}

/// Runs in the batch benches.
const RUNS: usize = 10_000;

/// 10,000 LQR runs of 1 s (1e8 plant steps in all) from slightly different starts, gains
/// designed per run.
fn batch_spec() -> BatchSpec {
    let model = Model::uniform_rods(0.5, 0.5, 1.0, 1.0).unwrap();
    let x0: Vec<State> = (0..RUNS)
        .map(|i| State::new(0.1 + 1e-6 * i as f64, 0.0, -0.1, 0.0))
        .collect();
    let mut spec = BatchSpec::new(model, State::from(X0), SimConfig::new(1.0, 1e-4));
    spec.x0 = Swept::new("x0", vec![RUNS], x0).unwrap();
    spec
}

/// The batch of [`batch_spec`] on 1 thread and on all cores.
fn batch_benches(c: &mut Criterion) {
    let batch = Batch::new(batch_spec()).unwrap();
    let mut group = c.benchmark_group("batch");
    group.sample_size(10);
    group.throughput(Throughput::Elements((RUNS * 10_000) as u64));
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    for threads in [1, cores] {
        group.bench_function(
            BenchmarkId::new("10000_runs_1s_lqr_threads", threads),
            |b| b.iter(|| black_box(batch.run(Some(threads)).unwrap())),
        );
    }
    group.finish();
}

/// ns per run-step of `batch` on `threads` threads, best of 3.
fn per_run_step(batch: &Batch, threads: usize) -> f64 {
    let steps = (batch.len() * batch.n_steps()) as f64;
    let best = best_of(3, || {
        black_box(batch.run(Some(threads)).unwrap());
    });
    best / steps * 1e9
}

/// The batch of [`batch_benches`] on each instruction set this CPU has, and one run at a
/// time (`simd = off`), on 1 thread and on all cores.
fn batch_summary() {
    let mut spec = batch_spec();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    println!(
        "batch of {RUNS} LQR runs of 1 s at dt = 1e-4 (uniform rods), ns per run-step, best of 3:"
    );
    let mut modes = vec![("one run at a time", Simd::Off)];
    for isa in [Isa::Sse2, Isa::Avx2, Isa::Avx512] {
        if isa.is_available() {
            modes.push((isa.name(), Simd::Isa(isa)));
        }
    }
    // DIP_BENCH_BATCH=avx512 (say) measures one mode only, for a profiler.
    let only = std::env::var("DIP_BENCH_BATCH").ok();
    let mut motors = spec.clone();
    motors.base.motors = Some([Motor::maxon_re25_gp32a(); 2]);
    for (name, simd) in modes {
        if only.as_deref().is_some_and(|o| o != name) {
            continue;
        }
        spec.simd = simd;
        motors.simd = simd;
        let batch = Batch::new(spec.clone()).unwrap();
        let one = per_run_step(&batch, 1);
        let all = per_run_step(&batch, cores);
        println!("  {name:<18} 1 thread {one:6.1}   {cores} threads {all:6.1}");
        let batch = Batch::new(motors.clone()).unwrap();
        let m1 = per_run_step(&batch, 1);
        let mall = per_run_step(&batch, cores);
        println!(
            "    with DC motors   1 thread {m1:6.1}   {cores} threads {mall:6.1}   ({:.2}x / {:.2}x the bare links)",
            m1 / one,
            mall / all
        );
    }
    swing_up_summary(&batch_spec(), only.as_deref());
    // Set-up alone: runs of no step, each checked and planned as any other.
    let mut setup = spec.clone();
    setup.base.t_end = 0.0;
    setup.simd = Simd::Auto;
    let batch = Batch::new(setup).unwrap();
    // Best of 10, not 3: a pass takes milliseconds, and on a shared host the best of 3 of
    // so short a pass still carries its noise.
    let t = best_of(10, || {
        black_box(batch.run(Some(1)).unwrap());
    });
    println!(
        "  set-up per run (runs of 0 steps, gains designed once, 1 thread): {:.2} us",
        t / batch.len() as f64 * 1e6
    );
}

/// The swing-up over a grid of initial states (angles over a full turn, at rest) on the
/// LQR batch's model and grid, one thread, against that LQR batch (near upright) and against
/// the same sweep of the swing-up's catch alone (the same large angles) in the same process:
/// ns per run-step on each instruction set.
fn swing_up_summary(lqr_spec: &BatchSpec, only: Option<&str>) {
    let model = Model::uniform_rods(0.5, 0.5, 1.0, 1.0).unwrap();
    let design = swing_up_design(&model, 15.0, &Options::default()).unwrap();
    let n = 32;
    let x0s: Vec<State> = (0..n * n)
        .map(|k| {
            let (i, j) = (k / n, k % n);
            let a = |i: usize| -std::f64::consts::PI + std::f64::consts::TAU * i as f64 / n as f64;
            State::new(a(i), 0.0, a(j), 0.0)
        })
        .collect();
    let mut base = lqr_spec.base.clone();
    base.controller = Some(Law::SwingUp(design));
    let mut swing = BatchSpec::new(model, State::zeros(), base);
    swing.x0 = Swept::new("x0", vec![x0s.len()], x0s.clone()).unwrap();
    // The region-of-attraction sweep of the catch alone over the same starts: the swing-up's
    // LQR gain on joint torques, clamped at the same limit, no angle limit.
    let mut catch_base = lqr_spec.base.clone();
    catch_base.u_max = Some(nalgebra::Vector2::new(15.0, 15.0));
    catch_base.input = Some(InputKind::Joint);
    let mut catch = BatchSpec::new(model, State::zeros(), catch_base);
    catch.x0 = Swept::new("x0", vec![x0s.len()], x0s).unwrap();
    catch.k = Some(Swept::scalar(
        "k",
        Matrix2x4::from_fn(|r, c| design.k[r][c]),
    ));
    println!(
        "swing-up sweep of {} runs of {} s at dt = {} (uniform rods, u_max 15 N m), ns per run-step, 1 thread, best of 3, against the LQR batch above and against the swing-up's catch alone over the same starts:",
        n * n,
        lqr_spec.base.t_end,
        lqr_spec.base.dt
    );
    let mut spec = lqr_spec.clone();
    for isa in [Isa::Sse2, Isa::Avx2, Isa::Avx512] {
        if !isa.is_available() || only.is_some_and(|o| o != isa.name()) {
            continue;
        }
        swing.simd = Simd::Isa(isa);
        spec.simd = Simd::Isa(isa);
        catch.simd = Simd::Isa(isa);
        let up = per_run_step(&Batch::new(swing.clone()).unwrap(), 1);
        let lqr = per_run_step(&Batch::new(spec.clone()).unwrap(), 1);
        let same_starts = per_run_step(&Batch::new(catch.clone()).unwrap(), 1);
        println!(
            "  {:<18} swing-up {up:6.1}   LQR batch {lqr:6.1} ({:.2}x)   catch over the same starts {same_starts:6.1} ({:.2}x)",
            isa.name(),
            up / lqr,
            up / same_starts
        );
    }
}

fn main() {
    let mut c = Criterion::default().configure_from_args();
    step_benches(&mut c);
    sin_cos_benches(&mut c);
    batch_benches(&mut c);
    c.final_summary();
    summary();
    batch_summary();
}
