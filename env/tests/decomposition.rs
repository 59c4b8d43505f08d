//! The split of a joint's torque into Eq. (25)'s lift, the rest of the command, the torque
//! interface's change and the reaction (`hammer experiment --decompose`), on Experiment 1 of the
//! embedded default: the recorded lift is Eq. (25)'s term (its size from the plan's face
//! Jacobian, its decay `exp(-zeta t)`), controller A has none, and the parts sum to the
//! measurement.

use hammer_env::config::ConfigSource;
use hammer_env::controller::{Mode, face_jacobian};
use hammer_env::decomposition::{COMPONENTS, Decomposition, decompose_comparison};
use hammer_env::experiment::{Comparison, Experiment, Variant};

fn exp1() -> (Experiment, Comparison) {
    let mut exp = Experiment::load(&ConfigSource::embedded(), "exp1").unwrap();
    exp.spec.trials = 1;
    let cmp = exp
        .run(1, &Variant::nominal(), true, &mut |_, _| {})
        .unwrap();
    (exp, cmp)
}

#[test]
fn the_lift_is_eq_25_and_the_parts_sum_to_the_measurement() {
    let (exp, cmp) = exp1();
    let rows = |name: &str| {
        let (_, trials) = cmp.results.iter().find(|(n, _)| n == name).unwrap();
        trials[0].rows.clone()
    };
    let (a, b) = (rows("A"), rows("B"));
    let preset_b = exp.presets.iter().find(|p| p.name == "B").unwrap();
    let (beta, zeta) = (preset_b.beta, preset_b.zeta);
    assert!(beta > 0.0 && zeta > 0.0);
    // Controller A lifts nothing: its measured torque is the command and the reaction.
    assert!(a.iter().all(|r| r.lift.iter().all(|&l| l == 0.0)));
    // B lifts only in M3, where the term decays as exp(-zeta t) (the face Jacobian moves little
    // in a tick), and starts at beta times the face Jacobian's z row at the strike posture.
    let m3: Vec<_> = b.iter().filter(|r| r.mode == Mode::M3).collect();
    assert!(
        b.iter()
            .filter(|r| r.mode != Mode::M3)
            .all(|r| r.lift.iter().all(|&l| l == 0.0))
    );
    let j = face_jacobian(&exp.sim.robot, &exp.sim.hammer, &exp.plan.q_t);
    let first = m3[0].lift[3];
    assert!(
        (first - beta * j[(2, 3)]).abs() < 0.05 * (beta * j[(2, 3)]).abs(),
        "{first} vs {}",
        beta * j[(2, 3)]
    );
    let period = exp.sim.sim.control.period;
    for w in m3[..10].windows(2) {
        let ratio = w[1].lift[3] / w[0].lift[3];
        assert!((ratio - (-zeta * period).exp()).abs() < 0.01, "{ratio}");
    }
    for joint in 1..=7 {
        let d = Decomposition::new(&b, joint);
        for k in 0..d.t.len() {
            let sum = d.lift[k] + d.ret[k] + d.interface[k] + d.reaction[k];
            assert!((sum - d.measured[k]).abs() < 1e-9, "joint {joint} tick {k}");
        }
    }
    // The measured peak in the window is the experiment's reported reaction peak.
    let d = Decomposition::new(&b, 4);
    let peaks = d.peaks().unwrap();
    let reported = cmp.results.iter().find(|(n, _)| n == "B").unwrap().1[0].peak_tau_reaction_nm[3];
    assert_eq!(peaks[0].in_window, reported);
    assert!(
        peaks[0].in_window > 0.0
            && peaks[0].in_window <= d.measured.iter().fold(0.0, |m: f64, v| m.max(v.abs()))
    );
}

#[test]
fn the_comparison_table_json_and_figure_cover_every_preset() {
    let (exp, cmp) = exp1();
    let tm = &exp.plan.timing;
    let (table, json, figure) = decompose_comparison(&cmp, 4, tm.t_h - 0.05, tm.t_l);
    for p in ["A", "B"] {
        for c in COMPONENTS {
            assert!(
                table.lines().any(|l| l.starts_with(p) && l.contains(c)),
                "{table}"
            );
            assert!(
                json["presets"][p]["peaks_Nm"][c]["in_window"].is_f64(),
                "{p} {c}"
            );
        }
        let trace = &json["presets"][p]["trace"];
        assert_eq!(
            trace["t"].as_array().unwrap().len(),
            trace["measured"].as_array().unwrap().len()
        );
    }
    assert_eq!(figure.panels.len(), 2);
    assert!(
        figure
            .panels
            .iter()
            .all(|p| p.series.len() == COMPONENTS.len())
    );
    assert!(figure.to_svg().starts_with("<svg"));
}
