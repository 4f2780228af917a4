//! Plants the closed loop integrates: the bare links driven by ideal torques, or the links
//! driven by two DC motors whose armature currents are states of their own.
//!
//! A plant turns the torque a controller wants into its own command (generalized torques,
//! or motor voltages) and says which torque that command delivers, so that saturation
//! downstream is visible to the controller's anti-windup.
//!
//! Plants are generic over the number type ([`Real`]): `f64` is one run, `Lanes<L>` is `L`
//! runs in lock-step with one set of coefficients per lane, through the same formulas.

use crate::armature::Armature;
use crate::error::{Error, Result};
use crate::fastmath::Trig;
use crate::integrate::rk4_step_limit;
use crate::lanes::Real;
use crate::model::{accel, check_mass_matrix, InputKind, Lumped, Model};
use crate::motor::{Motor, Mounting};
use crate::state_space::eigenvalues;
use nalgebra::DMatrix;

/// Which plant a run has: what sets how many runs share a lock-step group.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlantKind {
    /// The links driven by torques ([`RigidPlant`]).
    Rigid,
    /// The links driven by DC motors, with their currents as states ([`MotorPlant`]).
    Motors,
}

/// What the closed loop needs of a plant with `N` states (the first four are always
/// `[a1, a1', a2, a2']`), in number type `T`.
pub trait Plant<T: Real, const N: usize>: Copy {
    /// Whether the plant has motors (armature currents as states 4 and 5, voltages as its
    /// command): what a log and the summaries keep of them.
    const MOTORS: bool;

    /// The state derivative for the held command.
    fn deriv(&self, x: &[T; N], cmd: &[T; 2]) -> [T; N];

    /// The command that delivers input `u` (of kind `kind`) at state `x`, and the input it
    /// really delivers once limits apply (in the same kind).
    fn actuate(&self, x: &[T; N], u: [T; 2], kind: InputKind) -> ([T; 2], [T; 2]);

    /// The physical joint torques `[t1, t2]` acting at state `x` under command `cmd`.
    fn joint_torques(&self, x: &[T; N], cmd: &[T; 2]) -> [T; 2];

    /// Freezes lane `i`: no gravity, so that a lane at rest stays exactly at rest (the
    /// lock-step batch's ended lanes).
    fn park_lane(&mut self, i: usize);
}

/// Joint rates `[a1', a2' - a1']`.
#[inline(always)]
pub fn joint_rates<T: Real>(x: &[T]) -> [T; 2] {
    [x[1], x[3] - x[1]]
}

/// Generalized torques `[t1 - t2, t2]` from joint torques.
#[inline(always)]
fn generalized<T: Real>(t: [T; 2]) -> [T; 2] {
    [t[0] - t[1], t[1]]
}

/// Joint torques `[m1 + m2, m2]` from generalized torques.
#[inline(always)]
fn joint<T: Real>(m: [T; 2]) -> [T; 2] {
    [m[0] + m[1], m[1]]
}

/// `u` of kind `kind` as generalized torques.
#[inline(always)]
fn to_generalized<T: Real>(kind: InputKind, u: [T; 2]) -> [T; 2] {
    match kind {
        InputKind::Generalized => u,
        InputKind::Joint => generalized(u),
    }
}

/// Generalized torques as an input of kind `kind`.
#[inline(always)]
fn from_generalized<T: Real>(kind: InputKind, m: [T; 2]) -> [T; 2] {
    match kind {
        InputKind::Generalized => m,
        InputKind::Joint => joint(m),
    }
}

/// The links driven directly by torques. Command: the joint torques `[t1, t2]`, so that a
/// clamped joint torque is recorded exactly as clamped (a round trip through the
/// generalized torques `[t1 - t2, t2]` can move `t1` by an ulp, past its limit).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidPlant<T = f64> {
    pub links: Lumped<T>,
    /// The joint without a motor, whose torque is exactly zero (the same in every lane).
    pub passive: Option<usize>,
}

impl RigidPlant<f64> {
    pub fn new(model: &Model) -> Self {
        RigidPlant {
            links: model.lumped(),
            passive: model.actuated().passive(),
        }
    }
}

impl<T: Real> RigidPlant<T> {
    /// Lane `i` from `plant(i)` (every lane with lane 0's passive joint).
    #[inline(always)]
    pub fn from_fn<'a>(plant: impl Fn(usize) -> &'a RigidPlant) -> Self {
        RigidPlant {
            links: Lumped::from_fn(|i| &plant(i).links),
            passive: plant(0).passive,
        }
    }
}

