//! The nail's physics against closed forms (docs/nail.md, docs/research/nail_driving.md): the
//! per-blow energy balance, the refusal depth, no backing out below the holding force, the
//! buckling load, the glancing angle, convergence of the set as the step shrinks, and the
//! config's presets and errors.

use std::f64::consts::PI;

use hammer_env::config::{ConfigFile, ConfigSource};
use hammer_env::nail::{K_HELD, K_SLIDING, NailConfig, NailParams, NailState, free_head_blow};

fn config() -> NailConfig {
    NailConfig::load(&ConfigSource::embedded()).unwrap()
}

/// `p` without breakaway and damping: the rigid-plastic slider behind an elastic spring of the
/// closed forms.
fn ideal(mut p: NailParams) -> NailParams {
    p.breakaway = 0.0;
    p.quake_damping = 0.0;
    p
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-15)
}

const HEAD_KG: f64 = 0.5;
const DT: f64 = 2.5e-5;

/// The embedded presets resolve to the research note's numbers: Wood Handbook withdrawal per mm
/// and Janka tip forces (§1.2, §1.3 tables, which round to 3 figures).
#[test]
fn presets_resolve_to_the_notes_numbers() {
    let cfg = config();
    // 6d in SPF: 17.8 N/mm withdrawal; 8d in white oak: 82.1 N/mm ([D] from [S1, S4]).
    let p = cfg.params_of("6d", "spf").unwrap();
    assert!(rel(p.hold_friction, 17.8e3) < 0.01, "{}", p.hold_friction);
    let p = cfg.params_of("8d", "white_oak").unwrap();
    assert!(rel(p.hold_friction, 82.1e3) < 0.01, "{}", p.hold_friction);
    // Janka tip force: white pine 19 MPa on 2.5 mm gives 93 N (the note's table); ours 1.83 mm.
    let p = cfg.params_of("2d", "eastern_white_pine").unwrap();
    let expected = 1900.0 / 100.0e-6 * PI * 1.83e-3f64.powi(2) / 4.0;
    assert!(rel(p.tip_force, expected) < 1e-12);
    // The default is the 2d nail in eastern white pine, set 8 mm.
    assert_eq!(cfg.params().unwrap(), p);
    assert_eq!(p.start_depth, 0.008);
    // At least a softwood and a hardwood, two nail sizes.
    assert!(cfg.woods.contains_key("white_oak") && cfg.woods.contains_key("spf"));
    assert!(cfg.nails.len() >= 2);
}

/// One blow's set against the closed form `integral R_f = E - R_f^2 / (2 k_q)` on the ideal
/// slider, at several depths (on the tip's ramp and on the shank), woods and speeds; and the
/// blow's energy balance: blow energy = penetration work + rebound energy (the elastic energy
/// returned), to the step's accuracy.
#[test]
fn per_blow_set_and_energy_balance_match_the_closed_form() {
    let cfg = config();
    for (nail, wood) in [
        ("2d", "eastern_white_pine"),
        ("6d", "spf"),
        ("8d", "white_oak"),
    ] {
        let p = ideal(cfg.params_of(nail, wood).unwrap());
        for depth in [0.5 * p.tip_length, 0.008, 0.02] {
            for speed in [0.52, 0.65, 1.5] {
                let energy = 0.5 * HEAD_KG * speed * speed;
                let expected = p.closed_form_set(depth, energy);
                let mut state = NailState::new(&p);
                state.depth = depth;
                let b = free_head_blow(&p, &mut state, HEAD_KG, speed, DT);
                let case = format!("{nail} in {wood} at {depth} m, {speed} m/s");
                if expected == 0.0 {
                    assert!(b.set < 1e-9, "{case}: set {} beyond refusal", b.set);
                    continue;
                }
                assert!(
                    rel(b.set, expected) < 0.01,
                    "{case}: set {} vs closed form {expected}",
                    b.set
                );
                // The undamped quake returns its elastic energy: nothing else is lost.
                let balance = b.penetration_work + b.energy_out;
                assert!(
                    rel(balance, b.energy_in) < 0.01,
                    "{case}: work {} + rebound {} vs blow {}",
                    b.penetration_work,
                    b.energy_out,
                    b.energy_in
                );
                // The rebound is the elastic energy at the final threshold.
                let r = p.driving_resistance(state.depth);
                let elastic = r * r / (2.0 * p.quake_stiffness);
                assert!(
                    rel(b.energy_out, elastic) < 0.02,
                    "{case}: rebound {} vs R^2/2k {elastic}",
                    b.energy_out
                );
            }
        }
    }
}

