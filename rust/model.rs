//! The pendulum model: parameters, forward and inverse dynamics, mass matrix, energy.
//!
//! Everything reduces to five lumped coefficients and two joint frictions (DESIGN.md):
//! ```text
//! [p1    p3 c] [a1'']   [ -p3 s a2'^2 ]   [ p4 sin a1 ]
//! [p3 c  p2  ] [a2''] = [  p3 s a1'^2 ] + [ p5 sin a2 ] + Q_friction + Q_input
//! ```
//! with `c = cos(a1 - a2)`, `s = sin(a1 - a2)`, absolute angles from the upward vertical.
//! Joint 1 friction acts on `a1'`, joint 2 friction on the relative rate `a2' - a1'`: on
//! the joint rates `w1 = a1'`, `w2 = a2' - a1'`, each joint resists with
//! `F_i = b_i w_i + cf_i atan(k w_i)`, viscous plus smoothed Coulomb friction, the form of
//! DFKI's plant (`double_pendulum` @ 1e8544e, `src/python/double_pendulum/model/plant.py`,
//! `k = 100` there and here by default), and `Q_friction = [-F1 + F2, -F2]`. The Coulomb
//! term tends to `±(π/2) cf_i` at rates well above `1/k`: a Coulomb level `F_c` is
//! `cf = (2/π) F_c`.
//! The model holds no state: every function takes the state it works on.

use crate::coefficient_range::{overflow_error, range_error};
use crate::error::{check_finite, check_nonneg, Error, Result};
use crate::lanes::Real;
use nalgebra::{Matrix2, Vector2, Vector4};

/// Standard gravity, m/s^2 (the paper's value).
pub const G_STANDARD: f64 = 9.81;

/// The default sharpness `k` of the smoothed Coulomb friction `cf atan(k w)`, s/rad: DFKI's
/// constant (`double_pendulum` @ 1e8544e, `src/python/double_pendulum/model/plant.py`).
pub const CF_K_DEFAULT: f64 = 100.0;

/// A state `[a1, a1', a2, a2']` (rad, rad/s).
pub type State = Vector4<f64>;
/// A two-vector: an input, accelerations, joint rates.
pub type Vec2 = Vector2<f64>;

/// Which joints have a motor: both (the paper's arm), only the shoulder (a pendubot) or
/// only the elbow (an acrobot). An underactuated model's inputs are joint torques, one per
/// driven joint; the passive joint's torque is exactly zero.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Actuation {
    #[default]
    Both,
    Shoulder,
    Elbow,
}

impl Actuation {
    /// Parses `"both"`, `"shoulder"` or `"elbow"`.
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "both" => Ok(Actuation::Both),
            "shoulder" => Ok(Actuation::Shoulder),
            "elbow" => Ok(Actuation::Elbow),
            other => Err(Error::invalid(
                "actuated",
                format!("{other:?}"),
                "\"both\", \"shoulder\" or \"elbow\"",
            )),
        }
    }

    /// The name accepted by [`Actuation::parse`].
    pub fn name(self) -> &'static str {
        match self {
            Actuation::Both => "both",
            Actuation::Shoulder => "shoulder",
            Actuation::Elbow => "elbow",
        }
    }

    /// The driven joints' indices (0: shoulder, 1: elbow), in order.
    pub fn driven(self) -> &'static [usize] {
        match self {
            Actuation::Both => &[0, 1],
            Actuation::Shoulder => &[0],
            Actuation::Elbow => &[1],
        }
    }

    /// The joint without a motor, if any.
    pub fn passive(self) -> Option<usize> {
        match self {
            Actuation::Both => None,
            Actuation::Shoulder => Some(1),
            Actuation::Elbow => Some(0),
        }
    }

    /// The kind of this model's inputs: generalized torques when both joints are driven
    /// (the paper's convention), joint torques when one is (a generalized torque would drive
    /// the passive joint).
    pub fn inputs(self) -> InputKind {
        match self.passive() {
            None => InputKind::Generalized,
            Some(_) => InputKind::Joint,
        }
    }

    /// The input kind a caller gets for `requested`: `None` is the model's own
    /// ([`inputs`](Self::inputs)), an explicit kind is checked
    /// ([`check_input`](Self::check_input)). The one rule behind every `input=` default.
    pub fn input(self, requested: Option<InputKind>) -> Result<InputKind> {
        match requested {
            None => Ok(self.inputs()),
            Some(kind) => self.check_input(kind).map(|()| kind),
        }
    }

    /// Checks that an underactuated model is driven by joint torques (`input` names the
    /// caller's argument).
    pub fn check_input(self, kind: InputKind) -> Result<()> {
        if self.passive().is_some() && kind != InputKind::Joint {
            return Err(Error::invalid(
                "input",
                format!("{:?}", kind.name()),
                &format!(
                    "\"joint\" for a model driven at the {} only: its inputs are joint \
                     torques (generalized torques would drive the passive joint)",
                    if self == Actuation::Shoulder {
                        "shoulder"
                    } else {
                        "elbow"
                    }
                ),
            ));
        }
        Ok(())
    }
}

/// Which torques an input vector holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum InputKind {
    /// Generalized torques `[M1, M2]` acting on the absolute angles `a1`, `a2`
    /// (the paper's convention).
    #[default]
    Generalized,
    /// Physical joint torques `[t1, t2]`: `t1` between ground and link 1, `t2` between the
    /// links (motor 2 rides on link 1). `M1 = t1 - t2`, `M2 = t2`.
    Joint,
}

impl InputKind {
    /// Parses the names used in the Python API: `"generalized"` or `"joint"`.
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "generalized" => Ok(InputKind::Generalized),
            "joint" => Ok(InputKind::Joint),
            other => Err(Error::invalid(
                "input",
                format!("{other:?}"),
                "\"generalized\" or \"joint\"",
            )),
        }
    }

    /// The name accepted by [`InputKind::parse`].
    pub fn name(self) -> &'static str {
        match self {
            InputKind::Generalized => "generalized",
            InputKind::Joint => "joint",
        }
    }

    /// Generalized torques from an input of this kind.
    #[inline(always)]
    pub fn to_generalized(self, u: Vec2) -> Vec2 {
        match self {
            InputKind::Generalized => u,
            InputKind::Joint => Vec2::new(u[0] - u[1], u[1]),
        }
    }

    /// An input of this kind from generalized torques.
    #[inline(always)]
    pub fn from_generalized(self, m: Vec2) -> Vec2 {
        match self {
            InputKind::Generalized => m,
            InputKind::Joint => Vec2::new(m[0] + m[1], m[1]),
        }
    }

    /// [`to_generalized`](Self::to_generalized) of a caller's input `name`, refused when an
    /// entry is not finite or the result overflows (`[-1e308, 1e308]` has no finite
    /// `t1 - t2`): the conversion a caller asks for by name, not the one inside a step.
    pub fn to_generalized_checked(self, u: Vec2, name: &str) -> Result<Vec2> {
        checked_conversion(u, self.to_generalized(u), name)
    }

    /// [`from_generalized`](Self::from_generalized), refused as in
    /// [`to_generalized_checked`](Self::to_generalized_checked).
    pub fn from_generalized_checked(self, m: Vec2, name: &str) -> Result<Vec2> {
        checked_conversion(m, self.from_generalized(m), name)
    }

    /// `T` with `M = T u`: the input matrix of this kind is `B_generalized * T`.
    pub fn to_generalized_matrix(self) -> Matrix2<f64> {
        match self {
            InputKind::Generalized => Matrix2::identity(),
            InputKind::Joint => Matrix2::new(1.0, -1.0, 0.0, 1.0),
        }
    }
}

fn checked_conversion(input: Vec2, out: Vec2, name: &str) -> Result<Vec2> {
    check_finite(name, input.as_slice())?;
    if out.iter().all(|v| v.is_finite()) {
        Ok(out)
    } else {
        Err(Error::invalid(
            name,
            format!("[{:e}, {:e}]", input[0], input[1]),
            "torques whose converted sum or difference is finite (|value| < 1.8e308)",
        ))
    }
}

