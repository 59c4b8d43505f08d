//! The points a renderer draws: the arm's link frames by forward kinematics, the hammer and the
//! load cell (for `render_mode="rgb_array"`; the rasterizer is in Python).

use crate::model::{DOF, JointVec, Kinematics};
use crate::sim::SimConfig;

/// Points of the scene at joint angles `q` (m, world): the base, link frames 1-7, the flange,
/// the hammer's head center and face center, the load cell's surface center and the tip of its
/// unit normal, and as the last row the plate's half extents (x, y) and its thickness.
pub fn scene_points(cfg: &SimConfig, q: &JointVec) -> [[f64; 3]; 14] {
    let k = Kinematics::new(&cfg.robot, q);
    let mut pts = [[0.0; 3]; 14];
    for i in 0..DOF {
        let p = k.links[i].translation.vector;
        pts[1 + i] = [p.x, p.y, p.z];
    }
    let f = k.flange.translation.vector;
    pts[8] = [f.x, f.y, f.z];
    let head = k.flange.transform_point(&cfg.hammer.head_center().into());
    let face = k.flange.transform_point(&cfg.hammer.face_center().into());
    pts[9] = [head.x, head.y, head.z];
    pts[10] = [face.x, face.y, face.z];
    let lc = &cfg.loadcell;
    let c = lc.surface_pose().translation.vector;
    let n = c + lc.normal();
    pts[11] = [c.x, c.y, c.z];
    pts[12] = [n.x, n.y, n.z];
    let s = lc.plate.size;
    pts[13] = [0.5 * s[0], 0.5 * s[1], s[2]];
    pts
}
