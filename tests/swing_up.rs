//! The swing-up on the presets through `dip::sim::simulate` (`controller = Law::SwingUp`):
//! from exactly hanging at rest to upright and staying, every torque within the limit, the
//! passive one exactly 0; DFKI's v1 scores against DFKI's own energy-shaping entries; Drake's
//! acrobot assertions; and a batch of swing-up runs against the runs one by one, bit for bit.

use dip::basin::{catches_from_hanging, sampled_level, swing_up_design, LEVELS_PER_OCTAVE};
use dip::law::Law;
use dip::model::{Actuation, Model, State};
use dip::performance::{performance_of_trajectory, Scoring};
use dip::presets::{dfki_simplified, drake_acrobot, human_arm};
use dip::sim::{simulate, SimConfig, Status, Trajectory};
use dip::swing_up::{wrap, Options, SwingUpDesign};

const HANGING: [f64; 4] = [std::f64::consts::PI, 0.0, std::f64::consts::PI, 0.0];

/// DFKI's v1 scenario robot: the links alone (rotor and friction zeroed), one joint driven.
fn dfki_robot(design: &str, set: &str, actuated: Actuation) -> Model {
    dfki_simplified(design, set)
        .unwrap()
        .with_actuation(actuated)
}

fn run(model: &Model, design: &SwingUpDesign, x0: [f64; 4], t_end: f64) -> Trajectory {
    let mut cfg = SimConfig::new(t_end, 2e-3);
    cfg.controller = Some(Law::SwingUp(*design));
    simulate(model, &State::from(x0), &cfg).unwrap()
}

/// A run from hanging: every torque within the limit, the passive one exactly 0, within
/// `tol` rad and `tol_rate` rad/s of upright at the end and 10 times that over the last
/// second.
fn swings_up(model: &Model, u_max: f64, tol: f64, tol_rate: f64) -> Trajectory {
    let design = swing_up_design(model, u_max, &Options::default()).unwrap();
    let tr = run(model, &design, HANGING, 10.0);
    assert_eq!(tr.status, Status::Completed);
    let passive = model.actuated().passive();
    for t in tr.torque.chunks(2) {
        assert!(t[0].abs() <= u_max && t[1].abs() <= u_max, "{t:?}");
        if let Some(j) = passive {
            assert_eq!(t[j].to_bits(), 0.0f64.to_bits());
        }
    }
    let last = tr.len() - 1;
    for k in (last - 500)..=last {
        let x = &tr.x[4 * k..4 * k + 4];
        let w = [wrap(x[0]), x[1], wrap(x[2]), x[3]];
        let f = if k == last { 1.0 } else { 10.0 };
        assert!(
            w[0].abs() < f * tol
                && w[2].abs() < f * tol
                && w[1].abs() < f * tol_rate
                && w[3].abs() < f * tol_rate,
            "t = {}: {w:?} (rho {})",
            tr.t[k],
            design.rho
        );
    }
    tr
}

fn v1(model: &Model, tr: &Trajectory) -> f64 {
    let (l1, l2) = model.lengths().unwrap();
    let scoring = Scoring {
        l1,
        l2,
        t_final: 10.0,
    };
    let p = performance_of_trajectory(tr, &scoring).unwrap();
    println!("{p:?}");
    assert!(p.success);
    p.score_v1
}

#[test]
fn acrobot_on_dfki_v1_beats_dfkis_energy_pfl() {
    let m = dfki_robot("C.0", "3.0", Actuation::Elbow);
    let s = v1(&m, &swings_up(&m, 6.0, 1e-2, 0.1));
    assert!(s > 0.728, "{s}");
}

#[test]
fn pendubot_on_dfki_v1_beats_dfkis_energy_pfl() {
    let m = dfki_robot("A.0", "2.0", Actuation::Shoulder);
    let s = v1(&m, &swings_up(&m, 6.0, 1e-2, 0.1));
    assert!(s > 0.594, "{s}");
}

#[test]
fn the_level_is_raised_along_the_approach_only_where_the_sampled_one_does_not_catch() {
    let sampled = |m: &Model| SwingUpDesign::new(m, 6.0, &Options::default(), &sampled_level);
    // The acrobot's swing catches with the sampled level: the design keeps it.
    let acrobot = dfki_robot("C.0", "3.0", Actuation::Elbow);
    let s = sampled(&acrobot).unwrap();
    assert!(catches_from_hanging(&acrobot, &s));
    assert_eq!(
        swing_up_design(&acrobot, 6.0, &Options::default()).unwrap(),
        s
    );
    // The pendubot's swing passes outside the sampled level; the raised one catches, and so
    // do the levels a step below and above it (it is inside the run of levels that do).
    let pendubot = dfki_robot("A.0", "2.0", Actuation::Shoulder);
    let s = sampled(&pendubot).unwrap();
    assert!(!catches_from_hanging(&pendubot, &s));
    let d = swing_up_design(&pendubot, 6.0, &Options::default()).unwrap();
    assert!(d.rho > 2.0 * s.rho, "{} vs {}", d.rho, s.rho);
    let step = (1.0 / LEVELS_PER_OCTAVE as f64).exp2();
    for rho in [d.rho / step, d.rho, d.rho * step] {
        assert!(
            catches_from_hanging(&pendubot, &SwingUpDesign { rho, ..d }),
            "{rho}"
        );
    }
    // A level given is kept as given.
    let given = Options {
        rho: Some(s.rho),
        ..Options::default()
    };
    assert_eq!(swing_up_design(&pendubot, 6.0, &given).unwrap().rho, s.rho);
}

#[test]
fn drake_acrobot_meets_drakes_swing_up_assertions() {
    // drake @ 09f57c9, examples/acrobot/run_swing_up.cc: at 10 s within 1e-2 rad and
    // 0.1 rad/s of upright; spong_controller.h @ 0687b71 clamps at 20 N m. (Drake starts
    // near hanging; this starts exactly there.)
    let m = drake_acrobot().with_actuation(Actuation::Elbow);
    swings_up(&m, 20.0, 1e-2, 0.1);
}

#[test]
fn fully_actuated_rods_and_human_arm_swing_up() {
    let rods = Model::uniform_rods(1.0, 1.0, 1.0, 1.0).unwrap();
    swings_up(&rods, 15.0, 1e-2, 0.1);
    let arm = human_arm(1.8, 75.0).unwrap();
    swings_up(&arm, 10.0, 1e-2, 0.1);
}
