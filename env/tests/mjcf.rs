//! The exported MJCF scene (`hammer_env::mjcf`) parsed back: every body and joint is named, and
//! its masses, centers of mass, inertias, joint origins, axes and ranges, the hammer's mount and
//! the load cell equal the configs they were written from.

use hammer_env::config::{ConfigFile, ConfigSource};
use hammer_env::hammer::{HammerParams, MountKind};
use hammer_env::loadcell::LoadCellParams;
use hammer_env::mjcf::{self, BODY_NAMES};
use hammer_env::model::{self, Inertial, RobotModel};
use hammer_env::strike::StrikeParams;
use nalgebra::{Isometry3, Matrix3, Quaternion, Translation3, UnitQuaternion, Vector3};
use roxmltree::{Document, Node};

fn nums(n: Node, attr: &str) -> Vec<f64> {
    n.attribute(attr)
        .unwrap_or_else(|| panic!("<{}> has no {attr}", n.tag_name().name()))
        .split_whitespace()
        .map(|s| s.parse().expect("a number"))
        .collect()
}

fn named<'a, 'i>(doc: &'a Document<'i>, tag: &str, name: &str) -> Node<'a, 'i> {
    doc.descendants()
        .find(|n| n.has_tag_name(tag) && n.attribute("name") == Some(name))
        .unwrap_or_else(|| panic!("no <{tag} name=\"{name}\">"))
}

fn child<'a, 'i>(n: Node<'a, 'i>, tag: &str) -> Node<'a, 'i> {
    n.children()
        .find(|c| c.has_tag_name(tag))
        .unwrap_or_else(|| panic!("<{}> has no <{tag}>", n.attribute("name").unwrap_or("?")))
}

/// The body's pose in its parent.
fn pose(n: Node) -> Isometry3<f64> {
    let p = n.attribute("pos").map_or(vec![0.0; 3], |_| nums(n, "pos"));
    let q = n
        .attribute("quat")
        .map_or(vec![1.0, 0.0, 0.0, 0.0], |_| nums(n, "quat"));
    Isometry3::from_parts(
        Translation3::new(p[0], p[1], p[2]),
        UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3])),
    )
}

/// The body's `<inertial>` back as an [`Inertial`].
fn inertial(body: Node) -> Inertial {
    let i = child(body, "inertial");
    let f = nums(i, "fullinertia");
    Inertial {
        mass: nums(i, "mass")[0],
        com: Vector3::from_column_slice(&nums(i, "pos")),
        inertia: Matrix3::new(f[0], f[3], f[4], f[3], f[1], f[5], f[4], f[5], f[2]),
    }
}

fn assert_pose_eq(what: &str, a: &Isometry3<f64>, b: &Isometry3<f64>) {
    assert_eq!(a.translation, b.translation, "{what}: position");
    let d = (a.rotation.to_rotation_matrix().matrix() - b.rotation.to_rotation_matrix().matrix())
        .abs()
        .max();
    assert!(d < 1e-15, "{what}: rotation differs by {d:e}");
}

