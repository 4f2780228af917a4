//! Plants the simulator integrates: the bare links driven by ideal torques, or the links
//! driven by two DC motors whose armature currents are states of their own.
//!
//! A plant turns the torque a controller wants into its own command (generalized torques,
//! or motor voltages) and says which torque that command delivers, so that saturation
//! downstream is visible to the controller's anti-windup.

use crate::integrate::rk4_step_limit;
use crate::linear::eigenvalues;
use crate::model::{InputKind, Model, State, Vec2};
use crate::motor::Motor;
use nalgebra::{DMatrix, SVector};

/// What the simulator needs of a plant with `N` states (the first four are always
/// `[a1, a1', a2, a2']`).
pub trait Plant<const N: usize>: Copy + Send + Sync {
    /// The state derivative for the held command.
    fn deriv(&self, x: &SVector<f64, N>, cmd: &Vec2) -> SVector<f64, N>;

    /// The command that delivers input `u` (of kind `kind`) at state `x`, and the input it
    /// really delivers once limits apply (in the same kind).
    fn actuate(&self, x: &SVector<f64, N>, u: Vec2, kind: InputKind) -> (Vec2, Vec2);

    /// The physical joint torques `[t1, t2]` acting at state `x` under command `cmd`.
    fn joint_torques(&self, x: &SVector<f64, N>, cmd: &Vec2) -> Vec2;

    /// The link model the plant integrates (with motor inertia folded in, if any).
    fn links(&self) -> &Model;
}

/// The first four states.
#[inline(always)]
pub fn mechanical<const N: usize>(x: &SVector<f64, N>) -> State {
    State::new(x[0], x[1], x[2], x[3])
}

/// Joint rates `[a1', a2' - a1']`.
#[inline(always)]
pub fn joint_rates(x: &State) -> Vec2 {
    Vec2::new(x[1], x[3] - x[1])
}

/// The links driven directly by torques. Command: generalized torques.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidPlant {
    pub model: Model,
}

impl Plant<4> for RigidPlant {
    #[inline(always)]
    fn deriv(&self, x: &State, cmd: &Vec2) -> State {
        self.model.deriv(x, *cmd)
    }

    #[inline(always)]
    fn actuate(&self, _x: &State, u: Vec2, kind: InputKind) -> (Vec2, Vec2) {
        (kind.to_generalized(u), u)
    }

    fn joint_torques(&self, _x: &State, cmd: &Vec2) -> Vec2 {
        InputKind::Joint.from_generalized(*cmd)
    }

    fn links(&self) -> &Model {
        &self.model
    }
}

/// The links driven by two DC motors. State `[a1, a1', a2, a2', i1, i2]`, command: the
/// two armature voltages.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorPlant {
    /// The links with the motors' reflected inertia and friction folded in.
    pub model: Model,
    pub motors: [Motor; 2],
}

impl MotorPlant {
    /// `links` are the bare links; the motors' reflected inertia and friction are added.
    pub fn new(links: &Model, motors: [Motor; 2]) -> crate::Result<Self> {
        Ok(MotorPlant {
            model: links.with_motors(&motors)?,
            motors,
        })
    }
}

impl Plant<6> for MotorPlant {
    #[inline(always)]
    fn deriv(&self, x: &SVector<f64, 6>, cmd: &Vec2) -> SVector<f64, 6> {
        let xm = mechanical(x);
        let w = joint_rates(&xm);
        let tau = Vec2::new(
            self.motors[0].joint_torque(x[4]),
            self.motors[1].joint_torque(x[5]),
        );
        let acc = self.model.accel(&xm, InputKind::Joint.to_generalized(tau));
        SVector::<f64, 6>::from([
            x[1],
            acc[0],
            x[3],
            acc[1],
            self.motors[0].current_rate(x[4], cmd[0], w[0]),
            self.motors[1].current_rate(x[5], cmd[1], w[1]),
        ])
    }