/// With the quake's damping and the breakaway of the defaults the blow only loses more: less set
/// than the ideal closed form, and work plus rebound below the blow's energy.
#[test]
fn damping_and_breakaway_only_dissipate() {
    let p = config().params().unwrap();
    for speed in [0.52, 0.65, 0.78, 1.5] {
        let mut state = NailState::new(&p);
        let energy = 0.5 * HEAD_KG * speed * speed;
        let ideal_set = p.closed_form_set(state.depth, energy);
        let b = free_head_blow(&p, &mut state, HEAD_KG, speed, DT);
        assert!(
            b.set > 0.0 && b.set < ideal_set,
            "{speed}: {} vs {ideal_set}",
            b.set
        );
        assert!(b.penetration_work + b.energy_out < b.energy_in);
    }
}

/// Repeated blows stall at the refusal depth `R_f(x) = sqrt(2 k_q E)`: a blow there sets nothing,
/// a blow short of it sets, and a long series never passes it.
#[test]
fn refusal_depth_matches_the_closed_form() {
    let cfg = config();
    let p = ideal(cfg.params_of("2d", "white_oak").unwrap());
    let (speed, energy) = (0.65, 0.5 * HEAD_KG * 0.65 * 0.65);
    let x_ref = p.refusal_depth(energy);
    assert!(x_ref > p.start_depth && x_ref < p.length, "{x_ref}");
    let r = p.driving_resistance(x_ref);
    assert!(rel(r * r / (2.0 * p.quake_stiffness), energy) < 1e-9);
    let mut state = NailState::new(&p);
    state.depth = x_ref;
    let b = free_head_blow(&p, &mut state, HEAD_KG, speed, DT);
    // The step's energy error (~1e-3 of the blow) leaves under a micrometre.
    assert!(b.set < 1e-6, "set at refusal {}", b.set);
    let mut state = NailState::new(&p);
    state.depth = x_ref - 1e-3;
    let short = p.closed_form_set(state.depth, energy);
    let b = free_head_blow(&p, &mut state, HEAD_KG, speed, DT);
    assert!(
        short > 5e-6 && rel(b.set, short) < 0.1,
        "{} vs {short}",
        b.set
    );
    let mut state = NailState::new(&p);
    for _ in 0..1500 {
        free_head_blow(&p, &mut state, HEAD_KG, speed, DT);
    }
    eprintln!(
        "refusal: {} m after 1500 blows, closed form {x_ref} m",
        state.depth
    );
    // Stalled at the refusal force to the step's energy error (0.07 % at 25 us).
    let r_end = p.driving_resistance(state.depth);
    assert!(
        rel(r_end, r) < 0.005,
        "R_f {r_end} N at {} m vs {r} N",
        state.depth
    );
    let before = state.depth;
    for _ in 0..100 {
        free_head_blow(&p, &mut state, HEAD_KG, speed, DT);
    }
    assert!(
        state.depth - before < 1e-5,
        "still advancing: {before} -> {}",
        state.depth
    );
}

/// The ratchet: rebounds never undo depth, and a pull backs the nail out only beyond the holding
/// force `k_w x_p`.
#[test]
fn no_backing_out_below_the_holding_force() {
    let p = config().params().unwrap();
    let mut state = NailState::new(&p);
    let mut depth = state.depth;
    for i in 0..40 {
        let b = free_head_blow(&p, &mut state, HEAD_KG, 0.65, DT);
        assert!(b.rebound_speed > 0.0, "blow {i}: no rebound");
        assert!(state.depth >= depth, "blow {i}: backed out");
        depth = state.depth;
    }
    let hold = p.holding_resistance(state.depth);
    assert!(rel(hold, p.hold_friction * state.depth) < 1e-12);
    for f in [0.0, 0.5 * hold, 0.999 * hold, hold] {
        assert_eq!(state.pull(&p, f), 0.0, "pull {f} N of {hold} N");
        assert_eq!(state.depth, depth);
    }
    assert_eq!(state.pull(&p, 1.001 * hold), depth);
    assert_eq!(state.depth, 0.0);
}

