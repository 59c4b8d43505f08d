//! Backward-in-time planning of the paper's hammering motion (Section III-A to III-C).
//!
//! Inputs: the planned impact time `T_h`, the target pose of the hammer face (on the load cell),
//! from which the impact posture `q_t` is computed ([`solve_ik`]), and the desired hammer-tip
//! velocity `v_t` (world frame, rows `[vx, vy, vz, wx, wy, wz]`, m/s and rad/s).
//!
//! - M2, the strike (Eq. 6-13): `qd_t` from the face Jacobian with joint 7 at zero velocity and
//!   the chosen joints locked ([`strike_velocity`], a clarabel QP), then
//!   `q_d(t) = qd_t (t - T_b) + q_ini`, `q_ini = q_t - qd_t (T_s - T_b)`.
//! - M1, the backswing (Eq. 15-23): a cubic from rest at `q_ini` back to `q_ini` with velocity
//!   `qd_t`, `q_d = b tau^3 + c tau^2 + q_ini`, `b = qd_t / D^2`, `c = -qd_t / D`, `d = 0`.
//!
//! **Time mapping.** The paper's timeline starts with a 0.2 s positioning phase and ends M1 at
//! `T_b = 0.7 s` ("a duration for M1 of 0.5 s"). Its Eq. (15) counts `t` from the start of M1
//! and uses `T_b` for M1's end. We keep absolute time `t` (s from the episode start) and write
//! Eq. (15)-(23) with `tau = t - T_p` (`T_p` = end of the positioning phase, 0.2 s) and the M1
//! duration `D = T_b - T_p` in place of the paper's `T_b` in Eq. (18), (20)-(22). The
//! positioning phase holds `q_ini` at rest (the episode starts there).

