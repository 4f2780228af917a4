//! Model construction, then the checked dynamics, Jacobians, linearization and LQR of the
//! model built: every call returns a result that is finite where it must be, or a
//! `dip::Error`; nothing panics, hangs or returns NaN silently.
#![no_main]

#[path = "common.rs"]
mod common;

use arbitrary::Arbitrary;
use common::{expect, finite, F};
use dip::linearize::{jacobians, linearize};
use dip::lqr::lqr;
use dip::model::{InputKind, LinkParams, Model, State, Vec2};
use libfuzzer_sys::fuzz_target;
use nalgebra::DMatrix;

#[derive(Debug, Arbitrary)]
enum Build {
    Links([F; 11]),
    Rods([F; 4]),
    Coefficients([F; 7]),
    Paper,
}

#[derive(Debug, Arbitrary)]
struct Input {
    build: Build,
    friction: Option<[F; 2]>,
    x: [F; 4],
    u: [F; 2],
    joint: bool,
    /// Diagonal weights of Q and R for LQR about the upright equilibrium.
    weights: [F; 6],
}

fn model(b: &Build) -> dip::Result<Model> {
    match *b {
        Build::Links(v) => Model::from_links(&LinkParams {
            m1: v[0].0,
            l1: v[1].0,
            c1: v[2].0,
            i1: v[3].0,
            m2: v[4].0,
            l2: v[5].0,
            c2: v[6].0,
            i2: v[7].0,
            g: v[8].0,
            b1: v[9].0,
            b2: v[10].0,
        }),
        Build::Rods(v) => Model::uniform_rods(v[0].0, v[1].0, v[2].0, v[3].0),
        Build::Coefficients(v) => {
            Model::from_coefficients(v[0].0, v[1].0, v[2].0, v[3].0, v[4].0, v[5].0, v[6].0)
        }
        Build::Paper => Ok(Model::paper()),
    }
}

fuzz_target!(|input: Input| {
    let r = model(&input.build);
    expect(
        "constructor",
        &r,
        |m| finite(&m.coefficients()) && finite(&m.friction()),
        &input,
    );
    let Ok(mut m) = r else { return };
    if let Some([b1, b2]) = input.friction {
        let r = m.with_friction(b1.0, b2.0);
        expect("with_friction", &r, |m| finite(&m.friction()), &input);
        if let Ok(f) = r {
            m = f;
        }
    }
    let x = State::from(input.x.map(|f| f.0));
    let u = Vec2::from(input.u.map(|f| f.0));
    let kind = if input.joint {
        InputKind::Joint
    } else {
        InputKind::Generalized
    };
    let fin2 = |v: &Vec2| finite(v.as_slice());
    let r = m.accel_checked(&x, u);
    expect("accel_checked", &r, fin2, &input);
    if let Ok(a) = r {
        assert_eq!(a, m.accel(&x, u), "accel_checked differs from accel");
    }
    expect("accel_with", &m.accel_with(&x, u, kind), fin2, &input);
    expect(
        "inverse_dynamics",
        &m.inverse_dynamics(&x, u, kind),
        fin2,
        &input,
    );
    let fin = |v: &f64| v.is_finite();
    expect("kinetic_energy", &m.kinetic_energy(&x), fin, &input);
    expect("potential_energy", &m.potential_energy(&x), fin, &input);
    expect("energy_checked", &m.energy_checked(&x), fin, &input);
    expect(
        "friction_power",
        &m.friction_power(&x),
        |p| p.is_finite() && *p >= 0.0,
        &input,
    );
    expect(
        "jacobians",
        &jacobians(&m, &x, u, kind),
        |(a, b)| finite(a.as_slice()) && finite(b.as_slice()),
        &input,
    );
    // Linearize at the rest posture with the angles of x (an equilibrium only at 0 or pi),
    // then LQR on it.
    let x_eq = State::new(x[0], 0.0, x[2], 0.0);
    let r = linearize(&m, &x_eq, None, kind);
    expect(
        "linearize",
        &r,
        |l| finite(l.a.as_slice()) && finite(l.b.as_slice()),
        &input,
    );
    let Ok(lin) = r else { return };
    let w = input.weights.map(|f| f.0);
    let q = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&w[..4]));
    let rr = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&w[4..]));
    let r = lqr(&lin.a, &lin.b, &q, &rr);
    expect(
        "lqr",
        &r,
        |s| finite(s.k.as_slice()) && finite(s.s.as_slice()) && s.e.iter().all(|z| z.re < 0.0),
        &input,
    );
});