/// Euler's load `pi^2 E I / (K L_f)^2` against the note's table (2.5 mm nail, 45 mm out,
/// fixed-free: 467 N; 25 mm: 1514 N), and the bending check at it.
#[test]
fn buckling_load_matches_euler() {
    let mut p = config().params_of("6d", "spf").unwrap();
    p.diameter = 2.5e-3;
    p.bending_stiffness = 2.0e11 * PI * 2.5e-3f64.powi(4) / 64.0;
    p.fixity_depth = 0.0;
    p.length = 0.050;
    for (out, expected) in [(0.045, 467.0), (0.025, 1514.0)] {
        let depth = p.length - out;
        let p_cr = p.buckling_load(depth, K_SLIDING);
        assert!(
            rel(p_cr, expected) < 0.005,
            "{out} m out: {p_cr} vs {expected}"
        );
        // Held at the head, the load is (2 / 0.7)^2 higher.
        let held = p.buckling_load(depth, K_HELD);
        assert!(rel(held, p_cr * (K_SLIDING / K_HELD).powi(2)) < 1e-12);
        // An axial blow (no lateral force) bends the nail at the held load, not below.
        assert!(!p.bends(depth, 0.999 * held, 0.0));
        assert!(p.bends(depth, held, 0.0));
    }
}

/// A blow beyond `atan(mu)` from the axis glances (14.0 deg for mu = 0.25), and a glancing blow
/// bends a nail that a straight blow of the same force does not: the head slides (K = 2) and the
/// lateral force `mu F` loads the shank.
#[test]
fn glancing_angle_and_oblique_bending() {
    let p = config().params().unwrap();
    let angle = p.glancing_angle();
    assert!(rel(angle, 0.25f64.atan()) < 1e-12);
    assert!((angle.to_degrees() - 14.036).abs() < 1e-3);
    assert!(!p.glances((angle * 0.999).tan()));
    assert!(p.glances((angle * 1.001).tan()));
    // The default nail at its start depth under a 150 N blow: straight, it holds; glancing, the
    // moment mu F L_f / (1 - F / P_cr) exceeds the yield moment.
    let (depth, force) = (p.start_depth, 150.0);
    assert!(!p.bends(depth, force, 0.0));
    assert!(p.bends(depth, force, (angle * 1.01).tan()));
    // Just below the angle the head is held: the lateral force is F tan(theta), K = 0.7.
    let tan = (angle * 0.99).tan();
    let m = tan * force * p.free_length(depth) / (1.0 - force / p.buckling_load(depth, K_HELD));
    assert_eq!(p.bends(depth, force, tan), m >= p.yield_moment);
    // In a blow: a glancing contact flags the nail and, in white oak (where the slider holds
    // some 430 N at 8 mm), bends it; the slider stops.
    let p = config().params_of("2d", "white_oak").unwrap();
    let mut state = NailState::new(&p);
    let step = state.step(&p, -1e-4, -0.65, 2.0, 1.0, DT);
    assert!(step.force > 0.0 && state.glanced);
    assert!(state.bent);
    let depth = state.depth;
    for _ in 0..100 {
        state.step(&p, -1e-4, -0.65, 2.0, 0.0, DT);
    }
    assert_eq!(state.depth, depth, "a bent nail advanced");
    // The blow's angle is read at the contact's first step and held: the ratio late in a
    // straight blow (normal speed near zero) glances nothing.
    let mut state = NailState::new(&p);
    state.step(&p, -1e-5, -0.65, 2.0, 0.0, DT);
    state.step(&p, -1e-4, -1e-6, 2.0, 50.0, DT);
    assert!(!state.glanced && !state.bent && state.obliquity == Some(0.0));
    state.release();
    assert_eq!(state.obliquity, None);
}