/// `[a1'', a2'']` of links `p` at `x` under generalized torques `m`.
#[inline(always)]
fn link_accel<T: Trig>(p: &Lumped<T>, x: &[T], m: [T; 2]) -> (T, T) {
    let (sc1, sc2) = T::sin_cos_pair(x[0], x[2]);
    accel(p, sc1, sc2, x[1], x[3], m[0], m[1])
}

/// Lane `i` of `p` without gravity.
#[inline(always)]
fn park_links<T: Real>(p: &mut Lumped<T>, i: usize) {
    p.p4.set_lane(i, 0.0);
    p.p5.set_lane(i, 0.0);
}

impl<T: Trig> Plant<T, 4> for RigidPlant<T> {
    const MOTORS: bool = false;

    #[inline(always)]
    fn deriv(&self, x: &[T; 4], cmd: &[T; 2]) -> [T; 4] {
        let (a1, a2) = link_accel(&self.links, x, generalized(*cmd));
        [x[1], a1, x[3], a2]
    }

    #[inline(always)]
    fn actuate(&self, _x: &[T; 4], u: [T; 2], kind: InputKind) -> ([T; 2], [T; 2]) {
        match self.passive {
            None => match kind {
                InputKind::Joint => (u, u),
                InputKind::Generalized => (joint(u), u),
            },
            // Joint torques (the only input of an underactuated model), the passive one
            // replaced by zero whatever the controller asked.
            Some(j) => {
                let mut t = u;
                t[j] = T::splat(0.0);
                (t, t)
            }
        }
    }

    #[inline(always)]
    fn joint_torques(&self, _x: &[T; 4], cmd: &[T; 2]) -> [T; 2] {
        *cmd
    }

    #[inline(always)]
    fn park_lane(&mut self, i: usize) {
        park_links(&mut self.links, i);
    }
}

/// The links driven by DC motors at their driven joints. State `[a1, a1', a2, a2', i1, i2]`,
/// command: the two armature voltages. An underactuated model's passive joint has no motor,
/// whatever the pair says there: no rotor folded in, no torque, its current and voltage
/// exactly zero.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorPlant<T = f64> {
    /// The links with the motors' reflected inertia and friction folded in.
    pub links: Lumped<T>,
    pub motors: [Armature<T>; 2],
    /// The joint without a motor (the same in every lane).
    pub passive: Option<usize>,
}

impl MotorPlant<f64> {
    /// `links` are the bare links; the motors' reflected inertia and friction are added
    /// ([`fold_motors`]).
    pub fn new(links: &Model, motors: [Motor; 2]) -> Result<Self> {
        Ok(MotorPlant {
            links: fold_motors(links, &motors)?.lumped(),
            motors: [motors[0].armature(), motors[1].armature()],
            passive: links.actuated().passive(),
        })
    }
}

impl<T: Real> MotorPlant<T> {
    /// Lane `i` from `plant(i)` (every lane with lane 0's passive joint).
    #[inline(always)]
    pub fn from_fn<'a>(plant: impl Fn(usize) -> &'a MotorPlant) -> Self {
        MotorPlant {
            links: Lumped::from_fn(|i| &plant(i).links),
            motors: [
                Armature::from_fn(|i| plant(i).motors[0]),
                Armature::from_fn(|i| plant(i).motors[1]),
            ],
            passive: plant(0).passive,
        }
    }

    /// The motors' joint torques at currents `[x[4], x[5]]`, zero at the passive joint.
    #[inline(always)]
    fn torques(&self, x: &[T; 6]) -> [T; 2] {
        let mut tau = [
            self.motors[0].joint_torque(x[4]),
            self.motors[1].joint_torque(x[5]),
        ];
        if let Some(j) = self.passive {
            tau[j] = T::splat(0.0);
        }
        tau
    }
}

impl<T: Trig> Plant<T, 6> for MotorPlant<T> {
    const MOTORS: bool = true;

    #[inline(always)]
    fn deriv(&self, x: &[T; 6], cmd: &[T; 2]) -> [T; 6] {
        let w = joint_rates(x);
        let (a1, a2) = link_accel(&self.links, x, generalized(self.torques(x)));
        let mut di = [
            self.motors[0].current_rate(x[4], cmd[0], w[0]),
            self.motors[1].current_rate(x[5], cmd[1], w[1]),
        ];
        if let Some(j) = self.passive {
            di[j] = T::splat(0.0);
        }
        [x[1], a1, x[3], a2, di[0], di[1]]
    }

