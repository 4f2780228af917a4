//! # dip — double inverted pendulum
//!
//! A planar two-link pendulum with a torque at each joint: the model of the source paper
//! (a human arm, shoulder and elbow) and the physically derived model of two rigid links.
//!
//! Conventions, said once for the whole crate:
//! - angles are **absolute**, measured from the **upward** vertical, in radians;
//! - the state is `x = [a1, a1', a2, a2']` (the paper's order), SI units throughout;
//! - inputs are either generalized torques `[M1, M2]` (the paper's convention, the default)
//!   or physical joint torques `[t1, t2]` with motor 2 between the links
//!   (`M1 = t1 - t2`, `M2 = t2`), chosen by [`model::InputKind`]; an underactuated model
//!   ([`model::Actuation`]) takes joint torques ([`model::Actuation::input`]).
//!
//! Stages, each usable alone: [`model`] (parameters, dynamics, energy) ->
//! [`linearize`] (exact Jacobians of the nonlinear model) -> [`state_space`] (`LinearModel`:
//! poles, controllability, transfer functions) -> [`lqr`] (continuous and discrete Riccati, gains) ->
//! [`integrate`] (RK4) -> [`sim`] (closed-loop simulation with a sampled controller).

// Index loops are the clearest way to write small dense numerics; keep them.
#![allow(clippy::needless_range_loop)]

pub mod armature;
pub mod basin;
pub mod batch_spec;
pub mod closed_loop;
mod coefficient_range;
pub mod control;
pub mod conventions;
mod dense;
pub mod design;
pub mod discretize;
pub mod eigen;
pub mod error;
pub mod fastmath;
pub mod feasibility;
pub mod integrate;
pub mod lanes;
pub mod law;
pub mod linearize;
pub mod lockstep;
pub mod loop_shaping;
pub mod lqr;
mod lyapunov;
pub mod model;
pub mod motor;
pub mod performance;
pub mod pid;
pub mod plant;
pub mod pool;
pub mod presets;
pub mod record;
pub mod riccati;
mod schur;
pub mod sim;
pub mod sizing;
pub mod state_space;
pub mod status;
pub mod summary;
pub mod sweep;
pub mod swing_up;
pub mod tune;

#[cfg(feature = "python")]
mod python;

pub use error::{Error, Result};