/// The set per blow converges as the step shrinks: halving the step from the simulator's fine
/// step (25 us) changes it by under 1 %, on the default nail with damping and breakaway.
#[test]
fn set_per_blow_converges_as_the_step_shrinks() {
    let p = config().params().unwrap();
    let set = |dt: f64| {
        let mut state = NailState::new(&p);
        (0..5)
            .map(|_| free_head_blow(&p, &mut state, HEAD_KG, 0.65, dt).set)
            .collect::<Vec<_>>()
    };
    let (a, b, c) = (set(DT), set(DT / 2.0), set(DT / 4.0));
    eprintln!("set per blow: {a:?}\n              {b:?}\n              {c:?}");
    for i in 0..5 {
        assert!(rel(a[i], b[i]) < 0.01, "blow {i}: {} vs {}", a[i], b[i]);
        assert!(rel(b[i], c[i]) < 0.005, "blow {i}: {} vs {}", b[i], c[i]);
    }
}

/// The default makes a handful-to-few-dozen-blow episode at the experiments' speed, and the
/// alternatives are as configs/nail.toml says (printed: the blow counts of docs/nail.md).
#[test]
fn blow_counts() {
    let cfg = config();
    let count = |nail: &str, wood: &str, speed: f64, cap: usize| {
        let p = cfg.params_of(nail, wood).unwrap();
        let mut state = NailState::new(&p);
        let mut n = 0;
        while !state.flush(&p) && n < cap {
            let b = free_head_blow(&p, &mut state, HEAD_KG, speed, DT);
            n += 1;
            if b.set < 1e-5 {
                break;
            }
        }
        (n, state.depth, state.flush(&p))
    };
    for nail in ["2d", "6d", "8d"] {
        for wood in cfg.woods.keys() {
            for speed in [0.52, 0.65, 0.78, 1.5] {
                let (n, depth, flush) = count(nail, wood, speed, 3000);
                eprintln!(
                    "{nail:>3} {wood:<20} {speed:.2} m/s: {n:5} blows, {:6.2} mm{}",
                    depth * 1e3,
                    if flush { " flush" } else { " (refusal)" }
                );
            }
        }
    }
    let (n, _, flush) = count("2d", "eastern_white_pine", 0.65, 200);
    assert!(flush && (10..=40).contains(&n), "default: {n} blows");
    let (_, _, flush) = count("2d", "white_oak", 0.65, 3000);
    assert!(!flush, "white oak does not refuse a 2d nail at 0.65 m/s");
}

/// Errors name the file, the key and the expectation.
#[test]
fn bad_nail_configs_are_refused_clearly() {
    let (_, text) = hammer_env::config::embedded("nail.toml").unwrap();
    let refuse = |edit: &dyn Fn(&str) -> String, parts: &[&str]| {
        let source = ConfigSource::embedded().with_text("nail.toml", edit(&text));
        let msg = NailConfig::load(&source).unwrap_err().to_string();
        for part in parts {
            assert!(msg.contains(part), "{msg:?} lacks {part:?}");
        }
    };
    refuse(
        &|t| t.replace("nail = \"2d\"", "nail = \"3d\""),
        &["nail.toml", "selection.nail", "expected one of", "\"3d\""],
    );
    refuse(
        &|t| t.replace("wood = \"eastern_white_pine\"", "wood = \"balsa\""),
        &["selection.wood", "white_oak", "\"balsa\""],
    );
    refuse(
        &|t| t.replace("start_depth = 0.008", "start_depth = 0.03"),
        &["selection.start_depth", "length"],
    );
    refuse(
        &|t| t.replace("specific_gravity = 0.73", "specific_gravity = 7.3"),
        &["woods.white_oak.specific_gravity", "plausible range", "7.3"],
    );
    refuse(
        &|t| t.replace("head_diameter = 4.37e-3", "head_diameter = 1.0e-3"),
        &["nails.2d.head_diameter", "above the shank"],
    );
    refuse(
        &|t| t.replace("stiffness = 5.0e6", "stiffness = \"stiff\""),
        &["quake.stiffness", "expected f64"],
    );
    refuse(
        &|t| t.replace("friction = 0.25", "friction = 0.25\nfriction_static = 0.3"),
        &["contact", "friction_static"],
    );
    refuse(
        &|t| t.replace("axis = [0.0, 0.0, 1.0]", "axis = [0.0, 0.0, 0.0]"),
        &["pose.axis", "non-zero"],
    );
}
