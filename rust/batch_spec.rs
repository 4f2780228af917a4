//! What a batch is: what every run shares (a [`SimConfig`]) and the arguments that vary
//! ([`Swept`]: values laid out in C order over a batch shape): the links (any [`Model`], or
//! uniform rods from `m1, m2, l1, l2`), the initial state, the gain `K` or the LQR weights
//! from which `K` is designed per run, the controller period, the motors' gear ratio `n` and
//! supply limit `v_max`; how their shapes broadcast (numpy's rules); and which instruction
//! set the lanes use. [`crate::sweep::Batch`] checks and runs it.

use crate::error::{Error, Result};
use crate::lockstep::Isa;
use crate::model::{Model, State};
use crate::sim::SimConfig;
use nalgebra::Matrix2x4;

/// Default LQR weights `diag(Q)`, `diag(R)`: the paper's `Q = diag(1, 0, 1, 0)`, `R = I`.
pub const DEFAULT_Q: [f64; 4] = [1.0, 0.0, 1.0, 0.0];
/// See [`DEFAULT_Q`].
pub const DEFAULT_R: [f64; 2] = [1.0, 1.0];

/// One argument's values over a batch shape, in C order (`values.len()` is the product of
/// `shape`; an empty shape is one value for every run).
#[derive(Debug, Clone, PartialEq)]
pub struct Swept<T> {
    pub name: String,
    pub shape: Vec<usize>,
    pub values: Vec<T>,
}

impl<T> Swept<T> {
    /// Values over `shape`, checked for count.
    pub fn new(name: &str, shape: Vec<usize>, values: Vec<T>) -> Result<Self> {
        let n: usize = shape.iter().product();
        if n != values.len() {
            return Err(Error::shape(
                name,
                format!("{n} values for batch shape {}", shape_text(&shape)),
                values.len(),
            ));
        }
        Ok(Swept {
            name: name.to_owned(),
            shape,
            values,
        })
    }

    /// The same value for every run.
    pub fn scalar(name: &str, value: T) -> Self {
        Swept {
            name: name.to_owned(),
            shape: Vec::new(),
            values: vec![value],
        }
    }
}

/// `(3,)`, `(2, 4)`, `()`: numpy's way of writing a shape.
pub fn shape_text(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|s| s.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// The links of each run.
// One per batch: the size difference between the variants costs nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
pub enum Links {
    /// Any models (the paper preset, physical links, lumped coefficients).
    Models(Swept<Model>),
    /// Uniform rods `Model::uniform_rods(m1, m2, l1, l2)`, each parameter swept on its own.
    UniformRods {
        m1: Swept<f64>,
        m2: Swept<f64>,
        l1: Swept<f64>,
        l2: Swept<f64>,
    },
}

/// Everything that defines a batch.
#[derive(Debug, Clone, PartialEq)]
pub struct BatchSpec {
    /// What every run shares: `t_end`, `dt`, `x_ref`, `u_ref`, `u_max`, `angle_limit`,
    /// `input`, `pid`, `i0`, the motors (before `n` and `v_max` apply) and the default
    /// `control_dt`. Its `k` and `log_every` are not used: see `k` and `log_every` below.
    pub base: SimConfig,
    pub links: Links,
    pub x0: Swept<State>,
    /// State-feedback gains; `None`: designed per run by LQR with weights `q`, `r` (unless
    /// `base.controller` is given: it holds its own, the same for every run).
    pub k: Option<Swept<Matrix2x4<f64>>>,
    /// `diag(Q)`: the LQR design weights (when `k` is `None`) and the cost's.
    pub q: Swept<[f64; 4]>,
    /// `diag(R)`, as `q`.
    pub r: Swept<[f64; 2]>,
    /// Controller periods; `None`: `base.control_dt`.
    pub control_dt: Option<Swept<f64>>,
    /// Gear ratio of both motors (needs `base.motors`).
    pub n: Option<Swept<f64>>,
    /// Supply limit of both motors, V (needs `base.motors`).
    pub v_max: Option<Swept<f64>>,
    /// Settling threshold on `|x - x_ref|` (Euclidean, all four states).
    pub settle_tol: f64,
    /// Keep a decimated log (every this many plant steps, and the last sample); `None`: none.
    pub log_every: Option<usize>,
    /// How runs that can share vector lanes are run (the results are the same bits).
    pub simd: Simd,
}

/// Whether a batch runs the runs that can share vector lanes in lock-step groups.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Simd {
    /// The widest instruction set of this CPU ([`Isa::detect`]).
    #[default]
    Auto,
    /// Every run on its own (the one-run simulator).
    Off,
    /// This instruction set (an error if the CPU lacks it).
    Isa(Isa),
}