/// Which axis the inertias `I1`, `I2` of [`LinkParams`] are about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum InertiaAxis {
    /// About the link's centre of mass (Drake's `Ic1`, `Ic2`; dip's default).
    #[default]
    CentreOfMass,
    /// About the joint the link turns on (`I + m c^2`: DFKI's `I1`, `I2`). Identified robots
    /// can have a joint-axis inertia below `m c^2` (a negative inertia about the centre of
    /// mass): accepted, since only the lumped coefficients enter the dynamics.
    Joint,
}

impl InertiaAxis {
    /// Parses the names used in the Python API: `"com"` or `"joint"`.
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "com" => Ok(InertiaAxis::CentreOfMass),
            "joint" => Ok(InertiaAxis::Joint),
            other => Err(Error::invalid(
                "inertia_about",
                format!("{other:?}"),
                "\"com\" or \"joint\"",
            )),
        }
    }
}

/// Physical parameters of two rigid links (Drake's `AcrobotParams` naming, SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkParams {
    /// Mass of link 1, kg.
    pub m1: f64,
    /// Length of link 1 (pivot to joint 2), m.
    pub l1: f64,
    /// Distance from the pivot to the centre of mass of link 1, m.
    pub c1: f64,
    /// Inertia of link 1 about its centre of mass, kg m^2.
    pub i1: f64,
    /// Mass of link 2, kg.
    pub m2: f64,
    /// Length of link 2, m (enters only through `c2` and `i2`; kept for plots and kinematics).
    pub l2: f64,
    /// Distance from joint 2 to the centre of mass of link 2, m.
    pub c2: f64,
    /// Inertia of link 2 about its centre of mass, kg m^2.
    pub i2: f64,
    /// Gravitational acceleration, m/s^2.
    pub g: f64,
    /// Viscous friction of joint 1, N m s/rad.
    pub b1: f64,
    /// Viscous friction of joint 2 (on the relative rate), N m s/rad.
    pub b2: f64,
}

impl LinkParams {
    /// Two uniform rods (`c = l/2`, `I = m l^2 / 12`), no friction, standard gravity.
    pub fn uniform_rods(m1: f64, m2: f64, l1: f64, l2: f64) -> Self {
        // An overflowing inertia is reported by Model::uniform_rods under the names given here.
        LinkParams {
            m1,
            l1,
            c1: l1 / 2.0,
            i1: m1 * l1 * l1 / 12.0,
            m2,
            l2,
            c2: l2 / 2.0,
            i2: m2 * l2 * l2 / 12.0,
            g: G_STANDARD,
            b1: 0.0,
            b2: 0.0,
        }
    }

    /// Checks every field: finite and non-negative.
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [
            ("m1", self.m1),
            ("l1", self.l1),
            ("c1", self.c1),
            ("I1", self.i1),
            ("m2", self.m2),
            ("l2", self.l2),
            ("c2", self.c2),
            ("I2", self.i2),
            ("g", self.g),
            ("b1", self.b1),
            ("b2", self.b2),
        ] {
            check_nonneg(name, v)?;
        }
        Ok(())
    }
}

/// The lumped model. Cheap to copy; holds no state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Model {
    pub(crate) p1: f64,
    pub(crate) p2: f64,
    pub(crate) p3: f64,
    pub(crate) p4: f64,
    pub(crate) p5: f64,
    /// Constant off-diagonal mass term, kg m^2: `-J2 n2^2` once motors are folded in
    /// (zero for bare links). The mass matrix is `[[p1, p3 c + p6], [p3 c + p6, p2]]`.
    pub(crate) p6: f64,
    pub(crate) b1: f64,
    pub(crate) b2: f64,
    /// Coulomb friction coefficients of the joints, N m: `cf atan(k w)` on each joint rate.
    pub(crate) cf1: f64,
    pub(crate) cf2: f64,
    /// The sharpness `k` of the Coulomb term, s/rad (> 0).
    pub(crate) cf_k: f64,
    /// Link lengths for kinematics and plots, when known (`None` for raw coefficients).
    pub(crate) lengths: Option<(f64, f64)>,
    /// Which joints are driven.
    pub(crate) actuated: Actuation,
}

/// A model's coefficients as one number per coefficient: one run (`T = f64`), or one lane
/// per run ([`crate::lanes::Lanes`]) for runs in lock-step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lumped<T> {
    pub p1: T,
    pub p2: T,
    pub p3: T,
    pub p4: T,
    pub p5: T,
    pub p6: T,
    pub b1: T,
    pub b2: T,
    pub cf1: T,
    pub cf2: T,
    pub cf_k: T,
    /// Whether any lane has Coulomb friction (`cf1 + cf2 > 0`): tested once here, not in every
    /// RK4 stage.
    coulomb: bool,
}

impl<T: Real> Lumped<T> {
    /// `T` built lane by lane from the coefficients `p(lane)` (lane 0 for `f64`).
    #[inline(always)]
    pub fn from_fn<'a>(p: impl Fn(usize) -> &'a Lumped<f64>) -> Self {
        let c = |f: fn(&Lumped<f64>) -> f64| T::from_fn(|i| f(p(i)));
        let (cf1, cf2) = (c(|m| m.cf1), c(|m| m.cf2));
        Lumped {
            p1: c(|m| m.p1),
            p2: c(|m| m.p2),
            p3: c(|m| m.p3),
            p4: c(|m| m.p4),
            p5: c(|m| m.p5),
            p6: c(|m| m.p6),
            b1: c(|m| m.b1),
            b2: c(|m| m.b2),
            cf1,
            cf2,
            cf_k: c(|m| m.cf_k),
            coulomb: !(cf1 + cf2).all_le(0.0),
        }
    }
}

/// The joints' friction torques `(F1, F2)` at joint rates `(j1, j2)`: viscous plus smoothed
/// Coulomb. With `cf = 0` the Coulomb term is a zero of the sign of `j` (or NaN with it), so
/// `b j + cf atan(k j)` has the bits of `b j`: skipping it when no lane has Coulomb friction
/// changes no bit, and a lane without it in a batch with it gets its single run's bits.
#[inline(always)]
fn joint_friction<T: Real>(p: &Lumped<T>, j1: T, j2: T) -> (T, T) {
    let (v1, v2) = (p.b1 * j1, p.b2 * j2);
    if !p.coulomb {
        return (v1, v2);
    }
    let atan = crate::fastmath::atan::<T>;
    (
        v1 + p.cf1 * atan(p.cf_k * j1),
        v2 + p.cf2 * atan(p.cf_k * j2),
    )
}

/// Generalized joint-friction forces at rates `w1 = a1'`, `w2 = a2'`.
#[inline(always)]
fn friction_forces<T: Real>(p: &Lumped<T>, w1: T, w2: T) -> (T, T) {
    let (f1, f2) = joint_friction(p, w1, w2 - w1);
    // -f has the bits of the former `(-b) w`: models without Coulomb friction are unchanged.
    let (t1, t2) = (-f1, -f2);
    (t1 - t2, t2)
}

/// Coriolis/centrifugal + gravity + friction (generalized), from `sin a1`, `sin a2`,
/// `sin(a1 - a2)`.
#[inline(always)]
fn bias<T: Real>(p: &Lumped<T>, w1: T, w2: T, s1: T, s2: T, s12: T) -> (T, T) {
    let (f1, f2) = friction_forces(p, w1, w2);
    // The rate and gravity terms do not wait for `s12` (the last of the sines to arrive in
    // the simulator's RK4 stages): the chain after it is one product and one sum.
    (
        s12 * (-p.p3 * w2 * w2) + (p.p4 * s1 + f1),
        s12 * (p.p3 * w1 * w1) + (p.p5 * s2 + f2),
    )
}