fn check(source: &ConfigSource) {
    let xml = mjcf::export(source).unwrap();
    let doc = Document::parse(&xml).unwrap();
    let robot = RobotModel::load(source).unwrap();
    let hammer = HammerParams::load(source).unwrap();
    let cell = LoadCellParams::load(source).unwrap();
    let strike = StrikeParams::load(source).unwrap();

    for name in BODY_NAMES {
        named(&doc, "body", name);
    }
    assert_eq!(
        doc.descendants().filter(|n| n.has_tag_name("body")).count(),
        BODY_NAMES.len(),
        "bodies other than {BODY_NAMES:?}"
    );
    assert_eq!(
        inertial(named(&doc, "body", "link0")),
        model::base_inertial(source).unwrap()
    );

    // The chain: each link the child of the previous one, at its joint's origin.
    for (i, (j, l)) in robot.joints.iter().zip(robot.links.iter()).enumerate() {
        let body = named(&doc, "body", &format!("link{}", i + 1));
        let up = body.parent().unwrap();
        let expected_parent = if i == 0 {
            "worldbody".to_string()
        } else {
            format!("link{i}")
        };
        let up_name = up.attribute("name").unwrap_or(up.tag_name().name());
        assert_eq!(up_name, expected_parent, "parent of link{}", i + 1);
        assert_pose_eq(
            &format!("link{}", i + 1),
            &pose(body),
            &model::quaternion_pose(&j.origin),
        );
        assert_eq!(inertial(body), *l, "link{} inertial", i + 1);
        let joint = child(body, "joint");
        assert_eq!(
            joint.attribute("name"),
            Some(format!("joint{}", i + 1).as_str())
        );
        assert_eq!(joint.attribute("type"), Some("hinge"));
        assert_eq!(nums(joint, "axis"), j.axis.as_slice());
        assert_eq!(nums(joint, "range"), [j.q_min, j.q_max]);
        let motor = named(&doc, "motor", &format!("motor{}", i + 1));
        assert_eq!(motor.attribute("joint"), joint.attribute("name"));
        assert_eq!(nums(motor, "ctrlrange"), [-j.tau_max, j.tau_max]);
    }
    let flange = named(&doc, "body", "flange");
    assert_eq!(flange.parent().unwrap().attribute("name"), Some("link7"));
    assert_pose_eq(
        "flange",
        &pose(flange),
        &model::quaternion_pose(&robot.flange),
    );

    // The hammer at the flange, welded or on the grip's hinge.
    let h = named(&doc, "body", "hammer");
    assert_eq!(h.parent().unwrap().attribute("name"), Some("flange"));
    assert_pose_eq("hammer", &pose(h), &Isometry3::identity());
    assert_eq!(inertial(h), hammer.inertial());
    let grip = h.children().find(|c| c.has_tag_name("joint"));
    match hammer.mount.kind {
        MountKind::Rigid => assert!(grip.is_none(), "a rigid hammer has no joint"),
        MountKind::Compliant => {
            let g = grip.expect("the grip's hinge");
            assert_eq!(g.attribute("name"), Some("grip"));
            assert_eq!(nums(g, "axis"), [0.0, 0.0, 1.0]);
            assert_eq!(nums(g, "stiffness"), [hammer.mount.stiffness]);
            assert_eq!(nums(g, "damping"), [hammer.mount.damping]);
        }
    }
    let face = named(&doc, "site", "face");
    assert_eq!(nums(face, "pos"), hammer.face_center().as_slice());
    let crown = named(&doc, "geom", "face");
    let r = nums(crown, "size")[0];
    let touch = Vector3::from_column_slice(&nums(crown, "pos")) - Vector3::x() * r;
    assert!(
        (touch - hammer.face_center()).norm() < 1e-15,
        "the crown touches the face center"
    );

    // The load cell: surface pose, spring along the normal, mass, weight carried by springref.
    let plate = named(&doc, "body", "plate");
    assert_eq!(plate.parent().unwrap().tag_name().name(), "worldbody");
    assert_pose_eq("plate", &pose(plate), &cell.surface_pose());
    let pi = inertial(plate);
    assert_eq!(pi.mass, cell.plate.mass);
    let slide = child(plate, "joint");
    assert_eq!(slide.attribute("name"), Some("loadcell"));
    assert_eq!(slide.attribute("type"), Some("slide"));
    assert_eq!(nums(slide, "axis"), [0.0, 0.0, 1.0]);
    assert_eq!(nums(slide, "stiffness"), [cell.spring.stiffness]);
    assert_eq!(nums(slide, "damping"), [cell.spring.damping]);
    let preload = cell.spring.stiffness * nums(slide, "springref")[0];
    let weight = -cell.plate.mass * robot.gravity.dot(&cell.normal());
    assert!(
        (preload - weight).abs() < 1e-12 * weight,
        "{preload} vs {weight}"
    );

    // Keyframe: the impact posture, then the grip (if any) and the plate at 0.
    let key = nums(named(&doc, "key", "impact"), "qpos");
    let extra = if hammer.mount.kind == MountKind::Compliant {
        2
    } else {
        1
    };
    assert_eq!(key.len(), 7 + extra);
    assert_eq!(key[..7], strike.q_impact);
    assert!(key[7..].iter().all(|&v| v == 0.0));
    let total: f64 =
        robot.links.iter().map(|l| l.mass).sum::<f64>() + hammer.inertial().mass + cell.plate.mass;
    let exported: f64 = doc
        .descendants()
        .filter(|n| n.has_tag_name("inertial"))
        .map(|n| nums(n, "mass")[0])
        .sum::<f64>()
        - model::base_inertial(source).unwrap().mass;
    assert!((exported - total).abs() < 1e-12, "{exported} vs {total}");
}

#[test]
fn the_fitted_default_scene_parses_back_to_its_configs() {
    check(&ConfigSource::embedded());
}

#[test]
fn the_stiff_scene_has_a_welded_hammer_and_parses_back() {
    let source = ConfigSource::embedded().with_model("stiff").unwrap();
    assert_eq!(
        HammerParams::load(&source).unwrap().mount.kind,
        MountKind::Rigid
    );
    check(&source);
}

#[test]
fn an_inclined_plate_and_a_heavier_head_are_exported_as_configured() {
    let (_, text) = ConfigSource::embedded().read("loadcell.toml").unwrap();
    let text = text.replace("inclination_deg = 0.0", "inclination_deg = 12.5");
    let (_, htext) = ConfigSource::embedded().read("hammer.toml").unwrap();
    let htext = htext.replacen("mass = 0.5 ", "mass = 0.75 ", 1);
    let source = ConfigSource::embedded()
        .with_text("loadcell.toml", text)
        .with_text("hammer.toml", htext);
    assert_eq!(
        LoadCellParams::load(&source).unwrap().pose.inclination_deg,
        12.5
    );
    assert_eq!(HammerParams::load(&source).unwrap().head.mass, 0.75);
    check(&source);
}

#[test]
fn a_bad_config_is_an_error_naming_its_key() {
    let (_, text) = ConfigSource::embedded().read("loadcell.toml").unwrap();
    let source = ConfigSource::embedded().with_text(
        "loadcell.toml",
        text.replace("stiffness = 1.0e7", "stiffness = -1.0"),
    );
    let e = mjcf::export(&source).unwrap_err().to_string();
    assert!(e.contains("spring.stiffness"), "{e}");
}