    #[inline(always)]
    fn actuate(&self, x: &[T; 6], u: [T; 2], kind: InputKind) -> ([T; 2], [T; 2]) {
        let w = joint_rates(x);
        let tau = joint(to_generalized(kind, u));
        let (v1, t1) = self.motors[0].voltage_for(tau[0], w[0]);
        let (v2, t2) = self.motors[1].voltage_for(tau[1], w[1]);
        let (mut v, mut t) = ([v1, v2], [t1, t2]);
        if let Some(j) = self.passive {
            (v[j], t[j]) = (T::splat(0.0), T::splat(0.0));
        }
        (v, from_generalized(kind, generalized(t)))
    }

    #[inline(always)]
    fn joint_torques(&self, x: &[T; 6], _cmd: &[T; 2]) -> [T; 2] {
        self.torques(x)
    }

    #[inline(always)]
    fn park_lane(&mut self, i: usize) {
        park_links(&mut self.links, i);
    }
}

/// The mass-matrix terms of two geared rotors of inertias `j = [J1, J2]` and gear ratios
/// `n = [n1, n2]`, as `(dp1, dp2, dp6)` added to the links' `p1`, `p2`, `p6`. Rotor 1 sits
/// on the ground and turns at `n1 a1'`; rotor 2 rides on link 1 and turns at
/// `a1' + s n2 (a2' - a1')` absolute (`s` from its `mounting`), so its kinetic energy
/// `J2 (a1' + s n2 (a2' - a1'))^2 / 2` gives `J2 (1 - s n2)^2` on `a1'^2`, `J2 n2^2` on
/// `a2'^2` and the cross term `J2 s n2 (1 - s n2)`. With DFKI's one `Ir` and `gr`
/// (`Opposite`): `p1 += (2 gr^2 + 2 gr + 1) Ir`, `p2 += gr^2 Ir`, `p6 = -(gr^2 + gr) Ir`.
pub fn rotor_inertia_terms(j: [f64; 2], n: [f64; 2], mounting: Mounting) -> (f64, f64, f64) {
    let s = mounting.sign();
    let carried = 1.0 - s * n[1];
    (
        j[0] * n[0] * n[0] + j[1] * carried * carried,
        j[1] * n[1] * n[1],
        j[1] * (s * n[1]) * carried,
    )
}

/// `links` with the motors of its driven joints folded in: the rotors' inertia by
/// [`rotor_inertia_terms`] (the elbow rotor rides on link 1, so it adds to link 1's inertia
/// and to the cross term, not only `J n^2` on the joint rate), the reflected rotor frictions
/// `B n^2` (on the rotor's rate relative to its stator, `n` times the joint rate) added to
/// the joint frictions; the elbow rotor turns as the elbow motor's [`Mounting`] says. An
/// underactuated model's passive joint has no motor: its entry of `motors` is checked but
/// adds nothing. Folding is the plant's job: the link model never sees an actuator.
pub fn fold_motors(links: &Model, motors: &[Motor; 2]) -> Result<Model> {
    for m in motors {
        m.validate()?;
    }
    let mut motors = *motors;
    if let Some(j) = links.actuated().passive() {
        (motors[j].j, motors[j].b) = (0.0, 0.0);
    }
    let motors = &motors;
    let (d1, d2, d6) = rotor_inertia_terms(
        [motors[0].j, motors[1].j],
        [motors[0].n, motors[1].n],
        motors[1].mounting,
    );
    let m = Model {
        p1: links.p1 + d1,
        p2: links.p2 + d2,
        p6: links.p6 + d6,
        b1: links.b1 + motors[0].reflected_friction(),
        b2: links.b2 + motors[1].reflected_friction(),
        ..*links
    };
    // Reflected terms grow as n^2 (the determinant as n^4): a gear ratio that overflows
    // one of them is named, with the ratio below which every one stays finite.
    let folded = [m.p1, m.p2, m.p6, m.p1 * m.p2, m.b1, m.b2];
    if folded.iter().any(|v| !v.is_finite()) {
        let (j, b) = (motors[0].j + motors[1].j, motors[0].b.max(motors[1].b));
        let max = f64::MAX.log2();
        let mut bound_log = (max - j.log2() - motors[0].j.max(motors[1].j).log2()) / 4.0;
        bound_log = bound_log.min((max - j.log2()) / 2.0);
        if b > 0.0 {
            bound_log = bound_log.min((max - b.log2()) / 2.0);
        }
        let n = motors[0].n.max(motors[1].n);
        return Err(Error::invalid(
            "n",
            n,
            &format!(
                "a gear ratio small enough that the reflected inertia and friction (J n^2, \
                 B n^2) and the folded mass matrix's determinant stay finite: below about \
                 {:.3e}",
                bound_log.exp2()
            ),
        ));
    }
    // Positive definite in exact arithmetic; a rotor inertia far above the links' leaves
    // it singular in floating point.
    check_mass_matrix(m.p1, m.p2, m.p3.abs() + m.p6.abs())?;
    Ok(m)
}

