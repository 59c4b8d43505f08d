//! Issue 14: a plate height offset the planned strike cannot reach is refused
//! (`height_offset_m=10` with `randomize` gave 0 N episodes), and at the largest accepted
//! offset, above and below the planned plate, every experiment on both models still strikes it
//! with a sensible force.

use hammer_env::config::ConfigSource;
use hammer_env::task::{Episode, MAX_HEIGHT_OFFSET_M, PulseOptions, PulseTask, TaskOptions};

fn task(experiment: &str, model: &str, half_width: f64) -> hammer_env::Result<PulseTask> {
    let source = ConfigSource::embedded().with_model(model)?;
    let mut options = PulseOptions::default();
    options.task.experiment = experiment.into();
    options.task.randomize = true;
    options.task.randomization.height_offset_m = half_width;
    PulseTask::with_source(&source, options)
}

/// The peak force (N) of the strike at the middle of the action box on `ep`'s load cell.
fn peak_force(task: &PulseTask, ep: &Episode) -> f64 {
    let s = task.step(ep, &[0.0; 5]).expect("strike");
    s.metrics.peak_force_n
}

#[test]
fn the_largest_offset_up_and_down_is_still_struck() {
    for experiment in ["exp1", "exp2", "exp3"] {
        for model in ["stiff", "fitted"] {
            let task = task(experiment, model, MAX_HEIGHT_OFFSET_M).expect("task");
            let mut ep = task.new_episode(0);
            ep.inclination_offset_deg = 0.0;
            ep.stiffness_scale = 1.0;
            ep.height_offset_m = 0.0;
            let planned = peak_force(&task, &ep);
            for offset in [-MAX_HEIGHT_OFFSET_M, MAX_HEIGHT_OFFSET_M] {
                ep.height_offset_m = offset;
                let f = peak_force(&task, &ep);
                // A sensible contact: not a miss (0 N), not the hammer started in the plate.
                assert!(
                    (0.8 * planned..1.25 * planned).contains(&f),
                    "{experiment} {model} offset {offset} m: {f} N against {planned} N"
                );
            }
        }
    }
}

#[test]
fn a_larger_offset_is_refused_with_the_range() {
    let mut options = TaskOptions::default();
    options.randomization.height_offset_m = 10.0;
    let e = options.validate().unwrap_err();
    assert_eq!(
        e.to_string(),
        "invalid argument randomization.height_offset_m: expected a half-width in [0, 0.05] m (a \
         plate offset the planned strike still reaches), found 10"
    );
    options.randomization.height_offset_m = MAX_HEIGHT_OFFSET_M;
    options.validate().expect("the largest offset is accepted");
    options.randomization.height_offset_m = -0.001;
    assert!(options.validate().is_err());
    assert!(task("exp2", "fitted", 0.0501).is_err());
}