    #[inline(always)]
    fn actuate(&self, x: &SVector<f64, 6>, u: Vec2, kind: InputKind) -> (Vec2, Vec2) {
        let w = joint_rates(&mechanical(x));
        let tau = InputKind::Joint.from_generalized(kind.to_generalized(u));
        let (v1, t1) = self.motors[0].voltage_for(tau[0], w[0]);
        let (v2, t2) = self.motors[1].voltage_for(tau[1], w[1]);
        let delivered = kind.from_generalized(InputKind::Joint.to_generalized(Vec2::new(t1, t2)));
        (Vec2::new(v1, v2), delivered)
    }

    fn joint_torques(&self, x: &SVector<f64, 6>, _cmd: &Vec2) -> Vec2 {
        Vec2::new(
            self.motors[0].joint_torque(x[4]),
            self.motors[1].joint_torque(x[5]),
        )
    }

    fn links(&self) -> &Model {
        &self.model
    }
}

/// The largest RK4 step that is stable for the plant's own modes at state `x` under
/// command `cmd`: the Jacobian by central differences, its eigenvalues, and for each decaying
/// one the RK4 stability boundary along its direction. Growing modes (the pendulum falling)
/// limit nothing: RK4 follows them at any step that resolves them. Infinite if no mode decays
/// or the eigenvalues cannot be computed.
pub fn max_stable_step<const N: usize, P: Plant<N>>(
    plant: &P,
    x: &SVector<f64, N>,
    cmd: &Vec2,
) -> f64 {
    let mut jac = DMatrix::<f64>::zeros(N, N);
    for j in 0..N {
        let h = 1e-6 * x[j].abs().max(1e-3);
        let mut e = SVector::<f64, N>::zeros();
        e[j] = h;
        let d = (plant.deriv(&(x + e), cmd) - plant.deriv(&(x - e), cmd)) / (2.0 * h);
        for i in 0..N {
            jac[(i, j)] = d[i];
        }
    }
    // A guard that cannot evaluate the plant must not refuse every step: without the
    // eigenvalues (a non-finite Jacobian, say) there is no limit to enforce.
    eigenvalues(&jac).map_or(f64::INFINITY, |e| rk4_step_limit(&e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_limit_exists_off_upright() {
        let m = Model::uniform_rods(0.5, 0.5, 1.0, 1.0).unwrap();
        let p = RigidPlant { model: m };
        let x = State::new(0.35, 0.0, -0.3, 0.0);
        let h = max_stable_step(&p, &x, &Vec2::zeros());
        assert!(h > 0.01 && h.is_finite(), "{h}");
    }

    #[test]
    fn step_limit_of_an_undamped_arm_far_off_upright() {
        // Issue 9: nalgebra's Schur gave up on this state's Jacobian and the guard refused
        // every dt. numpy's eigenvalues of it are +-2.93621949 +-1.03698663i; the decaying
        // pair bounds the step.
        let m = Model::uniform_rods(1.0, 0.5, 1.0, 0.7).unwrap();
        let p = RigidPlant { model: m };
        let x = State::new(-0.6, 0.0, -1.6, 0.0);
        let h = max_stable_step(&p, &x, &Vec2::zeros());
        let want = crate::integrate::rk4_step_limit(&[
            nalgebra::Complex::new(-2.93621949, 1.03698663),
            nalgebra::Complex::new(-2.93621949, -1.03698663),
        ]);
        assert!((h - want).abs() < 1e-6 * want, "{h} vs {want}");
    }

    #[test]
    fn no_eigenvalues_is_no_limit() {
        // A non-finite Jacobian (torque overflowing the state) has no eigenvalues: the
        // guard has nothing to compare dt with, and must not refuse it.
        let m = Model::uniform_rods(0.5, 0.5, 1.0, 1.0).unwrap();
        let p = RigidPlant { model: m };
        let x = State::new(0.1, 0.0, 0.0, 0.0);
        let h = max_stable_step(&p, &x, &Vec2::new(f64::MAX, 0.0));
        assert_eq!(h, f64::INFINITY);
    }
}