impl Simd {
    /// Parses `"auto"`, `"off"`, `"sse2"`, `"avx2"` or `"avx512"`.
    pub fn parse(name: &str) -> Result<Simd> {
        Ok(match name {
            "auto" => Simd::Auto,
            "off" => Simd::Off,
            "sse2" => Simd::Isa(Isa::Sse2),
            "avx2" => Simd::Isa(Isa::Avx2),
            "avx512" => Simd::Isa(Isa::Avx512),
            other => {
                return Err(Error::invalid(
                    "simd",
                    format!("{other:?}"),
                    "\"auto\", \"off\", \"sse2\", \"avx2\" or \"avx512\"",
                ))
            }
        })
    }

    /// The instruction set to use, if any; an error if the CPU lacks the one asked for.
    pub fn resolve(self) -> Result<Option<Isa>> {
        match self {
            Simd::Auto => Ok(Some(Isa::detect())),
            Simd::Off => Ok(None),
            Simd::Isa(isa) if isa.is_available() => Ok(Some(isa)),
            Simd::Isa(isa) => Err(Error::invalid(
                "simd",
                format!("{:?}", isa.name()),
                &format!(
                    "an instruction set this CPU has (at most {:?})",
                    Isa::detect().name()
                ),
            )),
        }
    }
}

impl BatchSpec {
    /// A batch of one run from `x0`, LQR with the default weights, nothing swept yet.
    pub fn new(model: Model, x0: State, base: SimConfig) -> Self {
        BatchSpec {
            base,
            links: Links::Models(Swept::scalar("model", model)),
            x0: Swept::scalar("x0", x0),
            k: None,
            q: Swept::scalar("q", DEFAULT_Q),
            r: Swept::scalar("r", DEFAULT_R),
            control_dt: None,
            n: None,
            v_max: None,
            settle_tol: 1e-3,
            log_every: None,
            simd: Simd::Auto,
        }
    }
}

/// Where one swept argument's value for a run is: its strides over the batch's axes
/// (zero along axes it is broadcast over).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Lookup {
    strides: Vec<usize>,
}

impl Lookup {
    pub(crate) fn new(shape: &[usize], batch: &[usize]) -> Self {
        let pad = batch.len() - shape.len();
        let mut strides = vec![0; batch.len()];
        let mut stride = 1;
        for d in (0..shape.len()).rev() {
            if shape[d] != 1 {
                strides[pad + d] = stride;
            }
            stride *= shape[d];
        }
        Lookup { strides }
    }

    #[inline]
    pub(crate) fn offset(&self, index: &[usize]) -> usize {
        index.iter().zip(&self.strides).map(|(i, s)| i * s).sum()
    }
}

/// The broadcast shape of `shapes` (numpy's rules), or an error naming two arguments that
/// do not broadcast.
pub fn broadcast_shapes(shapes: &[(&str, &[usize])]) -> Result<Vec<usize>> {
    let ndim = shapes.iter().map(|(_, s)| s.len()).max().unwrap_or(0);
    let mut out = vec![1usize; ndim];
    // Which argument set each axis to its size (for the message).
    let mut owner: Vec<Option<usize>> = vec![None; ndim];
    for (a, (name, shape)) in shapes.iter().enumerate() {
        let pad = ndim - shape.len();
        for (d, &n) in shape.iter().enumerate() {
            let axis = pad + d;
            if n == out[axis] || n == 1 {
                continue;
            }
            if out[axis] == 1 {
                out[axis] = n;
                owner[axis] = Some(a);
                continue;
            }
            let (other, other_shape) = shapes[owner[axis].expect("an axis > 1 has an owner")];
            let axis = axis as isize - ndim as isize;
            return Err(Error::shape(
                name,
                format!(
                    "batch axes that broadcast with {other}'s {} under numpy's rules (axis \
                     {axis} is {n} in {name}, {} in {other})",
                    shape_text(other_shape),
                    out[pad + d],
                ),
                format!("{} (batch axes)", shape_text(shape)),
            ));
        }
    }
    Ok(out)
}
