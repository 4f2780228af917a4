//! Riccati design cost: `dip::lqr::lqr` and `dlqr` on random systems of n = 8, 32 and 100
//! states (m = max(2, n / 10) inputs, `A` of spectral radius about 1, `Q = I`, `R = I`).
//!
//! `cargo bench --bench riccati` prints criterion's figures, then one line per size with
//! the median time of a few runs and the CPU.
//!
//! Measured on a shared 2-core Intel Xeon (release profile): with the Lyapunov and Stein
//! steps as n^2 x n^2 Kronecker systems, lqr / dlqr took 0.64 s / 0.28 s at n = 32 and
//! n = 100 needed two 800 MB matrices; by Bartels–Stewart, 7.5 ms / 2.0 ms at n = 32 and
//! 0.16 s / 0.039 s at n = 100 (SciPy's solve_continuous_are: about 0.02 s and 0.4 s).

use criterion::{black_box, Criterion};
use dip::lqr::{dlqr, lqr};
use nalgebra::DMatrix;
use std::time::Instant;

/// xorshift64*-based uniform numbers in [-1, 1): deterministic problems, no dependency.
fn matrix(seed: &mut u64, r: usize, c: usize) -> DMatrix<f64> {
    DMatrix::from_fn(r, c, |_, _| {
        *seed ^= *seed >> 12;
        *seed ^= *seed << 25;
        *seed ^= *seed >> 27;
        let x = seed.wrapping_mul(0x2545_f491_4f6c_dd1d);
        (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    })
}

type Problem = [DMatrix<f64>; 4];

fn problem(n: usize) -> Problem {
    let mut seed = 0x9e37_79b9_7f4a_7c15 ^ n as u64;
    let m = (n / 10).max(2);
    // Uniform entries on [-1, 1) have variance 1/3: this scales the spectral radius to ~1.
    let a = matrix(&mut seed, n, n) * (3.0 / n as f64).sqrt();
    let b = matrix(&mut seed, n, m);
    [a, b, DMatrix::identity(n, n), DMatrix::identity(m, m)]
}

fn median_seconds(runs: usize, f: impl Fn()) -> f64 {
    let mut t: Vec<f64> = (0..runs)
        .map(|_| {
            let start = Instant::now();
            f();
            start.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[runs / 2]
}

fn cpu() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_owned())
        })
        .unwrap_or_else(|| "unknown CPU".to_owned())
}

fn main() {
    let sizes = [8, 32, 100];
    let mut c = Criterion::default().sample_size(10).configure_from_args();
    for &n in &sizes {
        let [a, b, q, r] = problem(n);
        let ad = &a * 0.9;
        c.bench_function(&format!("lqr/n={n}"), |bch| {
            bch.iter(|| lqr(black_box(&a), &b, &q, &r).unwrap())
        });
        c.bench_function(&format!("dlqr/n={n}"), |bch| {
            bch.iter(|| dlqr(black_box(&ad), &b, &q, &r).unwrap())
        });
    }
    c.final_summary();
    println!("\nmedian of 5 runs on {}:", cpu());
    for &n in &sizes {
        let [a, b, q, r] = problem(n);
        let ad = &a * 0.9;
        let tc = median_seconds(5, || drop(lqr(&a, &b, &q, &r).unwrap()));
        let td = median_seconds(5, || drop(dlqr(&ad, &b, &q, &r).unwrap()));
        println!(
            "  n = {n:3}, m = {:2}: lqr {tc:.4} s, dlqr {td:.4} s",
            b.ncols()
        );
    }
}
