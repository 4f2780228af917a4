//! `sim::simulate` on short runs (at most 200 plant steps): any configuration gives a
//! trajectory whose logged states are finite, or a `dip::Error`; nothing panics or hangs.
#![no_main]

#[path = "common.rs"]
mod common;

use arbitrary::{Arbitrary, Result, Unstructured};
use common::{decade, finite, F};
use dip::model::{InputKind, Model, State, Vec2};
use dip::motor::Motor;
use dip::pid::Pid;
use dip::sim::{simulate, SimConfig, Status};
use libfuzzer_sys::fuzz_target;
use nalgebra::Matrix2x4;

#[derive(Debug)]
struct Case {
    model: Model,
    x0: State,
    cfg: SimConfig,
}

fn motor(u: &mut Unstructured<'_>) -> Result<Motor> {
    Ok(match u.int_in_range(0u8..=3)? {
        0 => Motor::maxon_re25_gp32a(),
        1 => Motor::paper(),
        _ => {
            let m = Motor::new(
                decade(u, -8.0, 0.0)?,
                decade(u, -3.0, 3.0)?,
                decade(u, -4.0, 1.0)?,
                decade(u, -4.0, 1.0)?,
                decade(u, -12.0, 6.0)?,
                decade(u, -12.0, 3.0)?,
                decade(u, 0.0, 4.0)?,
                decade(u, -1.0, 3.0)?,
            );
            m.unwrap_or_else(|_| Motor::paper())
        }
    })
}

impl<'a> Arbitrary<'a> for Case {
    fn arbitrary(u: &mut Unstructured<'a>) -> Result<Self> {
        let model = match u.int_in_range(0u8..=2)? {
            0 => Model::paper(),
            1 => Model::uniform_rods(
                decade(u, -3.0, 3.0)?,
                decade(u, -3.0, 3.0)?,
                decade(u, -3.0, 3.0)?,
                decade(u, -3.0, 3.0)?,
            )
            .unwrap_or_else(|_| Model::paper()),
            _ => {
                let [a, b, c, d, e, f, g] = <[F; 7]>::arbitrary(u)?.map(|f| f.0);
                Model::from_coefficients(a, b, c, d, e, f, g).unwrap_or_else(|_| Model::paper())
            }
        };
        let x0 = State::from(<[F; 4]>::arbitrary(u)?.map(|f| f.0));
        let dt = if bool::arbitrary(u)? {
            decade(u, -6.0, -2.0)?
        } else {
            F::arbitrary(u)?.0
        };
        let steps = u.int_in_range(0u16..=200)?;
        let t_end = if u.ratio(1u8, 8)? {
            F::arbitrary(u)?.0
        } else {
            f64::from(steps) * dt
        };
        let mut cfg = SimConfig::new(t_end, dt);
        if bool::arbitrary(u)? {
            cfg.control_dt = Some(if u.ratio(1u8, 4)? {
                F::arbitrary(u)?.0
            } else {
                f64::from(u.int_in_range(1u8..=5)?) * dt
            });
        }
        if bool::arbitrary(u)? {
            cfg.k = Some(Matrix2x4::from_row_slice(
                &<[F; 8]>::arbitrary(u)?.map(|f| f.0),
            ));
        }
        if u.ratio(1u8, 4)? {
            cfg.x_ref = State::from(<[F; 4]>::arbitrary(u)?.map(|f| f.0));
        }
        if u.ratio(1u8, 4)? {
            cfg.u_ref = Some(Vec2::from(<[F; 2]>::arbitrary(u)?.map(|f| f.0)));
        }
        if bool::arbitrary(u)? {
            cfg.u_max = Some(Vec2::from(<[F; 2]>::arbitrary(u)?.map(|f| f.0)));
        }
        if bool::arbitrary(u)? {
            cfg.angle_limit = Some(F::arbitrary(u)?.0);
        }
        cfg.log_every = match u.int_in_range(0u8..=3)? {
            0 => 0,
            1 => usize::MAX,
            _ => usize::from(u.int_in_range(1u8..=30)?),
        };
        if bool::arbitrary(u)? {
            cfg.input = InputKind::Joint;
        }
        if u.ratio(1u8, 4)? {
            let [a, b, c, d] = <[F; 4]>::arbitrary(u)?.map(|f| f.0);
            if let Ok(p) = Pid::new(a, b, c, d) {
                cfg.pid = Some([p; 2]);
            }
        }
        if u.ratio(1u8, 3)? {
            cfg.motors = Some([motor(u)?, motor(u)?]);
            if bool::arbitrary(u)? {
                cfg.i0 = Some(Vec2::from(<[F; 2]>::arbitrary(u)?.map(|f| f.0)));
            }
        }
        Ok(Case { model, x0, cfg })
    }
}

fuzz_target!(|case: Case| {
    // Short runs only: a valid t_end beyond 200 steps is refused here, not simulated.
    let cfg = &case.cfg;
    if cfg.dt.is_finite() && cfg.dt > 0.0 && cfg.t_end / cfg.dt > 200.5 {
        return;
    }
    if let Ok(tr) = simulate(&case.model, &case.x0, cfg) {
        assert!(
            finite(&tr.x) && finite(&tr.t) && finite(tr.x_final.as_slice()),
            "non-finite logged state: {case:?}"
        );
        if tr.status == Status::Completed {
            assert!(
                finite(&tr.u) && finite(&tr.torque),
                "completed run logged a non-finite input: {case:?}"
            );
        }
        assert!(!tr.is_empty(), "empty trajectory: {case:?}");
    }
});