use nalgebra::{DMatrix, DVector, Matrix3, Rotation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::hammer::HammerParams;
use crate::model::{DOF, Jacobian, JointVec, Kinematics, RobotModel};

/// The planned times of the motion (s, from the episode start).
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Timing {
    /// End of the initial positioning phase `T_p` (hold `q_ini`), start of M1. Paper: 0.2 s.
    pub t_p: f64,
    /// End of M1, start of M2 `T_b`. Paper: 0.7 s.
    pub t_b: f64,
    /// Planned end of M2 `T_s` (the posture reaches `q_t`). Paper: 0.85 s.
    pub t_s: f64,
    /// Planned impact time `T_h` (the pulse is timed from it). Paper: `T_h = T_s` = 0.85 s.
    pub t_h: f64,
    /// Planned end of M3 `T_l` (the lift-up PD ramp reaches full gain). Paper: 1.15 s.
    pub t_l: f64,
}

impl Default for Timing {
    /// The paper's timeline (Section IV-A).
    fn default() -> Self {
        Self {
            t_p: 0.2,
            t_b: 0.7,
            t_s: 0.85,
            t_h: 0.85,
            t_l: 1.15,
        }
    }
}

impl Timing {
    /// `0 <= T_p < T_b < T_s <= T_l`, `T_b < T_h < T_l`; the failing condition as a message.
    pub fn check(&self) -> std::result::Result<(), String> {
        let ok = self.t_p >= 0.0
            && self.t_p < self.t_b
            && self.t_b < self.t_s
            && self.t_s <= self.t_l
            && self.t_h > self.t_b
            && self.t_h < self.t_l;
        if ok
            && [self.t_p, self.t_b, self.t_s, self.t_h, self.t_l]
                .iter()
                .all(|v| v.is_finite())
        {
            Ok(())
        } else {
            Err(format!(
                "expected 0 <= t_p < t_b < t_s <= t_l and t_b < t_h < t_l, found t_p = {}, \
                 t_b = {}, t_s = {}, t_h = {}, t_l = {}",
                self.t_p, self.t_b, self.t_s, self.t_h, self.t_l
            ))
        }
    }
}

/// A row of the task velocity `v_t` (Eq. 6-7).
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum TaskRow {
    /// Linear x (m/s).
    Vx,
    /// Linear y (m/s).
    Vy,
    /// Linear z (m/s).
    Vz,
    /// Angular x (rad/s).
    Wx,
    /// Angular y (rad/s).
    Wy,
    /// Angular z (rad/s).
    Wz,
}

impl TaskRow {
    /// Row of the `[v; w]` Jacobian and index into `v_t`.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The rows Eq. (7) enforces: all but `omega_y`, which Eq. (7b) trades for `qd_t,7 = 0`.
    pub const PAPER: [TaskRow; 5] = [
        TaskRow::Vx,
        TaskRow::Vy,
        TaskRow::Vz,
        TaskRow::Wx,
        TaskRow::Wz,
    ];
}

/// World position (m) and orientation of the hammer face frame (= flange orientation) at `q`.
pub fn face_pose(
    robot: &RobotModel,
    hammer: &HammerParams,
    q: &JointVec,
) -> (Vector3<f64>, UnitQuaternion<f64>) {
    let k = Kinematics::new(robot, q);
    (
        k.flange
            .transform_point(&hammer.face_center().into())
            .coords,
        UnitQuaternion::from_rotation_matrix(&k.flange.rotation),
    )
}

/// 6x7 world-aligned Jacobian `[v; w]` of the hammer face center at `q` (the paper's `J(q)`).
pub fn face_jacobian(robot: &RobotModel, hammer: &HammerParams, q: &JointVec) -> Jacobian {
    let k = Kinematics::new(robot, q);
    let p = k
        .flange
        .transform_point(&hammer.face_center().into())
        .coords;
    k.point_jacobian(&p)
}

/// Orientation of the face frame (flange axes) for a strike onto a plate with outward normal
/// `normal` (world): flange `+x` = `normal` (the face, the head's `-x` side, points into the
/// plate), flange `+y` (the handle) = `handle` made orthogonal to it, `z = x × y`.
pub fn face_orientation(
    normal: &Vector3<f64>,
    handle: &Vector3<f64>,
) -> Result<UnitQuaternion<f64>> {
    let x = normal.normalize();
    let y = handle - x * x.dot(handle);
    if !(y.norm() > 1e-6 && x.iter().all(|v| v.is_finite())) {
        return Err(Error::Infeasible(format!(
            "the handle direction {handle:?} is parallel to the plate normal {normal:?}"
        )));
    }
    let y = y.normalize();
    let z = x.cross(&y);
    let m = Matrix3::from_columns(&[x, y, z]);
    Ok(UnitQuaternion::from_rotation_matrix(
        &Rotation3::from_matrix_unchecked(m),
    ))
}

/// Settings of [`solve_ik`].
#[derive(Clone, Debug)]
pub struct IkOptions {
    /// 1-based joints the IK may move; the others stay at `q_default`.
    pub joints: Vec<usize>,
    /// Weight of the orientation rows (m/rad) against the position rows.
    pub orientation_weight: f64,
    /// Damping `lambda` of the damped least squares (m).
    pub damping: f64,
    /// Accepted position residual (m).
    pub tol_position: f64,
    /// Accepted orientation residual (rad).
    pub tol_orientation: f64,
    /// Iteration limit.
    pub max_iter: usize,
}

impl Default for IkOptions {
    fn default() -> Self {
        Self {
            joints: vec![2, 4, 7],
            orientation_weight: 0.1,
            damping: 1e-3,
            tol_position: 2e-5,
            tol_orientation: 2e-3,
            max_iter: 200,
        }
    }
}

/// The impact posture `q_t` (rad): damped least squares (Levenberg-Marquardt) on the face
/// position error (m, world) and orientation error (rotation vector, rad, world) over the joints
/// `opts.joints`, starting from `q_default` and holding its other joints. Fails with
/// [`Error::Infeasible`] when the residual exceeds the tolerances (target out of reach of these
/// joints) or the solution leaves the joint limits.
pub fn solve_ik(
    robot: &RobotModel,
    hammer: &HammerParams,
    q_default: &JointVec,
    p_target: &Vector3<f64>,
    r_target: &UnitQuaternion<f64>,
    opts: &IkOptions,
) -> Result<JointVec> {
    let cols: Vec<usize> = opts.joints.iter().map(|j| j - 1).collect();
    if cols.is_empty() || cols.iter().any(|&c| c >= DOF) {
        return Err(Error::InvalidArgument {
            what: "ik joints".into(),
            message: format!("expected joint numbers in 1..=7, found {:?}", opts.joints),
        });
    }
    let n = cols.len();
    let w = opts.orientation_weight;
    let residual = |q: &JointVec| {
        let (p, r) = face_pose(robot, hammer, q);
        let ep = p_target - p;
        let eo = (r_target * r.inverse()).scaled_axis();
        (ep, eo)
    };
    let mut q = *q_default;
    let mut lambda = opts.damping;
    let cost = |ep: &Vector3<f64>, eo: &Vector3<f64>| ep.norm_squared() + w * w * eo.norm_squared();
    let (mut ep, mut eo) = residual(&q);
    for _ in 0..opts.max_iter {
        let jac = face_jacobian(robot, hammer, &q);
        let a = DMatrix::from_fn(6, n, |r, c| {
            let s = if r < 3 { 1.0 } else { w };
            s * jac[(r, cols[c])]
        });
        let e = DVector::from_iterator(6, ep.iter().copied().chain(eo.iter().map(|v| w * v)));
        let lhs = a.transpose() * &a + DMatrix::identity(n, n) * (lambda * lambda);
        let Some(dq) = lhs.lu().solve(&(a.transpose() * &e)) else {
            break;
        };
        let mut q_new = q;
        for (c, &j) in cols.iter().enumerate() {
            q_new[j] += dq[c];
        }
        let (ep_new, eo_new) = residual(&q_new);
        if cost(&ep_new, &eo_new) < cost(&ep, &eo) {
            q = q_new;
            ep = ep_new;
            eo = eo_new;
            lambda = (lambda * 0.5).max(1e-9);
            if dq.norm() < 1e-13 {
                break;
            }
        } else {
            lambda *= 4.0;
            if lambda > 1e3 {
                break;
            }
        }
    }
    if ep.norm() > opts.tol_position || eo.norm() > opts.tol_orientation {
        return Err(Error::Infeasible(format!(
            "the face target {:?} m cannot be reached with joints {:?} (residual {:.3e} m, \
             {:.3e} rad)",
            p_target.as_slice(),
            opts.joints,
            ep.norm(),
            eo.norm()
        )));
    }
    if let Some(m) = robot.position_limit_violation(&q) {
        return Err(Error::Infeasible(format!(
            "the impact posture leaves the joint limits: {m}"
        )));
    }
    Ok(q)
}

/// The joint velocities at impact `qd_t` (rad/s) for the face velocity `v_t` (Eq. 6-7): the
/// minimum-norm `qd` subject to the task rows `rows` of `J(q_t) qd = v_t`, zero velocity at
/// every joint not in `joints` (joint 7 always: `qd_t,7 = 0`, Eq. 7b) and the FR3 joint-velocity
/// limits `|qd_i| <= qd_max,i`; a QP solved with clarabel.
///
/// The task rows are first reduced to their row space (the rows a locked posture makes
/// identically zero drop out). Errors ([`Error::Infeasible`]): the requested velocity is not in
/// the range of the selected columns (a singular posture or too few joints), or the limits
/// exclude it. Where Eq. (7c) applies (joints 1, 2, 3, 4, 6 free, the five rows of
/// [`TaskRow::PAPER`], a non-singular square system), the QP's unique feasible point is (7c).
pub fn strike_velocity(
    robot: &RobotModel,
    hammer: &HammerParams,
    q_t: &JointVec,
    v_t: &[f64; 6],
    rows: &[TaskRow],
    joints: &[usize],
) -> Result<JointVec> {
    if joints.contains(&7) {
        return Err(Error::InvalidArgument {
            what: "strike joints".into(),
            message: "joint 7 is held at zero velocity until the pulse (Eq. 7b); remove it".into(),
        });
    }
    if joints.is_empty() || joints.iter().any(|&j| j == 0 || j > DOF) || rows.is_empty() {
        return Err(Error::InvalidArgument {
            what: "strike joints".into(),
            message: format!("expected joint numbers in 1..=6 and task rows, found {joints:?}"),
        });
    }
    let jac = face_jacobian(robot, hammer, q_t);
    let cols: Vec<usize> = joints.iter().map(|j| j - 1).collect();
    let (m, n) = (rows.len(), cols.len());
    let a = DMatrix::from_fn(m, n, |r, c| jac[(rows[r].index(), cols[c])]);
    let b = DVector::from_fn(m, |r, _| v_t[rows[r].index()]);
    // Row space of A: U_r^T A x = U_r^T b, and the least-squares residual says whether b is
    // reachable at all.
    let svd = a.clone().svd(true, true);
    let s_max = svd.singular_values.max();
    let tol = 1e-9 * s_max.max(1.0);
    let x_ls = svd
        .solve(&b, tol)
        .map_err(|e| Error::Infeasible(e.to_string()))?;
    let resid = (&a * &x_ls - &b).norm();
    if resid > 1e-9 + 1e-6 * b.norm() {
        return Err(Error::Infeasible(format!(
            "singular posture: joints {joints:?} cannot give the task velocity {:?} at q_t \
             (residual {resid:.3e}; singular values {:?})",
            b.as_slice(),
            svd.singular_values.as_slice()
        )));
    }
    let u = svd.u.as_ref().expect("u computed");
    let keep: Vec<usize> = (0..svd.singular_values.len())
        .filter(|&i| svd.singular_values[i] > tol)
        .collect();
    let r = keep.len();
    let qd_max = robot.qd_max();
    // Clarabel: min 1/2 x^T P x + q^T x  s.t.  A x + s = b, s in K.
    let (mut ri, mut ci, mut vals) = (Vec::new(), Vec::new(), Vec::new());
    let mut bq = Vec::with_capacity(r + 2 * n);
    for (k, &i) in keep.iter().enumerate() {
        let ui = u.column(i);
        for c in 0..n {
            let v = ui.dot(&a.column(c));
            if v != 0.0 {
                ri.push(k);
                ci.push(c);
                vals.push(v);
            }
        }
        bq.push(ui.dot(&b));
    }
    for c in 0..n {
        ri.push(r + c);
        ci.push(c);
        vals.push(1.0);
        ri.push(r + n + c);
        ci.push(c);
        vals.push(-1.0);
    }
    for _ in 0..2 {
        bq.extend(cols.iter().map(|&j| qd_max[j]));
    }
    use clarabel::algebra::CscMatrix;
    use clarabel::solver::{
        DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
    };
    let p = CscMatrix::<f64>::identity(n);
    let aq = CscMatrix::new_from_triplets(r + 2 * n, n, ri, ci, vals);
    let cones = [
        SupportedConeT::ZeroConeT(r),
        SupportedConeT::NonnegativeConeT(2 * n),
    ];
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-12)
        .tol_gap_rel(1e-12)
        .tol_feas(1e-12)
        .build()
        .expect("valid clarabel settings");
    let mut solver = DefaultSolver::new(&p, &vec![0.0; n], &aq, &bq, &cones, settings)
        .map_err(|e| Error::Infeasible(format!("strike QP setup: {e:?}")))?;
    solver.solve();
    let status = solver.solution.status;
    if !matches!(status, SolverStatus::Solved | SolverStatus::AlmostSolved) {
        let over: Vec<String> = cols
            .iter()
            .enumerate()
            .filter(|&(c, &j)| x_ls[c].abs() > qd_max[j])
            .map(|(c, &j)| format!("joint {} needs {:.3} rad/s > {}", j + 1, x_ls[c], qd_max[j]))
            .collect();
        return Err(Error::Infeasible(format!(
            "the task velocity {:?} exceeds the joint-velocity limits ({}; QP status {status:?})",
            b.as_slice(),
            over.join(", ")
        )));
    }
    let mut qd = JointVec::zeros();
    for (c, &j) in cols.iter().enumerate() {
        qd[j] = solver.solution.x[c];
    }
    Ok(qd)
}