/// Every eigenvalue `λ` of the closed left half-plane has `|R(h λ)| <= 1` for RK4 when
/// `|h λ| <= RK4_LEFT_HALF_PLANE_RADIUS`: the stability region's boundary is nowhere closer
/// to 0 in that half-plane (the closest is about 2.6156, near arg z = 2.142; tested).
const RK4_LEFT_HALF_PLANE_RADIUS: f64 = 2.6;

/// The plant's Jacobian at `x` under `cmd` by central differences, row-major.
fn jacobian<const N: usize, P: Plant<f64, N>>(
    plant: &P,
    x: &[f64; N],
    cmd: &[f64; 2],
) -> [[f64; N]; N] {
    let mut jac = [[0.0; N]; N];
    for j in 0..N {
        let h = 1e-6 * x[j].abs().max(1e-3);
        let (mut up, mut down) = (*x, *x);
        up[j] += h;
        down[j] -= h;
        let (fu, fd) = (plant.deriv(&up, cmd), plant.deriv(&down, cmd));
        for i in 0..N {
            jac[i][j] = (fu[i] - fd[i]) / (2.0 * h);
        }
    }
    jac
}

/// The largest RK4 step that is stable for the plant's own modes at state `x` under
/// command `cmd`: the Jacobian by central differences, its eigenvalues, and for each decaying
/// one the RK4 stability boundary along its direction. Growing modes (the pendulum falling)
/// limit nothing: RK4 follows them at any step that resolves them. Infinite if no mode decays
/// or the eigenvalues cannot be computed.
pub fn max_stable_step<const N: usize, P: Plant<f64, N>>(
    plant: &P,
    x: &[f64; N],
    cmd: &[f64; 2],
) -> f64 {
    step_limit_of(&jacobian(plant, x, cmd))
}

fn step_limit_of<const N: usize>(jac: &[[f64; N]; N]) -> f64 {
    let jac = DMatrix::from_fn(N, N, |i, j| jac[i][j]);
    // A guard that cannot evaluate the plant must not refuse every step: without the
    // eigenvalues (a non-finite Jacobian, say) there is no limit to enforce.
    eigenvalues(&jac).map_or(f64::INFINITY, |e| rk4_step_limit(&e))
}