/// `[a1'', a2'']` from `(sin a1, cos a1)`, `(sin a2, cos a2)`, the rates and the generalized
/// torques `(m1, m2)`: the one formula behind [`Model::accel`] and the lock-step batch.
#[inline(always)]
pub fn accel<T: Real>(
    p: &Lumped<T>,
    (s1, c1): (T, T),
    (s2, c2): (T, T),
    w1: T,
    w2: T,
    m1: T,
    m2: T,
) -> (T, T) {
    // One run's two links kept apart where they meet ([`Real::opaque`]); free for lanes.
    let (s1, c1, s2, c2) = (s1.opaque(), c1.opaque(), s2.opaque(), c2.opaque());
    // sin/cos of the difference from the two pairs: saves a third sin_cos per stage.
    let s12 = s1 * c2 - c1 * s2;
    let c12 = c1 * c2 + s1 * s2;
    let (h1, h2) = bias(p, w1, w2, s1, s2, s12);
    let (r1, r2) = ((h1 + m1).opaque(), (h2 + m2).opaque());
    let off = mass_off(p, c12);
    let inv_det = T::splat(1.0) / (p.p1 * p.p2 - off * off);
    (
        ((p.p2 * r1 - off * r2) * inv_det).opaque(),
        ((p.p1 * r2 - off * r1) * inv_det).opaque(),
    )
}

/// The mass matrix's off-diagonal entry `p3 cos(a1 - a2) + p6` from `c12 = cos(a1 - a2)`
/// (the diagonal is `p1`, `p2`).
#[inline(always)]
pub fn mass_off<T: Real>(p: &Lumped<T>, c12: T) -> T {
    p.p3 * c12 + p.p6
}

/// `(kinetic, potential)` energy, J, from `cos a1`, `cos a2`, `cos(a1 - a2)` and the rates
/// `w1 = a1'`, `w2 = a2'`: the one formula behind [`Model::energy`] and the swing-up's
/// energy shaping.
#[inline(always)]
pub fn energies<T: Real>(p: &Lumped<T>, c1: T, c2: T, c12: T, w1: T, w2: T) -> (T, T) {
    let half = T::splat(0.5);
    (
        half * p.p1 * w1 * w1 + half * p.p2 * w2 * w2 + mass_off(p, c12) * w1 * w2,
        p.p4 * c1 + p.p5 * c2,
    )
}

/// The smallest `det(M) / (p1 p2)` accepted: below it the mass matrix is numerically singular
/// and accelerations lose most of their digits.
const MIN_RELATIVE_DET: f64 = 1e-10;

/// The mass matrix `[[p1, p3 c + p6], [., p2]]` must be safely positive definite for every
/// `c` in `[-1, 1]`: with `off = |p3| + |p6|`, `1 - off^2 / (p1 p2) >= MIN_RELATIVE_DET`.
/// Scale-free: whether `p1 p2` itself is representable is [`check_det_range`]'s question,
/// asked after this one (a singular matrix is singular in any units).
pub(crate) fn check_mass_matrix(p1: f64, p2: f64, off: f64) -> Result<()> {
    // As 1 - (off/p1)(off/p2): p1 p2 itself under- or overflows for extreme units.
    let rel_det = 1.0 - (off / p1) * (off / p2);
    if rel_det.is_nan() || rel_det < MIN_RELATIVE_DET {
        return Err(Error::MassMatrixNotPositiveDefinite {
            reason: format!(
                "p1 p2 - (|p3| + |p6|)^2 = {:.6e} is not > 0 (relative {rel_det:.3e}, need >= \
                 {MIN_RELATIVE_DET:e}): with the links in line the mass matrix is singular; give \
                 link 1 some mass or inertia of its own, or link 2 inertia about its centre of \
                 mass (or, with motors, rotor inertias of a sane size)",
                p1 * p2 * rel_det
            ),
        });
    }
    Ok(())
}

/// The smallest `p1 p2` accepted: with `det(M) >= MIN_RELATIVE_DET p1 p2`, the determinant the
/// accelerations divide by is then a normal float.
const MIN_DET_SCALE: f64 = f64::MIN_POSITIVE / MIN_RELATIVE_DET;

/// `p1 p2` (the scale of the mass matrix's determinant, which the accelerations divide by)
/// must be finite and at least [`MIN_DET_SCALE`]: a well-conditioned model in units so extreme
/// that it is not cannot be simulated, and that is the coefficients' magnitude, not a singular
/// matrix.
fn check_det_range(p1: f64, p2: f64) -> Result<()> {
    let det = p1 * p2;
    if det.is_finite() && det >= MIN_DET_SCALE {
        return Ok(());
    }
    // The larger coefficient for an overflow, the smaller for an underflow.
    let p1_named = if det.is_infinite() {
        p1 >= p2
    } else {
        p1 <= p2
    };
    let (name, value, other) = if p1_named {
        ("p1", p1, p2)
    } else {
        ("p2", p2, p1)
    };
    let expected = if det.is_infinite() {
        format!(
            "a coefficient small enough that p1 p2 (the mass matrix's determinant) stays \
             finite: below about {:.3e} with the other as given",
            f64::MAX / other
        )
    } else {
        format!(
            "a coefficient large enough that p1 p2 (the mass matrix's determinant) >= \
             {MIN_DET_SCALE:.3e}: above about {:.3e} with the other as given",
            MIN_DET_SCALE / other
        )
    };
    Err(Error::invalid(name, value, &expected))
}

impl Model {
    /// A model from the lumped coefficients (kg m^2 for `p1..p3`, N m for `p4`, `p5`) and
    /// joint frictions. Rejects non-finite or negative values and a mass matrix
    /// `[[p1, p3 c], [p3 c, p2]]` that is not positive definite for every `c` in `[-1, 1]`.
    pub fn from_coefficients(
        p1: f64,
        p2: f64,
        p3: f64,
        p4: f64,
        p5: f64,
        b1: f64,
        b2: f64,
    ) -> Result<Self> {
        for (name, v) in [
            ("p1", p1),
            ("p2", p2),
            ("p4", p4),
            ("p5", p5),
            ("b1", b1),
            ("b2", b2),
        ] {
            check_nonneg(name, v)?;
        }
        if !p3.is_finite() {
            return Err(Error::invalid("p3", p3, "a finite number"));
        }
        if p1 <= 0.0 || p2 <= 0.0 {
            return Err(Error::MassMatrixNotPositiveDefinite {
                reason: format!(
                    "p1 = {p1} and p2 = {p2} must both be > 0 (a link with no inertia about its joint)"
                ),
            });
        }
        check_mass_matrix(p1, p2, p3.abs())?;
        check_det_range(p1, p2)?;
        Ok(Model {
            p1,
            p2,
            p3,
            p4,
            p5,
            p6: 0.0,
            b1,
            b2,
            cf1: 0.0,
            cf2: 0.0,
            cf_k: CF_K_DEFAULT,
            lengths: None,
            actuated: Actuation::Both,
        })
    }

    /// The same links with motors at `actuated`'s joints only.
    pub fn with_actuation(&self, actuated: Actuation) -> Model {
        Model { actuated, ..*self }
    }

    /// Which joints are driven.
    pub fn actuated(&self) -> Actuation {
        self.actuated
    }

    /// The physically derived model of two rigid links.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming a field of `p` that is not finite and `>= 0`, or,
    /// for finite fields so large that a lumped coefficient overflows (`l1 = 1e200` makes
    /// `p1 = I1 + m1 c1^2 + m2 l1^2` infinite), the field with the largest share of it, its
    /// value and the bound that keeps the coefficient finite;
    /// [`Error::MassMatrixNotPositiveDefinite`] for a (numerically) singular mass matrix.
    pub fn from_links(p: &LinkParams) -> Result<Self> {
        Model::from_links_about(p, InertiaAxis::CentreOfMass)
    }

