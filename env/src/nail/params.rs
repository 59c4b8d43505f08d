//! `configs/nail.toml`: the nail and wood presets, parsed, validated and resolved into the
//! constant [`NailParams`] the resistance law and the contact use.

use std::collections::BTreeMap;
use std::path::Path;

use nalgebra::Vector3;
use serde::Deserialize;

use crate::config::{Check, ConfigFile};
use crate::error::{Error, Result};

/// The Wood Handbook's withdrawal constant (eq. 8-1, [S1]): `p = 54.12 G^2.5 D L` in N with `D`
/// and `L` in mm is `54.12e6 G^2.5 D` N per m of embedment with `D` in m.
pub const WOOD_HANDBOOK_WITHDRAWAL: f64 = 54.12e6;

/// The Janka test's projected ball area (m^2): an 11.28 mm ball pressed to half its diameter
/// ([S7]).
pub const JANKA_AREA: f64 = 100.0e-6;

/// Which presets are used, and how deep the nail is set by hand.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Selection {
    /// A key of `[nails]`.
    pub nail: String,
    /// A key of `[woods]`.
    pub wood: String,
    /// Embedment before the first blow (m).
    pub start_depth: f64,
}

/// Where the nail stands.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct NailPose {
    /// World point where the nail's axis enters the wood surface (m).
    pub entry_point: [f64; 3],
    /// World direction of the nail, outward (out of the wood); normalized on use.
    pub axis: [f64; 3],
}

/// The elastic quake in series with the slider.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Quake {
    /// Stiffness along the nail (N/m).
    pub stiffness: f64,
    /// Damping in parallel with it (N s/m).
    pub damping: f64,
}

/// The face-head contact.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FaceContact {
    /// Coulomb friction coefficient of the face on the nail head.
    pub friction: f64,
}

/// The nail's steel and its support in the wood.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Steel {
    /// Young's modulus (Pa).
    pub youngs_modulus: f64,
    /// Depth below the surface where the shank counts as held, for buckling (nail diameters).
    pub fixity_depth: f64,
    /// Quake stiffness of a bent nail, as a fraction of the straight nail's.
    pub bent_stiffness_fraction: f64,
}

/// A nail size.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct NailPreset {
    /// Shank diameter (m).
    pub diameter: f64,
    /// Length, head to point (m).
    pub length: f64,
    /// Head diameter (m).
    pub head_diameter: f64,
    /// Bending yield strength `Fyb` (Pa).
    pub bending_yield: f64,
}

/// A wood.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct WoodPreset {
    /// Oven-dry specific gravity `G`.
    pub specific_gravity: f64,
    /// Janka side hardness (N).
    pub janka_hardness: f64,
    /// Shank driving friction over the Wood Handbook withdrawal value (`c_drive`).
    pub drive_factor: f64,
    /// Holding resistance over the Wood Handbook withdrawal value.
    pub hold_factor: f64,
    /// Length of the point over which the tip force builds up (nail diameters).
    pub tip_length: f64,
    /// Static over kinetic slider threshold, minus one (`beta`).
    pub breakaway: f64,
}

/// `configs/nail.toml`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct NailConfig {
    /// The presets used.
    pub selection: Selection,
    /// Where the nail stands.
    pub pose: NailPose,
    /// The quake.
    pub quake: Quake,
    /// The face-head contact.
    pub contact: FaceContact,
    /// The steel.
    pub steel: Steel,
    /// Nail sizes by name.
    pub nails: BTreeMap<String, NailPreset>,
    /// Woods by name.
    pub woods: BTreeMap<String, WoodPreset>,
}

fn check_nail(c: &Check, key: &str, n: &NailPreset) -> Result<()> {
    c.within(
        &format!("{key}.diameter"),
        n.diameter,
        (0.5e-3, 10e-3),
        false,
        "m",
    )?;
    c.within(&format!("{key}.length"), n.length, (5e-3, 0.2), false, "m")?;
    c.within(
        &format!("{key}.head_diameter"),
        n.head_diameter,
        (n.diameter, 30e-3),
        true,
        "m (above the shank's diameter)",
    )?;
    c.within(
        &format!("{key}.bending_yield"),
        n.bending_yield,
        (1e8, 3e9),
        false,
        "Pa",
    )?;
    if n.length < 5.0 * n.diameter {
        return Err(c.fail(
            &format!("{key}.length"),
            format!(
                "expected at least 5 diameters ({} m), found {}",
                5.0 * n.diameter,
                n.length
            ),
        ));
    }
    Ok(())
}