/// `None` if RK4 at step `dt` is stable for the plant's modes at `x` under `cmd`, else the
/// largest step that is ([`max_stable_step`]). Most steps pass on a norm bound of the
/// Jacobian (`|λ| <= ||J||∞`) without its eigenvalues: the check a batch makes per run.
pub fn unstable_step<const N: usize, P: Plant<f64, N>>(
    plant: &P,
    x: &[f64; N],
    cmd: &[f64; 2],
    dt: f64,
) -> Option<f64> {
    let jac = jacobian(plant, x, cmd);
    let norm = jac
        .iter()
        .map(|r| r.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    if dt * norm <= RK4_LEFT_HALF_PLANE_RADIUS {
        return None;
    }
    let limit = step_limit_of(&jac);
    (dt > limit).then_some(limit)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_limit_exists_off_upright() {
        let m = Model::uniform_rods(0.5, 0.5, 1.0, 1.0).unwrap();
        let p = RigidPlant::new(&m);
        let h = max_stable_step(&p, &[0.35, 0.0, -0.3, 0.0], &[0.0; 2]);
        assert!(h > 0.01 && h.is_finite(), "{h}");
    }

    #[test]
    fn step_limit_of_an_undamped_arm_far_off_upright() {
        // Issue 9: nalgebra's Schur gave up on this state's Jacobian and the guard refused
        // every dt. numpy's eigenvalues of it are +-2.93621949 +-1.03698663i; the decaying
        // pair bounds the step.
        let m = Model::uniform_rods(1.0, 0.5, 1.0, 0.7).unwrap();
        let p = RigidPlant::new(&m);
        let h = max_stable_step(&p, &[-0.6, 0.0, -1.6, 0.0], &[0.0; 2]);
        let want = crate::integrate::rk4_step_limit(&[
            nalgebra::Complex::new(-2.93621949, 1.03698663),
            nalgebra::Complex::new(-2.93621949, -1.03698663),
        ]);
        assert!((h - want).abs() < 1e-6 * want, "{h} vs {want}");
    }

    #[test]
    fn the_left_half_plane_radius_is_inside_the_stability_region() {
        // Along 20,000 rays of the closed left half-plane the boundary is farther than the
        // radius, and along one it comes within 1 % of it (the bound is not slack).
        let limits: Vec<f64> = (0..=20_000)
            .map(|i| {
                let theta = std::f64::consts::FRAC_PI_2 * (1.0 + i as f64 / 10_000.0);
                let z = nalgebra::Complex::new(theta.cos(), theta.sin());
                crate::integrate::rk4_step_limit(&[z])
            })
            .collect();
        let min = limits.iter().copied().fold(f64::INFINITY, f64::min);
        assert!(
            min > RK4_LEFT_HALF_PLANE_RADIUS && min < 1.01 * RK4_LEFT_HALF_PLANE_RADIUS,
            "{min}"
        );
    }

    #[test]
    fn the_norm_shortcut_agrees_with_the_eigenvalues() {
        // Either way the same steps pass: below the bound, the exact limit lets them through;
        // above the exact limit, both refuse with it.
        let m = Model::uniform_rods(0.5, 0.5, 1.0, 1.0).unwrap();
        let motors = [Motor::maxon_re25_gp32a(); 2];
        let p = MotorPlant::new(&m, motors).unwrap();
        let x = [0.3, 0.5, -0.2, 0.1, 0.0, 0.0];
        let limit = max_stable_step(&p, &x, &[0.0; 2]);
        for f in [1e-3, 0.1, 0.5, 0.99, 1.01, 2.0, 10.0] {
            let dt = f * limit;
            assert_eq!(
                unstable_step(&p, &x, &[0.0; 2], dt),
                (dt > limit).then_some(limit),
                "{f}"
            );
        }
    }

    #[test]
    fn no_eigenvalues_is_no_limit() {
        // A non-finite Jacobian (torque overflowing the state) has no eigenvalues: the
        // guard has nothing to compare dt with, and must not refuse it.
        let m = Model::uniform_rods(0.5, 0.5, 1.0, 1.0).unwrap();
        let p = RigidPlant::new(&m);
        let h = max_stable_step(&p, &[0.1, 0.0, 0.0, 0.0], &[f64::MAX, 0.0]);
        assert_eq!(h, f64::INFINITY);
    }

    #[test]
    fn rotor_terms_are_dfkis_for_opposite_mounting_and_carried_for_both() {
        // DFKI.md §2: one Ir and gr, rotor 2 at q1' - gr q2'.
        let (ir, gr) = (6.0719e-5, 6.0);
        let (d1, d2, d6) = rotor_inertia_terms([ir; 2], [gr; 2], Mounting::Opposite);
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-15 * b.abs();
        assert!(close(d1, (2.0 * gr * gr + 2.0 * gr + 1.0) * ir), "{d1}");
        assert!(close(d2, gr * gr * ir), "{d2}");
        assert!(close(d6, -(gr * gr + gr) * ir), "{d6}");
        // The same sense: rotor 2 at a1' + n (a2' - a1'), (1 - n)^2 on a1'^2.
        let (d1, _, d6) = rotor_inertia_terms([ir; 2], [gr; 2], Mounting::Same);
        assert!(close(d1, (gr * gr + (1.0 - gr) * (1.0 - gr)) * ir), "{d1}");
        assert!(close(d6, gr * (1.0 - gr) * ir), "{d6}");
    }

    #[test]
    fn a_gear_ratio_that_overflows_the_fold_is_named_with_its_bound() {
        // Folding motors: a gear ratio whose J n^2 overflows the determinant is named `n`,
        // with a bound under which the fold works.
        let arm = Model::uniform_rods(0.5, 0.5, 1.0, 1.0).unwrap();
        let mot = Motor::maxon_re25_gp32a();
        let e = fold_motors(&arm, &[mot.with_gear(1e150).unwrap(); 2]).unwrap_err();
        assert!(
            matches!(&e, Error::InvalidParameter { name, .. } if name == "n"),
            "{e}"
        );
        let Error::InvalidParameter { expected, .. } = &e else {
            unreachable!()
        };
        let tail = expected.split("below about ").nth(1).expect("a bound");
        let b: f64 = tail.split(' ').next().unwrap().parse().unwrap();
        assert!(fold_motors(&arm, &[mot.with_gear(0.9 * b).unwrap(); 2]).is_ok());
    }
}