    /// [`Model::from_links`] with the inertias `p.i1`, `p.i2` about the axis `about`. About
    /// the joints, `p1 = I1 + m2 l1^2` and `p2 = I2`: a joint-axis inertia below `m c^2`
    /// (a negative inertia about the centre of mass, as identified robots can have) is
    /// accepted as long as the mass matrix is positive definite.
    ///
    /// # Errors
    /// As [`Model::from_links`].
    pub fn from_links_about(p: &LinkParams, about: InertiaAxis) -> Result<Self> {
        p.validate()?;
        if about == InertiaAxis::Joint {
            return Model::from_valid_links(p, about, |k| {
                let (i1, i2, m2, l1, c2, g) = (
                    ("I1", p.i1, 1),
                    ("I2", p.i2, 1),
                    ("m2", p.m2, 1),
                    ("l1", p.l1, 1),
                    ("c2", p.c2, 1),
                    ("g", p.g, 1),
                );
                let l1sq = ("l1", p.l1, 2);
                match k {
                    0 => overflow_error("p1 = I1 + m2 l1^2", &[(1.0, &[i1]), (1.0, &[m2, l1sq])]),
                    1 => overflow_error("p2 = I2", &[(1.0, &[i2])]),
                    2 => overflow_error("p3 = m2 l1 c2", &[(1.0, &[m2, l1, c2])]),
                    3 => overflow_error(
                        "p4 = (m1 c1 + m2 l1) g",
                        &[
                            (1.0, &[("m1", p.m1, 1), ("c1", p.c1, 1), g]),
                            (1.0, &[m2, l1, g]),
                        ],
                    ),
                    4 => overflow_error("p5 = m2 c2 g", &[(1.0, &[m2, c2, g])]),
                    _ => range_error(
                        "p1 p2 (the mass matrix's determinant)",
                        &[(1.0, &[i1, i2]), (1.0, &[m2, l1sq, i2])],
                        (k == 6).then_some(MIN_DET_SCALE),
                    ),
                }
            });
        }
        Model::from_valid_links(p, about, |k| {
            let (i1, c1, m1, m2, l1) = (
                ("I1", p.i1, 1),
                ("c1", p.c1, 2),
                ("m1", p.m1, 1),
                ("m2", p.m2, 1),
                ("l1", p.l1, 1),
            );
            let (i2, c2, g) = (("I2", p.i2, 1), ("c2", p.c2, 1), ("g", p.g, 1));
            match k {
                0 => overflow_error(
                    "p1 = I1 + m1 c1^2 + m2 l1^2",
                    &[
                        (1.0, &[i1]),
                        (1.0, &[m1, c1]),
                        (1.0, &[m2, ("l1", p.l1, 2)]),
                    ],
                ),
                1 => overflow_error(
                    "p2 = I2 + m2 c2^2",
                    &[(1.0, &[i2]), (1.0, &[m2, ("c2", p.c2, 2)])],
                ),
                2 => overflow_error("p3 = m2 l1 c2", &[(1.0, &[m2, l1, c2])]),
                3 => overflow_error(
                    "p4 = (m1 c1 + m2 l1) g",
                    &[(1.0, &[m1, ("c1", p.c1, 1), g]), (1.0, &[m2, l1, g])],
                ),
                4 => overflow_error("p5 = m2 c2 g", &[(1.0, &[m2, c2, g])]),
                _ => {
                    // p1 p2, multiplied out: the six products of p1's and p2's terms.
                    let (m2sq, c2sq, l1sq) = (("m2", p.m2, 2), ("c2", p.c2, 2), ("l1", p.l1, 2));
                    range_error(
                        "p1 p2 (the mass matrix's determinant)",
                        &[
                            (1.0, &[i1, i2]),
                            (1.0, &[i1, m2, c2sq]),
                            (1.0, &[m1, c1, i2]),
                            (1.0, &[m1, c1, m2, c2sq]),
                            (1.0, &[m2, l1sq, i2]),
                            (1.0, &[m2sq, l1sq, c2sq]),
                        ],
                        (k == 6).then_some(MIN_DET_SCALE),
                    )
                }
            }
        })
    }

    /// [`Model::from_links`] for parameters already checked to be finite and `>= 0` (the
    /// derived `c`, `I` of [`Model::rods`] may be infinite): `blame(k)` is the error for a
    /// lumped coefficient `p{k+1}` that overflowed (`k < 5`) or for `p1 p2` that over- (5) or
    /// underflowed (6), naming the caller's argument.
    fn from_valid_links(
        p: &LinkParams,
        about: InertiaAxis,
        blame: impl Fn(usize) -> Error,
    ) -> Result<Self> {
        // The links' own inertia about their joints.
        let (j1, j2) = match about {
            InertiaAxis::CentreOfMass => (p.i1 + p.m1 * p.c1 * p.c1, p.i2 + p.m2 * p.c2 * p.c2),
            InertiaAxis::Joint => (p.i1, p.i2),
        };
        let coefficients = [
            j1 + p.m2 * p.l1 * p.l1,
            j2,
            p.m2 * p.l1 * p.c2,
            (p.m1 * p.c1 + p.m2 * p.l1) * p.g,
            p.m2 * p.c2 * p.g,
        ];
        if let Some(k) = coefficients.iter().position(|v| !v.is_finite()) {
            return Err(blame(k));
        }
        let [p1, p2, p3, p4, p5] = coefficients;
        if p1 > 0.0 && p2 > 0.0 {
            check_mass_matrix(p1, p2, p3.abs())?;
        }
        // blame(5): p1 p2 overflows; blame(6): it underflows (p1, p2 > 0 but tiny).
        let det = p1 * p2;
        if det.is_infinite() {
            return Err(blame(5));
        }
        if p1 > 0.0 && p2 > 0.0 && det < MIN_DET_SCALE {
            return Err(blame(6));
        }
        let mut m = Model::from_coefficients(p1, p2, p3, p4, p5, p.b1, p.b2)?;
        m.lengths = Some((p.l1, p.l2));
        Ok(m)
    }

    /// Two uniform rods, physically derived (the default model), standard gravity.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `m1`, `m2`, `l1` or `l2`: not finite and `>= 0`, or
    /// so large that a derived inertia or coefficient overflows (then with the bound);
    /// [`Error::MassMatrixNotPositiveDefinite`] for a singular mass matrix (`m1 = m2 = 0`).
    pub fn uniform_rods(m1: f64, m2: f64, l1: f64, l2: f64) -> Result<Self> {
        Model::rods(m1, m2, l1, l2, G_STANDARD, 0.0, 0.0)
    }

    /// [`Model::uniform_rods`] with gravity and joint frictions (the Python constructor):
    /// every error names one of these seven arguments.
    pub(crate) fn rods(
        m1: f64,
        m2: f64,
        l1: f64,
        l2: f64,
        g: f64,
        b1: f64,
        b2: f64,
    ) -> Result<Self> {
        for (name, v) in [
            ("m1", m1),
            ("m2", m2),
            ("l1", l1),
            ("l2", l2),
            ("g", g),
            ("b1", b1),
            ("b2", b2),
        ] {
            check_nonneg(name, v)?;
        }
        let p = LinkParams {
            g,
            b1,
            b2,
            ..LinkParams::uniform_rods(m1, m2, l1, l2)
        };
        // In the caller's terms: I1 + m1 c1^2 = m1 l1^2 / 3, I2 + m2 c2^2 = m2 l2^2 / 3 (an
        // infinite I = m l^2 / 12 makes its coefficient infinite, so it is caught here too).
        let (m1, m2, g) = (("m1", m1, 1), ("m2", m2, 1), ("g", g, 1));
        let (l1, l2, l1sq, l2sq) = (("l1", l1, 1), ("l2", l2, 1), ("l1", l1, 2), ("l2", l2, 2));
        Model::from_valid_links(&p, InertiaAxis::CentreOfMass, |k| match k {
            0 => overflow_error(
                "p1 = m1 l1^2 / 3 + m2 l1^2",
                &[(1.0 / 3.0, &[m1, l1sq]), (1.0, &[m2, l1sq])],
            ),
            1 => overflow_error("p2 = m2 l2^2 / 3", &[(1.0 / 3.0, &[m2, l2sq])]),
            2 => overflow_error("p3 = m2 l1 l2 / 2", &[(0.5, &[m2, l1, l2])]),
            3 => overflow_error(
                "p4 = (m1 / 2 + m2) l1 g",
                &[(0.5, &[m1, l1, g]), (1.0, &[m2, l1, g])],
            ),
            4 => overflow_error("p5 = m2 l2 g / 2", &[(0.5, &[m2, l2, g])]),
            _ => range_error(
                "p1 p2 = (m1 / 3 + m2) l1^2 m2 l2^2 / 3 (the mass matrix's determinant)",
                &[
                    (1.0 / 9.0, &[m1, m2, l1sq, l2sq]),
                    (1.0 / 3.0, &[("m2", m2.1, 2), l1sq, l2sq]),
                ],
                (k == 6).then_some(MIN_DET_SCALE),
            ),
        })
    }

