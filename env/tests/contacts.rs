//! The head-plate contacts counted by the head's gap ([`hammer_env::contacts`]): the same
//! contacts on the rapier and the reduced world (two independent contact models), the first touch
//! in the tick the load cell first reads the hit, and the default model's re-strike in Exp 2 (the
//! finding of `../shared/research/fidelity_review.md`: the window's joint-7 peak comes from a
//! second contact 12-13 ms after the first).

use hammer_env::config::ConfigSource;
use hammer_env::experiment::{Experiment, Variant};
use hammer_env::metrics::StrikeMetrics;
use hammer_env::sim_params::Integrator;

#[path = "common/figures.rs"]
#[allow(dead_code)]
mod figures;
use figures::figures;

#[path = "common/stiff.rs"]
mod stiff;
use stiff::stiff_config;

/// Touch and separation times (ms after the first touch) and peak forces, for the messages.
fn describe(m: &StrikeMetrics) -> String {
    let t0 = m.contacts.first().map_or(0.0, |c| c.touch_s);
    m.contacts
        .iter()
        .map(|c| {
            format!(
                "+{:.2}..{} ms {:.0} N",
                (c.touch_s - t0) * 1e3,
                c.separation_s
                    .map_or("open".into(), |s| format!("+{:.2}", (s - t0) * 1e3)),
                c.peak_force_n
            )
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The default PD strike on the rigid mount: the rapier world (its contact solver, the gap from
/// its body poses) and the reduced world (the speculative impulse) count the same contacts (five:
/// the hit, two rebounds, a late one, the resting contact), the first three touches within 0.1 ms,
/// the later ones (a slowly settling head) within 0.5 ms, the first contact's peak force within
/// 2 %.
#[test]
fn rapier_and_reduced_worlds_count_the_same_contacts() {
    let cfg = stiff_config();
    let mut rapier = cfg.clone();
    rapier.sim.stepping.integrator = Integrator::Rapier;
    let (a, b) = (figures(cfg), figures(rapier));
    eprintln!("reduced: {}\nrapier:  {}", describe(&a), describe(&b));
    assert!(!a.contacts.is_empty(), "the strike touches");
    assert_eq!(a.contacts.len(), b.contacts.len(), "contacts");
    for (k, (x, y)) in a.contacts.iter().zip(&b.contacts).enumerate() {
        let tol = if k < 3 { 1e-4 } else { 5e-4 };
        assert!(
            (x.touch_s - y.touch_s).abs() < tol,
            "touch {} vs {} s",
            x.touch_s,
            y.touch_s
        );
    }
    let (fa, fb) = (a.contacts[0].peak_force_n, b.contacts[0].peak_force_n);
    assert!((fa - fb).abs() < 0.02 * fb, "first peak {fa} vs {fb} N");
}

/// Exp 2 on the default model: the first touch lies in the tick where the load cell first reads
/// more than 0.5 N; the head strikes again 10-16 ms later, and the window's joint-7 peak
/// (`peak_tau_Nm`) falls after that second touch, above the first hit's peak.
#[test]
fn the_default_model_restrikes_in_experiment_2() {
    let e = Experiment::load(&ConfigSource::embedded(), "exp2").unwrap();
    let period = e.sim.sim.control.period;
    for p in &e.presets {
        let r = e.run_trial(p, 0, 2, &Variant::nominal(), false).unwrap();
        let m = &r.metrics;
        eprintln!("{}: {}", p.name, describe(m));
        let tc = m.contact_time_s.expect("a contact");
        let c = &m.contacts;
        assert!(c.len() >= 2, "{}: {}", p.name, describe(m));
        assert!(
            (tc..=tc + period).contains(&c[0].touch_s),
            "touch {} in the force's tick {tc}",
            c[0].touch_s
        );
        let gap_ms = (c[1].touch_s - c[0].touch_s) * 1e3;
        assert!(
            (10.0..16.0).contains(&gap_ms),
            "re-strike after {gap_ms} ms"
        );
        assert!(c[0].peak_force_n > c[1].peak_force_n, "{}", describe(m));
        assert!(r.t_peak_reaction_s[6] > c[1].touch_s, "j7 window peak time");
        assert!(m.first_hit.peak_nm[6] < r.peak_tau_reaction_nm[6]);
        assert!(m.first_hit.time_s[6] < c[1].touch_s + period);
        assert!(m.first_contact.peak_nm[6] <= m.first_hit.peak_nm[6]);
    }
}