fn check_wood(c: &Check, key: &str, w: &WoodPreset) -> Result<()> {
    c.within(
        &format!("{key}.specific_gravity"),
        w.specific_gravity,
        (0.1, 1.2),
        false,
        "",
    )?;
    c.within(
        &format!("{key}.janka_hardness"),
        w.janka_hardness,
        (100.0, 2e4),
        false,
        "N",
    )?;
    c.within(
        &format!("{key}.drive_factor"),
        w.drive_factor,
        (0.3, 3.0),
        false,
        "",
    )?;
    c.within(
        &format!("{key}.hold_factor"),
        w.hold_factor,
        (0.1, 2.0),
        false,
        "",
    )?;
    c.within(
        &format!("{key}.tip_length"),
        w.tip_length,
        (0.0, 5.0),
        true,
        "diameters",
    )?;
    c.within(
        &format!("{key}.breakaway"),
        w.breakaway,
        (0.0, 1.0),
        false,
        "",
    )?;
    Ok(())
}

impl ConfigFile for NailConfig {
    const FILE: &'static str = "nail.toml";

    /// Physical validity, plausible ranges, and that the selection names existing presets.
    fn validate(&self, file: &Path) -> Result<()> {
        let c = Check { file };
        for (name, n) in &self.nails {
            check_nail(&c, &format!("nails.{name}"), n)?;
        }
        for (name, w) in &self.woods {
            check_wood(&c, &format!("woods.{name}"), w)?;
        }
        let unknown = |table: &str, keys: Vec<&String>, found: &str| {
            c.fail(
                &format!("selection.{table}"),
                format!("expected one of {keys:?} (the [{table}s.*] tables), found {found:?}"),
            )
        };
        let Some(nail) = self.nails.get(&self.selection.nail) else {
            return Err(unknown(
                "nail",
                self.nails.keys().collect(),
                &self.selection.nail,
            ));
        };
        if !self.woods.contains_key(&self.selection.wood) {
            return Err(unknown(
                "wood",
                self.woods.keys().collect(),
                &self.selection.wood,
            ));
        }
        c.within(
            "selection.start_depth",
            self.selection.start_depth,
            (0.0, nail.length),
            true,
            "m (within the selected nail's length)",
        )?;
        if self.selection.start_depth >= nail.length {
            return Err(c.fail(
                "selection.start_depth",
                format!(
                    "expected less than the nail's length {} m, found {}",
                    nail.length, self.selection.start_depth
                ),
            ));
        }
        for (i, v) in self.pose.entry_point.iter().enumerate() {
            c.within(
                &format!("pose.entry_point[{i}]"),
                *v,
                (-5.0, 5.0),
                false,
                "m (world)",
            )?;
        }
        let axis = Vector3::from(self.pose.axis);
        if !axis.iter().all(|v| v.is_finite()) || axis.norm() <= 1e-9 {
            return Err(c.fail(
                "pose.axis",
                format!("expected a non-zero vector, found {:?}", self.pose.axis),
            ));
        }
        c.within(
            "quake.stiffness",
            self.quake.stiffness,
            (1e4, 1e8),
            false,
            "N/m",
        )?;
        c.within(
            "quake.damping",
            self.quake.damping,
            (0.0, 1e4),
            false,
            "N s/m",
        )?;
        c.within(
            "contact.friction",
            self.contact.friction,
            (0.0, 2.0),
            false,
            "",
        )?;
        c.within(
            "steel.youngs_modulus",
            self.steel.youngs_modulus,
            (1e9, 1e12),
            false,
            "Pa",
        )?;
        c.within(
            "steel.fixity_depth",
            self.steel.fixity_depth,
            (0.0, 10.0),
            false,
            "diameters",
        )?;
        c.within(
            "steel.bent_stiffness_fraction",
            self.steel.bent_stiffness_fraction,
            (0.0, 1.0),
            true,
            "",
        )?;
        Ok(())
    }
}