    /// The source paper's model: uniform rods `m1 = m2 = 0.5 kg`, `l1 = l2 = 1 m`,
    /// `g = 9.81`, with the paper's mass matrix `[[(m1+m2) l1^2/3, m2 l1 l2/3], [., m2 l2^2/3]]`.
    /// Its gravity terms are physical; its inertia terms are not (PAPER.md, known
    /// discrepancy): it reproduces the printed `A`, `B`, poles and `K` exactly.
    pub fn paper() -> Self {
        let (m1, m2, l1, l2, g) = (0.5, 0.5, 1.0, 1.0, G_STANDARD);
        let mut m = Model::from_coefficients(
            (m1 + m2) * l1 * l1 / 3.0,
            m2 * l2 * l2 / 3.0,
            m2 * l1 * l2 / 3.0,
            (m1 * l1 / 2.0 + m2 * l1) * g,
            m2 * l2 / 2.0 * g,
            0.0,
            0.0,
        )
        .expect("the paper preset is valid");
        m.lengths = Some((l1, l2));
        m
    }

    /// `[p1, p2, p3, p4, p5]`.
    pub fn coefficients(&self) -> [f64; 5] {
        [self.p1, self.p2, self.p3, self.p4, self.p5]
    }

    /// `[b1, b2]`, joint viscous frictions.
    pub fn friction(&self) -> [f64; 2] {
        [self.b1, self.b2]
    }

    /// `[cf1, cf2]`, the joints' Coulomb friction coefficients, N m (the friction tends to
    /// `(π/2) cf` at high rates).
    pub fn coulomb(&self) -> [f64; 2] {
        [self.cf1, self.cf2]
    }

    /// The sharpness `k` of the smoothed Coulomb friction `cf atan(k w)`, s/rad.
    pub fn cf_k(&self) -> f64 {
        self.cf_k
    }

    /// Link lengths `(l1, l2)` when the model was built from links.
    pub fn lengths(&self) -> Option<(f64, f64)> {
        self.lengths
    }

    /// A copy with other joint frictions.
    pub fn with_friction(&self, b1: f64, b2: f64) -> Result<Self> {
        check_nonneg("b1", b1)?;
        check_nonneg("b2", b2)?;
        Ok(Model { b1, b2, ..*self })
    }

    /// A copy with other Coulomb frictions: `cf1`, `cf2` (N m, `>= 0`) in
    /// `cf atan(cf_k w)` on the joint rates, `cf_k` (s/rad, `> 0`; DFKI's is
    /// [`CF_K_DEFAULT`]). The friction tends to `(π/2) cf` well above `w = 1/cf_k`, and its
    /// slope at rest is `cf cf_k` (what [`crate::linearize`] sees there).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `cf1` or `cf2` if not finite and `>= 0`, `cf_k` if
    /// not finite and `> 0`.
    pub fn with_coulomb(&self, cf1: f64, cf2: f64, cf_k: f64) -> Result<Self> {
        check_nonneg("cf1", cf1)?;
        check_nonneg("cf2", cf2)?;
        if !(cf_k.is_finite() && cf_k > 0.0) {
            return Err(Error::invalid("cf_k", cf_k, "a finite number > 0 (s/rad)"));
        }
        Ok(Model {
            cf1,
            cf2,
            cf_k,
            ..*self
        })
    }

    /// The length of [`Model::params`].
    pub const PARAMS: usize = 11;

    /// The model as [`Model::PARAMS`] numbers `[p1, p2, p3, p4, p5, b1, b2, p6, cf1, cf2,
    /// cf_k]` (`p6`: the constant off-diagonal mass term, nonzero once motors are folded in;
    /// `cf1, cf2, cf_k`: the Coulomb friction), for shipping it to other processes;
    /// [`Model::from_params`] rebuilds it exactly (without its link lengths, which the
    /// dynamics do not use).
    pub fn params(&self) -> [f64; Model::PARAMS] {
        [
            self.p1, self.p2, self.p3, self.p4, self.p5, self.b1, self.b2, self.p6, self.cf1,
            self.cf2, self.cf_k,
        ]
    }

    /// The model of [`Model::params`], validated as [`Model::from_coefficients`] and
    /// [`Model::with_coulomb`] validate, with the mass matrix `[[p1, p3 c + p6], [p3 c + p6,
    /// p2]]` checked by the same rule.
    pub fn from_params(p: &[f64; Model::PARAMS]) -> Result<Self> {
        let [p1, p2, p3, p4, p5, b1, b2, p6, cf1, cf2, cf_k] = *p;
        // In the order of the numbers: the first bad one is named.
        let m = Model::from_coefficients(p1, p2, p3, p4, p5, b1, b2)?;
        if !p6.is_finite() {
            return Err(Error::invalid("p6", p6, "a finite number"));
        }
        let mut m = m.with_coulomb(cf1, cf2, cf_k)?;
        check_mass_matrix(p1, p2, p3.abs() + p6.abs())?;
        m.p6 = p6;
        Ok(m)
    }

    /// The constant off-diagonal mass term (nonzero only with motors folded in).
    pub fn p6(&self) -> f64 {
        self.p6
    }

    /// The mass matrix at angles `a1`, `a2`.
    pub fn mass_matrix(&self, a1: f64, a2: f64) -> Matrix2<f64> {
        let off = self.p3 * (a1 - a2).cos() + self.p6;
        Matrix2::new(self.p1, off, off, self.p2)
    }

    /// The coefficients as numbers of type `T` (every lane the same).
    #[inline(always)]
    pub fn lumped<T: Real>(&self) -> Lumped<T> {
        let m = Lumped {
            p1: self.p1,
            p2: self.p2,
            p3: self.p3,
            p4: self.p4,
            p5: self.p5,
            p6: self.p6,
            b1: self.b1,
            b2: self.b2,
            cf1: self.cf1,
            cf2: self.cf2,
            cf_k: self.cf_k,
            coulomb: !(self.cf1 + self.cf2).all_le(0.0),
        };
        Lumped::from_fn(|_| &m)
    }

    /// Right-hand side `h(x) = Coriolis/centrifugal + gravity + friction` (generalized),
    /// from precomputed `sin a1`, `sin a2`, `sin(a1-a2)`.
    #[inline(always)]
    fn bias(&self, x: &State, s1: f64, s2: f64, s12: f64) -> Vec2 {
        let (h1, h2) = bias(&self.lumped(), x[1], x[3], s1, s2, s12);
        Vec2::new(h1, h2)
    }

    /// Angular accelerations `[a1'', a2'']` for state `x` and generalized torques `m`.
    ///
    /// This is the hot path of the simulator: two sine/cosine pairs, a 2x2 solve by
    /// Cramer's rule, no allocation. It is **unchecked** for speed: a non-finite `x` or `m`,
    /// or a finite state so extreme that a term overflows (a rate of 1e200 squared), gives
    /// inf or NaN. [`Model::accel_checked`] is the same formula with an error path.
    #[inline(always)]
    pub fn accel(&self, x: &State, m: Vec2) -> Vec2 {
        // The crate's own sine/cosine (within 1 ulp of std, the same bits on every machine).
        // Both angles in one 2-lane vector: half the polynomial instructions of two calls.
        let (s, c) = crate::fastmath::sin_cos_lanes(crate::lanes::Lanes::new([x[0], x[2]]));
        let (sc1, sc2) = ((s.0[0], c.0[0]), (s.0[1], c.0[1]));
        let (a1, a2) = accel(&self.lumped(), sc1, sc2, x[1], x[3], m[0], m[1]);
        Vec2::new(a1, a2)
    }

