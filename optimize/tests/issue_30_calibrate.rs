//! Regression test for issue 30: a calibration that cannot fit anything is refused naming the
//! file and the key: every fitted target of weight 0, a target relative to its own controller
//! (a ratio of 1 whatever the model), two parameters writing one config key.

use std::path::Path;

use hammer_optimize::calibrate::CalibrationSpec;

const BASE: &str = r#"
[search]
seed = 3
budget = 4
sigma = 0.3

[[parameter]]
name = "k_g"
keys = ["hammer.toml:mount.stiffness"]
lower = 200.0
upper = 800.0
log = true

[[target]]
name = "Exp 2 B joint 7"
experiment = "exp2"
controller = "B"
quantity = "tau"
joint = 7
value = 11.0
"#;

fn refused(text: &str) -> String {
    match CalibrationSpec::parse(Path::new("cal.toml"), text) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

fn assert_mentions(msg: &str, parts: &[&str]) {
    for p in parts {
        assert!(msg.contains(p), "message {msg:?} lacks {p:?}");
    }
}

#[test]
fn the_base_file_parses() {
    CalibrationSpec::parse(Path::new("cal.toml"), BASE).unwrap();
}

#[test]
fn only_targets_of_weight_zero_are_refused() {
    let e = refused(&format!("{BASE}weight = 0.0\n"));
    assert_mentions(
        &e,
        &["cal.toml", "target", "of positive weight", "every weight 0"],
    );
}

#[test]
fn a_target_relative_to_itself_is_refused() {
    let e = refused(&format!("{BASE}relative_to = \"B\"\n"));
    assert_mentions(
        &e,
        &[
            "cal.toml",
            "target[0].relative_to",
            "another controller",
            "\"B\"",
        ],
    );
}

#[test]
fn two_parameters_writing_one_key_are_refused() {
    let second = r#"
[[parameter]]
name = "k_g2"
keys = ["hammer.toml:mount.stiffness"]
lower = 200.0
upper = 800.0
"#;
    let text = BASE.replace("[[target]]", &format!("{second}\n[[target]]"));
    let e = refused(&text);
    assert_mentions(
        &e,
        &[
            "cal.toml",
            "parameter[1].keys",
            "written by one parameter",
            "also in parameter[0]",
            "k_g",
        ],
    );
}