/// The planned joint trajectory of the positioning phase, M1 and M2 (Eq. 8-23).
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// The times.
    pub timing: Timing,
    /// Joint angles at the planned impact `q_t` (rad).
    pub q_t: JointVec,
    /// Joint velocities at the planned impact `qd_t` (rad/s); M2's `a` (Eq. 12).
    pub qd_t: JointVec,
    /// Initial posture `q_ini = q_t - qd_t (T_s - T_b)` (rad, Eq. 13).
    pub q_ini: JointVec,
    /// Cubic coefficient `b = qd_t / D^2` (Eq. 21, `D = T_b - T_p`).
    pub b: JointVec,
    /// Quadratic coefficient `c = -qd_t / D` (Eq. 22); `d = 0` (Eq. 23).
    pub c: JointVec,
}

impl Plan {
    /// Plans backward from (`q_t`, `qd_t`) at the times `timing`.
    pub fn new(timing: Timing, q_t: JointVec, qd_t: JointVec) -> Result<Self> {
        timing.check().map_err(|m| Error::InvalidArgument {
            what: "timing".into(),
            message: m,
        })?;
        let q_ini = q_t - qd_t * (timing.t_s - timing.t_b);
        let d = timing.t_b - timing.t_p;
        Ok(Self {
            timing,
            q_t,
            qd_t,
            q_ini,
            b: qd_t / (d * d),
            c: -qd_t / d,
        })
    }

    /// Desired `(q_d, qd_d)` at absolute time `t` (s): `q_ini` at rest before `T_p`; Eq. (15-16)
    /// with `tau = t - T_p` on `[T_p, T_b)`; Eq. (8-9) from `T_b` on (extrapolated past `T_s`
    /// until the M3 switch, so a late contact still meets a constant-velocity hammer).
    pub fn desired(&self, t: f64) -> (JointVec, JointVec) {
        let tm = &self.timing;
        if t < tm.t_p {
            (self.q_ini, JointVec::zeros())
        } else if t < tm.t_b {
            let tau = t - tm.t_p;
            (
                self.b * (tau * tau * tau) + self.c * (tau * tau) + self.q_ini,
                self.b * (3.0 * tau * tau) + self.c * (2.0 * tau),
            )
        } else {
            (self.qd_t * (t - tm.t_b) + self.q_ini, self.qd_t)
        }
    }
}