    /// [`Model::accel`] with its arguments and result checked: the same bits where it is
    /// finite, else an error.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `x[i]` or `m[i]` if it is not finite; naming `x`
    /// if the accelerations overflow at this state even without input, else `m` (the
    /// torques alone overflow them).
    pub fn accel_checked(&self, x: &State, m: Vec2) -> Result<Vec2> {
        self.accel_or_blame(x, m, "m", m)
    }

    /// Accelerations for an input of the given kind.
    ///
    /// # Errors
    /// As [`Model::accel_checked`], with the input named `u` (joint torques whose difference
    /// `t1 - t2` overflows are blamed on `u` too).
    pub fn accel_with(&self, x: &State, u: Vec2, kind: InputKind) -> Result<Vec2> {
        self.accel_or_blame(x, kind.to_generalized(u), "u", u)
    }

    /// `accel(x, m)` checked; `given` (named `input`) is the caller's input that `m` came from.
    fn accel_or_blame(&self, x: &State, m: Vec2, input: &str, given: Vec2) -> Result<Vec2> {
        check_finite("x", x.as_slice())?;
        check_finite(input, given.as_slice())?;
        let a = self.accel(x, m);
        if all_finite(a.as_slice()) {
            return Ok(a);
        }
        Err(if all_finite(self.accel(x, Vec2::zeros()).as_slice()) {
            Error::invalid(
                input,
                format!("{:?}", given.as_slice()),
                "an input whose accelerations at this state are finite (these overflow)",
            )
        } else {
            blame_state(
                x,
                "a state at which the accelerations are finite (these overflow)",
            )
        })
    }

    /// The state derivative `x' = f(x, m)` for generalized torques `m`: the simulator's hot
    /// path, unchecked like [`Model::accel`].
    #[inline(always)]
    pub fn deriv(&self, x: &State, m: Vec2) -> State {
        let a = self.accel(x, m);
        State::new(x[1], a[0], x[3], a[1])
    }

    /// Inverse dynamics: the input of kind `kind` that produces accelerations `acc` at `x`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `x[i]` or `acc[i]` if it is not finite; naming `x`
    /// if the input overflows even for zero accelerations (the rate and gravity terms), else
    /// `acc`.
    pub fn inverse_dynamics(&self, x: &State, acc: Vec2, kind: InputKind) -> Result<Vec2> {
        check_finite("x", x.as_slice())?;
        check_finite("acc", acc.as_slice())?;
        let u = self.inverse_dynamics_unchecked(x, acc, kind);
        if all_finite(u.as_slice()) {
            return Ok(u);
        }
        let at_rest = self.inverse_dynamics_unchecked(x, Vec2::zeros(), kind);
        Err(if all_finite(at_rest.as_slice()) {
            Error::invalid(
                "acc",
                format!("{:?}", acc.as_slice()),
                "accelerations whose input at this state is finite (it overflows)",
            )
        } else {
            blame_state(x, "a state at which the input is finite (it overflows)")
        })
    }

    fn inverse_dynamics_unchecked(&self, x: &State, acc: Vec2, kind: InputKind) -> Vec2 {
        let (s1, s2, s12) = (x[0].sin(), x[2].sin(), (x[0] - x[2]).sin());
        let m = self.mass_matrix(x[0], x[2]) * acc - self.bias(x, s1, s2, s12);
        kind.from_generalized(m)
    }

    /// The input of kind `kind` that holds the pendulum at rest at angles `(a1, a2)`.
    pub fn gravity_input(&self, a1: f64, a2: f64, kind: InputKind) -> Vec2 {
        // `+ 0.0` turns the -0.0 of the upright posture into 0.0.
        kind.from_generalized(Vec2::new(
            -self.p4 * a1.sin() + 0.0,
            -self.p5 * a2.sin() + 0.0,
        ))
    }

    /// Kinetic energy, J.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `x[i]` if it is not finite, or `x` if the rates are
    /// so large that the energy overflows.
    pub fn kinetic_energy(&self, x: &State) -> Result<f64> {
        check_finite("x", x.as_slice())?;
        finite_or_blame(self.kinetic_unchecked(x), x, "kinetic energy")
    }

    /// Potential energy, J, zero with both centres of mass at the pivot height.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `x[i]` if it is not finite, or `x` if the energy
    /// overflows there (`p4 cos a1 + p5 cos a2` beyond f64, possible only for `p4`, `p5`
    /// near `f64::MAX`).
    pub fn potential_energy(&self, x: &State) -> Result<f64> {
        check_finite("x", x.as_slice())?;
        finite_or_blame(self.potential_unchecked(x), x, "potential energy")
    }

    /// Total energy (kinetic + potential), J: **unchecked** (inf or NaN where the energy
    /// overflows or `x` is not finite), a quick diagnostic for the simulator's own tests.
    /// [`Model::energy_checked`] has the error path.
    pub fn energy(&self, x: &State) -> f64 {
        self.kinetic_unchecked(x) + self.potential_unchecked(x)
    }

    /// [`Model::energy`] checked: the same value where it is finite.
    ///
    /// # Errors
    /// As [`Model::kinetic_energy`] and [`Model::potential_energy`], and naming `x` if
    /// their sum overflows.
    pub fn energy_checked(&self, x: &State) -> Result<f64> {
        let e = self.kinetic_energy(x)? + self.potential_energy(x)?;
        finite_or_blame(e, x, "energy")
    }

    fn kinetic_unchecked(&self, x: &State) -> f64 {
        let c12 = (x[0] - x[2]).cos();
        energies(&self.lumped(), 0.0, 0.0, c12, x[1], x[3]).0
    }

    fn potential_unchecked(&self, x: &State) -> f64 {
        energies(&self.lumped(), x[0].cos(), x[2].cos(), 0.0, 0.0, 0.0).1
    }

    /// Power that friction removes from the links, W: `F1 w1 + F2 w2` on the joint rates,
    /// `>= 0` at every state (`b w^2 >= 0`, and `atan(k w)` has the sign of `w`). A joint
    /// without friction adds exactly 0 at any finite rate.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `x[i]` if it is not finite, or `x` if the rates are
    /// so large that the power overflows.
    pub fn friction_power(&self, x: &State) -> Result<f64> {
        check_finite("x", x.as_slice())?;
        let (w1, w2) = (x[1], x[3]);
        // `0 * inf` would be NaN where the relative rate w2 - w1 overflows.
        let viscous = |b: f64, w: f64| if b == 0.0 { 0.0 } else { b * w * w };
        let coulomb = |cf: f64, w: f64| {
            if cf == 0.0 {
                0.0
            } else {
                cf * crate::fastmath::atan(self.cf_k * w) * w
            }
        };
        let (j1, j2) = (w1, w2 - w1);
        let p = (viscous(self.b1, j1) + viscous(self.b2, j2))
            + (coulomb(self.cf1, j1) + coulomb(self.cf2, j2));
        finite_or_blame(p, x, "friction power")
    }

    /// The slopes `dF_i/dw_i` of the joints' friction at joint rates `(j1, j2)`:
    /// `b + cf k / (1 + (k w)^2)`, `b + cf k` at rest.
    pub(crate) fn friction_slopes(&self, j1: f64, j2: f64) -> (f64, f64) {
        let slope = |b: f64, cf: f64, j: f64| {
            if cf == 0.0 {
                b
            } else {
                let kj = self.cf_k * j;
                b + cf * self.cf_k / (1.0 + kj * kj)
            }
        };
        (slope(self.b1, self.cf1, j1), slope(self.b2, self.cf2, j2))
    }
}

fn all_finite(v: &[f64]) -> bool {
    v.iter().all(|v| v.is_finite())
}

/// An [`Error::InvalidParameter`] naming the state `x` (shown whole).
fn blame_state(x: &State, expected: &str) -> Error {
    Error::invalid("x", format!("{:?}", x.as_slice()), expected)
}