/// The resolved constants of one nail in one wood (SI units): what the resistance law, the
/// contact and the failure checks use. Built by [`NailConfig::params`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NailParams {
    /// Shank diameter `d` (m).
    pub diameter: f64,
    /// Length `L` (m): the nail is flush at embedment `L`.
    pub length: f64,
    /// Head radius (m): the face must be over it to strike.
    pub head_radius: f64,
    /// Tip resistance `F_tip` (N): Janka pressure on the shank's cross-section.
    pub tip_force: f64,
    /// Length over which the tip force builds up, `l_tip` (m).
    pub tip_length: f64,
    /// Shank driving friction per embedded length, `k_f` (N/m).
    pub drive_friction: f64,
    /// Holding (withdrawal) resistance per embedded length, `k_w` (N/m).
    pub hold_friction: f64,
    /// Breakaway `beta`: a stuck slider needs `(1 + beta) R_f` to start.
    pub breakaway: f64,
    /// Quake stiffness `k_q` (N/m).
    pub quake_stiffness: f64,
    /// Quake damping `c_q` (N s/m).
    pub quake_damping: f64,
    /// Face-head friction `mu`.
    pub friction: f64,
    /// Bending stiffness `E I` of the shank (N m^2), `I = pi d^4 / 64`.
    pub bending_stiffness: f64,
    /// Yield moment `M_y = Fyb d^3 / 6` (N m).
    pub yield_moment: f64,
    /// Depth below the surface where the shank is held for buckling (m).
    pub fixity_depth: f64,
    /// Quake stiffness of a bent nail as a fraction.
    pub bent_stiffness_fraction: f64,
    /// Embedment before the first blow (m).
    pub start_depth: f64,
    /// Where the axis enters the wood (m, world).
    pub entry_point: Vector3<f64>,
    /// Outward unit axis (world).
    pub axis: Vector3<f64>,
}

impl NailConfig {
    /// The constants of the selected nail in the selected wood.
    pub fn params(&self) -> Result<NailParams> {
        self.params_of(&self.selection.nail, &self.selection.wood)
    }

    /// The constants of nail `nail` in wood `wood` (preset names), set `selection.start_depth`
    /// deep; an error names an unknown preset or a start depth beyond the nail's length.
    pub fn params_of(&self, nail: &str, wood: &str) -> Result<NailParams> {
        let unknown = |what: &str, name: &str, keys: Vec<&String>| Error::InvalidArgument {
            what: what.into(),
            message: format!("expected one of {keys:?}, found {name:?}"),
        };
        let n = self
            .nails
            .get(nail)
            .ok_or_else(|| unknown("nail", nail, self.nails.keys().collect()))?;
        let w = self
            .woods
            .get(wood)
            .ok_or_else(|| unknown("wood", wood, self.woods.keys().collect()))?;
        let start_depth = self.selection.start_depth;
        if start_depth >= n.length {
            return Err(Error::InvalidArgument {
                what: "selection.start_depth".into(),
                message: format!(
                    "expected less than nail {nail:?}'s length {} m, found {start_depth}",
                    n.length
                ),
            });
        }
        let d = n.diameter;
        let withdrawal = WOOD_HANDBOOK_WITHDRAWAL * w.specific_gravity.powf(2.5) * d;
        Ok(NailParams {
            diameter: d,
            length: n.length,
            head_radius: 0.5 * n.head_diameter,
            tip_force: w.janka_hardness / JANKA_AREA * std::f64::consts::PI * d * d / 4.0,
            tip_length: w.tip_length * d,
            drive_friction: w.drive_factor * withdrawal,
            hold_friction: w.hold_factor * withdrawal,
            breakaway: w.breakaway,
            quake_stiffness: self.quake.stiffness,
            quake_damping: self.quake.damping,
            friction: self.contact.friction,
            bending_stiffness: self.steel.youngs_modulus * std::f64::consts::PI * d.powi(4) / 64.0,
            yield_moment: n.bending_yield * d.powi(3) / 6.0,
            fixity_depth: self.steel.fixity_depth * d,
            bent_stiffness_fraction: self.steel.bent_stiffness_fraction,
            start_depth,
            entry_point: Vector3::from(self.pose.entry_point),
            axis: Vector3::from(self.pose.axis).normalize(),
        })
    }
}

impl NailParams {
    /// The nail head's unloaded position (m, world) at embedment `depth` (m).
    pub fn head_point(&self, depth: f64) -> Vector3<f64> {
        self.entry_point + self.axis * (self.length - depth)
    }
}
