//! `hammer export-mjcf` end to end: the XML on stdout equals the file `--out` writes and the
//! library's export; `--config` overrides a file; a missing config directory is an error.

#[path = "common/cli.rs"]
mod cli;

use std::ffi::OsStr;

#[test]
fn export_mjcf_writes_the_scene_of_the_configs() {
    let dir = cli::scratch("export-mjcf");
    let stdout = cli::hammer(&[&"export-mjcf"]);
    let out = dir.join("scene").join("fr3_hammer.xml");
    cli::hammer(&[&"export-mjcf", &"--out" as &dyn AsRef<OsStr>, &out]);
    let written = std::fs::read_to_string(&out).unwrap();
    assert_eq!(stdout, written);
    let source = hammer_env::config::ConfigSource::embedded();
    assert_eq!(written, hammer_env::mjcf::export(&source).unwrap());
    assert!(
        written.contains("<joint name=\"grip\""),
        "the default hammer is gripped"
    );

    // configs/stiff's hammer.toml: welded, no grip joint.
    let stiff = concat!(env!("CARGO_MANIFEST_DIR"), "/configs/stiff");
    let rigid = cli::hammer(&[&"export-mjcf", &"--config", &stiff]);
    assert!(
        !rigid.contains("name=\"grip\""),
        "a rigid hammer has no grip joint"
    );
    assert!(rigid.contains("<body name=\"hammer\">"));

    let missing = dir.join("no-such-dir");
    let err = cli::hammer_fails(&[&"export-mjcf", &"--config" as &dyn AsRef<OsStr>, &missing]);
    assert!(err.contains("no-such-dir"), "{err}");
}