/// `v`, or an error naming `x` when the `what` computed from it overflowed.
fn finite_or_blame(v: f64, x: &State, what: &str) -> Result<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(blame_state(
            x,
            &format!("a state at which the {what} is finite (it overflows)"),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inputs_default_to_the_models_own_and_explicit_ones_are_checked() {
        use Actuation::*;
        assert_eq!(Both.input(None).unwrap(), InputKind::Generalized);
        for a in [Shoulder, Elbow] {
            assert_eq!(a.input(None).unwrap(), InputKind::Joint);
            assert_eq!(a.input(Some(InputKind::Joint)).unwrap(), InputKind::Joint);
            let e = a.input(Some(InputKind::Generalized)).unwrap_err();
            assert!(
                matches!(&e, Error::InvalidParameter { name, .. } if name == "input"),
                "{e}"
            );
        }
        for k in [InputKind::Generalized, InputKind::Joint] {
            assert_eq!(Both.input(Some(k)).unwrap(), k);
        }
    }

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*seed >> 11) as f64) / ((1u64 << 53) as f64)
    }

    #[test]
    fn paper_coefficients_give_the_printed_input_matrix() {
        let m = Model::paper();
        let minv = m.mass_matrix(0.0, 0.0).try_inverse().unwrap();
        let want = Matrix2::new(6.0, -6.0, -6.0, 12.0);
        assert!((minv - want).abs().max() < 1e-12, "{minv}");
    }

    #[test]
    fn inverse_dynamics_inverts_forward_dynamics() {
        let m = Model::uniform_rods(0.7, 0.3, 1.2, 0.8)
            .unwrap()
            .with_friction(0.1, 0.05)
            .unwrap();
        let mut seed = 7;
        for _ in 0..100 {
            let x = State::from_fn(|_, _| 4.0 * lcg(&mut seed) - 2.0);
            let u = Vec2::new(lcg(&mut seed) - 0.5, lcg(&mut seed) - 0.5);
            for kind in [InputKind::Generalized, InputKind::Joint] {
                let acc = m.accel_with(&x, u, kind).unwrap();
                let back = m.inverse_dynamics(&x, acc, kind).unwrap();
                assert!((back - u).abs().max() < 1e-12, "{kind:?}: {back} vs {u}");
            }
        }
    }

    #[test]
    fn gravity_input_holds_the_pendulum_still() {
        let m = Model::uniform_rods(0.5, 0.5, 1.0, 1.0).unwrap();
        for kind in [InputKind::Generalized, InputKind::Joint] {
            let u = m.gravity_input(0.3, -0.2, kind);
            let x = State::new(0.3, 0.0, -0.2, 0.0);
            assert!(m.accel_with(&x, u, kind).unwrap().abs().max() < 1e-14);
        }
    }

    #[test]
    fn invalid_parameters_are_named() {
        let mut p = LinkParams::uniform_rods(0.5, 0.5, 1.0, 1.0);
        p.m2 = -1.0;
        match Model::from_links(&p) {
            Err(Error::InvalidParameter { name, .. }) => assert_eq!(name, "m2"),
            other => panic!("{other:?}"),
        }
        p.m2 = 0.5;
        p.i1 = f64::NAN;
        match Model::from_links(&p) {
            Err(Error::InvalidParameter { name, .. }) => assert_eq!(name, "I1"),
            other => panic!("{other:?}"),
        }
        // Point masses at the tips of massless link 1 plus link 2: singular mass matrix.
        let p = LinkParams {
            m1: 0.0,
            i1: 0.0,
            i2: 0.0,
            ..LinkParams::uniform_rods(0.5, 0.5, 1.0, 1.0)
        };
        assert!(matches!(
            Model::from_links(&p),
            Err(Error::MassMatrixNotPositiveDefinite { .. })
        ));
        assert!(matches!(
            Model::from_coefficients(1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0),
            Err(Error::MassMatrixNotPositiveDefinite { .. })
        ));
    }

    /// The bound an overflow error states, parsed back from its message.
    /// The upper bound an error states ("below about B").
    fn stated_bound(e: &Error) -> f64 {
        bound_after(e, "below about ")
    }

    /// The number an error's expectation states after `phrase`.
    fn bound_after(e: &Error, phrase: &str) -> f64 {
        let Error::InvalidParameter { expected, .. } = e else {
            panic!("{e}")
        };
        let tail = expected.split(phrase).nth(1).expect("a bound");
        tail.split(' ').next().unwrap().parse().unwrap()
    }

    #[test]
    fn overflowing_coefficients_name_the_argument_and_a_correct_bound() {
        // uniform_rods: the inertia m1 l1^2 / 12 (and p1) overflow; l1 is named, not I1 or p1.
        let e = Model::uniform_rods(0.5, 0.5, 1e200, 1.0).unwrap_err();
        assert!(
            matches!(&e, Error::InvalidParameter { name, value, .. } if name == "l1" && value == "1e200"),
            "{e}"
        );
        let b = stated_bound(&e);
        let r = Model::uniform_rods(0.5, 0.5, 0.999 * b, 1.0);
        assert!(r.is_ok(), "{b:e}: {r:?}");
        assert!(Model::uniform_rods(0.5, 0.5, 1.001 * b, 1.0).is_err());
        // A huge mass is named when it has the larger share; the frictions and g of rods too.
        let e = Model::rods(1e300, 0.5, 1e10, 1.0, 9.81, 0.0, 0.0).unwrap_err();
        assert!(
            matches!(&e, Error::InvalidParameter { name, .. } if name == "m1"),
            "{e}"
        );
        let e = Model::rods(5.0, 5.0, 1.0, 1.0, 1e308, 0.0, 0.0).unwrap_err();
        assert!(
            matches!(&e, Error::InvalidParameter { name, .. } if name == "g"),
            "{e}"
        );
        let b = stated_bound(&e);
        assert!(Model::rods(5.0, 5.0, 1.0, 1.0, 0.999 * b, 0.0, 0.0).is_ok());
        // from_links: l1 = 1e200 overflows p1 = I1 + m1 c1^2 + m2 l1^2 through m2 l1^2.
        let p = LinkParams {
            l1: 1e200,
            ..LinkParams::uniform_rods(0.5, 0.5, 1.0, 1.0)
        };
        let e = Model::from_links(&p).unwrap_err();
        assert!(
            matches!(&e, Error::InvalidParameter { name, .. } if name == "l1"),
            "{e}"
        );
        let b = stated_bound(&e);
        for (l1, ok) in [(0.999 * b, true), (1.001 * b, false)] {
            assert_eq!(
                Model::from_links(&LinkParams { l1, ..p }).is_ok(),
                ok,
                "l1 = {l1:e}"
            );
        }
        // A sum of finite terms that overflows: I1 near f64::MAX plus m1 c1^2.
        let p = LinkParams {
            i1: 1.5e308,
            c1: 1e154,
            ..LinkParams::uniform_rods(0.5, 0.5, 1.0, 1.0)
        };
        let e = Model::from_links(&p).unwrap_err();
        assert!(
            matches!(&e, Error::InvalidParameter { name, .. } if name == "I1"),
            "{e}"
        );
    }

    #[test]
    fn a_determinant_out_of_range_names_the_argument_not_a_singular_matrix() {
        // Well-conditioned (det / (p1 p2) = 1) but p1 p2 beyond f64: the magnitude is named.
        let e = Model::from_coefficients(1e200, 1e200, 0.0, 1e200, 1e200, 0.0, 0.0).unwrap_err();
        assert!(
            matches!(&e, Error::InvalidParameter { name, .. } if name == "p1"),
            "{e}"
        );
        let b = stated_bound(&e);
        assert!(Model::from_coefficients(0.999 * b, 1e200, 0.0, 1.0, 1.0, 0.0, 0.0).is_ok());
        let e = Model::from_coefficients(1e-200, 1e-200, 0.0, 1.0, 1.0, 0.0, 0.0).unwrap_err();
        assert!(
            matches!(&e, Error::InvalidParameter { name, expected, .. }
                if name == "p1" && expected.contains("above about")),
            "{e}"
        );
        // uniform_rods: p1 p2 = (m1/3 + m2) l1^2 m2 l2^2 / 3 overflows through the masses.
        let e = Model::uniform_rods(1e160, 1e160, 1.0, 1.0).unwrap_err();
        assert!(
            matches!(&e, Error::InvalidParameter { name, .. } if name == "m1" || name == "m2"),
            "{e}"
        );
        let Error::InvalidParameter { name, .. } = &e else {
            unreachable!()
        };
        let b = stated_bound(&e);
        let with = |v: f64| {
            if name == "m1" {
                Model::uniform_rods(v, 1e160, 1.0, 1.0)
            } else {
                Model::uniform_rods(1e160, v, 1.0, 1.0)
            }
        };
        assert!(with(0.999 * b).is_ok(), "{e}");
        assert!(with(1.001 * b).is_err());
        // ... and underflows through them: named with the bound above which it works.
        let e = Model::uniform_rods(1e-160, 1e-160, 1.0, 1.0).unwrap_err();
        let Error::InvalidParameter { name, .. } = &e else {
            panic!("{e}")
        };
        assert!(name == "m1" || name == "m2", "{e}");
        let b = bound_after(&e, "above about ");
        let with = |v: f64| {
            if name == "m1" {
                Model::uniform_rods(v, 1e-160, 1.0, 1.0)
            } else {
                Model::uniform_rods(1e-160, v, 1.0, 1.0)
            }
        };
        assert!(with(1.001 * b).is_ok(), "{e}");
        assert!(with(0.999 * b).is_err());
        // from_links: p1 = 5e199 (through m2 l1^2) and p2 = 1e150 (I2), each finite.
        let p = LinkParams {
            l1: 1e100,
            i2: 1e150,
            ..LinkParams::uniform_rods(0.5, 0.5, 1.0, 1.0)
        };
        let e = Model::from_links(&p).unwrap_err();
        assert!(
            matches!(&e, Error::InvalidParameter { name, .. } if name == "l1"),
            "{e}"
        );
        let b = stated_bound(&e);
        assert!(Model::from_links(&LinkParams { l1: 0.999 * b, ..p }).is_ok());
    }

    #[test]
    fn energy_rate_equals_input_power_minus_friction() {
        let m = Model::uniform_rods(0.5, 0.8, 1.0, 0.6)
            .unwrap()
            .with_friction(0.2, 0.1)
            .unwrap();
        let x = State::new(0.4, 1.3, -0.7, -0.4);
        let u = Vec2::new(0.3, -0.2);
        let dx = m.deriv(&x, u);
        let h = 1e-6;
        let de = (m.energy(&(x + dx * h)) - m.energy(&(x - dx * h))) / (2.0 * h);
        let power = u[0] * x[1] + u[1] * x[3] - m.friction_power(&x).unwrap();
        assert!((de - power).abs() < 1e-7, "{de} vs {power}");
    }

    fn coulomb_arm() -> Model {
        Model::uniform_rods(0.5, 0.8, 1.0, 0.6)
            .unwrap()
            .with_friction(0.2, 0.1)
            .unwrap()
            .with_coulomb(0.093, 0.14, CF_K_DEFAULT)
            .unwrap()
    }

    #[test]
    fn energy_rate_with_coulomb_friction_equals_input_power_minus_friction() {
        let m = coulomb_arm();
        // Rates on both sides of the smoothing's knee (|k w| from 0.5 to 100).
        for x in [
            State::new(0.4, 1.3, -0.7, -0.4),
            State::new(-0.2, 0.005, 0.3, 0.012),
        ] {
            let u = Vec2::new(0.3, -0.2);
            let dx = m.deriv(&x, u);
            let h = 1e-6;
            let de = (m.energy(&(x + dx * h)) - m.energy(&(x - dx * h))) / (2.0 * h);
            let power = u[0] * x[1] + u[1] * x[3] - m.friction_power(&x).unwrap();
            assert!((de - power).abs() < 1e-7, "{x}: {de} vs {power}");
        }
    }

    #[test]
    fn coulomb_friction_power_is_never_negative() {
        let m = coulomb_arm().with_friction(0.0, 0.0).unwrap();
        let mut seed = 11;
        for i in 0..10_000 {
            let scale = [1e-4, 1e-2, 1.0, 1e3][i % 4];
            let x = State::from_fn(|_, _| scale * (2.0 * lcg(&mut seed) - 1.0));
            let p = m.friction_power(&x).unwrap();
            assert!(p >= 0.0, "{x}: {p}");
        }
        // The level tends to (π/2) cf: at w = 1e4 rad/s, k w = 1e6.
        let w = 1e4;
        let p = m.friction_power(&State::new(0.0, w, 0.0, w)).unwrap();
        let level = p / w;
        assert!(
            (level - 0.093 * std::f64::consts::FRAC_PI_2).abs() < 1e-7,
            "{level}"
        );
    }

    #[test]
    fn coulomb_parameters_are_checked_by_name() {
        let m = Model::paper();
        for (cf1, cf2, k, name) in [
            (-0.1, 0.0, 100.0, "cf1"),
            (0.0, f64::NAN, 100.0, "cf2"),
            (0.1, 0.1, 0.0, "cf_k"),
            (0.1, 0.1, f64::INFINITY, "cf_k"),
        ] {
            let e = m.with_coulomb(cf1, cf2, k).unwrap_err();
            assert!(
                matches!(&e, Error::InvalidParameter { name: n, .. } if n == name),
                "{e}"
            );
        }
        let c = coulomb_arm();
        assert_eq!(
            Model::from_params(&c.params()).unwrap().params(),
            c.params()
        );
    }

    #[test]
    fn coulomb_lanes_have_the_bits_of_single_runs() {
        use crate::lanes::Lanes;
        // A lane without Coulomb friction in a group with it must keep the bits its single
        // run has (where the term is skipped), signed zeros included.
        let base = Model::uniform_rods(0.6, 0.4, 1.1, 0.7).unwrap();
        let models = [
            coulomb_arm(),
            base,
            base.with_friction(0.0, 0.3).unwrap(),
            base.with_coulomb(0.0, 0.2, 30.0).unwrap(),
        ];
        let mut seed = 5;
        for i in 0..20_000 {
            let mut xs = [State::zeros(); 4];
            for x in &mut xs {
                *x = State::from_fn(|_, _| 4.0 * lcg(&mut seed) - 2.0);
                if i % 3 == 0 {
                    // Rates at zero, of either sign, and tiny.
                    x[1] = [0.0, -0.0, 1e-300, -1e-3][i % 4];
                    x[3] = [-0.0, 0.0, x[1], 2e-3][(i / 4) % 4];
                }
            }
            let u = Vec2::new(lcg(&mut seed) - 0.5, lcg(&mut seed) - 0.5);
            let coefs: Vec<Lumped<f64>> = models.iter().map(|m| m.lumped()).collect();
            let p = Lumped::<Lanes<4>>::from_fn(|k| &coefs[k]);
            let lane = |j: usize| Lanes::<4>::from_fn(|k| xs[k][j]);
            let (s, c) = crate::fastmath::sin_cos_lanes(lane(0));
            let (s2, c2) = crate::fastmath::sin_cos_lanes(lane(2));
            let (a1, a2) = accel(
                &p,
                (s, c),
                (s2, c2),
                lane(1),
                lane(3),
                Lanes::splat(u[0]),
                Lanes::splat(u[1]),
            );
            for k in 0..4 {
                let one = models[k].accel(&xs[k], u);
                assert_eq!(
                    (a1.0[k].to_bits(), a2.0[k].to_bits()),
                    (one[0].to_bits(), one[1].to_bits()),
                    "lane {k} at {}",
                    xs[k]
                );
            }
        }
    }

    #[test]
    fn checked_torque_conversions_refuse_overflow() {
        let j = InputKind::Joint;
        let e = j
            .from_generalized_checked(Vec2::new(1e308, 1e308), "m")
            .unwrap_err();
        assert!(
            matches!(e, Error::InvalidParameter { ref name, .. } if name == "m"),
            "{e}"
        );
        let e = j
            .to_generalized_checked(Vec2::new(-1e308, 1e308), "u")
            .unwrap_err();
        assert!(
            matches!(e, Error::InvalidParameter { ref name, .. } if name == "u"),
            "{e}"
        );
        let u = Vec2::new(0.3, -0.2);
        assert_eq!(
            j.to_generalized_checked(u, "u").unwrap(),
            j.to_generalized(u)
        );
    }
}
