//! The QPs of the pulse refinement (clarabel): one sequential-QP step of a minimax objective on a
//! linearized response, and the projection of a pulse onto the torque and rate limits.
//!
//! Pulse `u` (N m per tick, `n` values). Limits: `|u_k| <= u_max` (the joint's torque limit),
//! `|u_{k+1} - u_k| <= rate_max` (the rate limiter, N m per tick) and, with `zero_ends`, the
//! steps from zero before the window and back to zero after it, `|u_0|, |u_{n-1}| <= rate_max`.
//!
//! The step: with groups `j` of linearized rows `a_r + g_r . d` (e.g. a joint's torque in the
//! ticks near its peak) and the delivered figure `f + g_f . d`,
//!
//! ```text
//! minimize    sum_j w_j s_j + M e + (mu / 2) |d|^2
//! subject to  -s_j <= a_r + g_r . d <= s_j          (every row r of group j: s_j >= its peak)
//!             |f + g_f . d - target| <= band + e,  e >= 0   (the figure held at the target)
//!             u + d within the limits,  |d_k| <= rho     (trust region)
//! ```
//!
//! The slack `e` (weight `M`, large) keeps the QP feasible when the band cannot be reached
//! within the trust region; `d = 0` is then always feasible if `u` is.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

use crate::error::Error;

/// A linearized scalar response: value and gradient with respect to the pulse values.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// Value at the linearization point.
    pub value: f64,
    /// Gradient (one entry per pulse value).
    pub gradient: Vec<f64>,
}

/// Rows whose largest magnitude is one term of the objective, with its weight.
#[derive(Clone, Debug, PartialEq)]
pub struct Group {
    /// Weight `w_j` (>= 0).
    pub weight: f64,
    /// The rows.
    pub rows: Vec<Row>,
}

/// The linearized response of one strike.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearModel {
    /// The objective's groups.
    pub groups: Vec<Group>,
    /// The delivered figure (e.g. peak force relative to the target).
    pub figure: Row,
}

/// Limits on the pulse.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PulseLimits {
    /// `|u_k| <= u_max` (N m).
    pub u_max: f64,
    /// `|u_{k+1} - u_k| <= rate_max` (N m per tick).
    pub rate_max: f64,
    /// Also `|u_0|, |u_{n-1}| <= rate_max` (the pulse starts from and returns to zero).
    pub zero_ends: bool,
}

/// One step's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepSettings {
    /// The figure's target.
    pub target: f64,
    /// Allowed `|figure - target|` in the linear model.
    pub band: f64,
    /// Trust-region radius `rho` (N m, per value).
    pub trust_radius: f64,
    /// Weight `M` of the band's slack per unit of the figure.
    pub slack_weight: f64,
    /// Proximal weight `mu` (per N m^2; small, makes the QP strictly convex).
    pub proximal: f64,
}

/// Collects `A x <= b` rows as triplets.
struct Ineq {
    ri: Vec<usize>,
    ci: Vec<usize>,
    v: Vec<f64>,
    b: Vec<f64>,
}

impl Ineq {
    fn new() -> Self {
        Self {
            ri: Vec::new(),
            ci: Vec::new(),
            v: Vec::new(),
            b: Vec::new(),
        }
    }

    fn push(&mut self, coeffs: impl IntoIterator<Item = (usize, f64)>, rhs: f64) {
        let r = self.b.len();
        for (c, v) in coeffs {
            if v != 0.0 {
                self.ri.push(r);
                self.ci.push(c);
                self.v.push(v);
            }
        }
        self.b.push(rhs);
    }

    /// `lo <= sum coeffs x <= hi`.
    fn push_range(&mut self, coeffs: &[(usize, f64)], lo: f64, hi: f64) {
        self.push(coeffs.iter().copied(), hi);
        self.push(coeffs.iter().map(|&(c, v)| (c, -v)), -lo);
    }

    /// The limits of the pulse `u + d`, `d` being columns `0..n`.
    fn pulse_limits(&mut self, u: &[f64], lim: &PulseLimits) {
        let n = u.len();
        for (k, &uk) in u.iter().enumerate() {
            self.push_range(&[(k, 1.0)], -lim.u_max - uk, lim.u_max - uk);
        }
        for k in 0..n.saturating_sub(1) {
            let du = u[k + 1] - u[k];
            self.push_range(
                &[(k + 1, 1.0), (k, -1.0)],
                -lim.rate_max - du,
                lim.rate_max - du,
            );
        }
        if lim.zero_ends && n > 0 {
            for k in [0, n - 1] {
                self.push_range(&[(k, 1.0)], -lim.rate_max - u[k], lim.rate_max - u[k]);
            }
        }
    }

    fn solve(self, nx: usize, p: CscMatrix<f64>, q: &[f64]) -> Result<Vec<f64>, Error> {
        let m = self.b.len();
        let a = CscMatrix::new_from_triplets(m, nx, self.ri, self.ci, self.v);
        let cones = [SupportedConeT::NonnegativeConeT(m)];
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .build()
            .expect("valid clarabel settings");
        let mut solver = DefaultSolver::new(&p, q, &a, &self.b, &cones, settings)
            .map_err(|e| Error::Qp(format!("setup: {e:?}")))?;
        solver.solve();
        let status = solver.solution.status;
        if !matches!(status, SolverStatus::Solved | SolverStatus::AlmostSolved) {
            return Err(Error::Qp(format!("status {status:?}")));
        }
        Ok(solver.solution.x.clone())
    }
}

fn diagonal(weights: &[f64]) -> CscMatrix<f64> {
    let n = weights.len();
    let idx: Vec<usize> = (0..n).filter(|&i| weights[i] != 0.0).collect();
    let v = idx.iter().map(|&i| weights[i]).collect();
    CscMatrix::new_from_triplets(n, n, idx.clone(), idx, v)
}

/// The pulse nearest to `u` (least squares) within `lim`.
pub fn project(u: &[f64], lim: &PulseLimits) -> Result<Vec<f64>, Error> {
    let n = u.len();
    let mut ineq = Ineq::new();
    ineq.pulse_limits(u, lim);
    // minimize |d|^2 / 2: the projection is u + d.
    let d = ineq.solve(n, diagonal(&vec![1.0; n]), &vec![0.0; n])?;
    let mut v: Vec<f64> = u.iter().zip(&d).map(|(a, b)| a + b).collect();
    // Interior-point solutions sit within the solver tolerance of the constraints: clip the
    // round-off so the table holds the limits exactly.
    clip_to_limits(&mut v, lim);
    Ok(v)
}

/// Removes violations of `lim` up to round-off (sub-1e-6 N m) from `v`, keeping it feasible.
pub fn clip_to_limits(v: &mut [f64], lim: &PulseLimits) {
    let n = v.len();
    for x in v.iter_mut() {
        *x = x.clamp(-lim.u_max, lim.u_max);
    }
    if n == 0 {
        return;
    }
    // Forward and backward passes of the rate limit (each only moves a value towards its
    // neighbour, by at most the round-off of the solution).
    let (lo0, hi0) = if lim.zero_ends {
        (-lim.rate_max, lim.rate_max)
    } else {
        (f64::NEG_INFINITY, f64::INFINITY)
    };
    v[0] = v[0].clamp(lo0, hi0);
    for k in 1..n {
        v[k] = v[k].clamp(v[k - 1] - lim.rate_max, v[k - 1] + lim.rate_max);
    }
    v[n - 1] = v[n - 1].clamp(lo0, hi0);
    for k in (0..n - 1).rev() {
        v[k] = v[k].clamp(v[k + 1] - lim.rate_max, v[k + 1] + lim.rate_max);
    }
}

/// One sequential-QP step from `u` on the linear model `m`: the change `d` of the pulse.
pub fn step(
    u: &[f64],
    m: &LinearModel,
    lim: &PulseLimits,
    s: &StepSettings,
) -> Result<Vec<f64>, Error> {
    let n = u.len();
    let ng = m.groups.len();
    let check = |what: &'static str, len: usize| {
        if len == n {
            Ok(())
        } else {
            Err(Error::DimensionMismatch {
                what,
                expected: n,
                found: len,
            })
        }
    };
    check("figure gradient", m.figure.gradient.len())?;
    for g in &m.groups {
        for r in &g.rows {
            check("row gradient", r.gradient.len())?;
        }
    }
    // Columns: d (n), s_j (ng), e (1).
    let nx = n + ng + 1;
    let e = n + ng;
    let mut ineq = Ineq::new();
    for (j, g) in m.groups.iter().enumerate() {
        for r in &g.rows {
            let row = |sign: f64| {
                r.gradient
                    .iter()
                    .enumerate()
                    .map(move |(k, v)| (k, sign * v))
                    .chain(std::iter::once((n + j, -1.0)))
            };
            ineq.push(row(1.0), -r.value);
            ineq.push(row(-1.0), r.value);
        }
    }
    let f = &m.figure;
    let grad = |sign: f64| {
        f.gradient
            .iter()
            .enumerate()
            .map(move |(k, v)| (k, sign * v))
            .chain(std::iter::once((e, -1.0)))
    };
    ineq.push(grad(1.0), s.target + s.band - f.value);
    ineq.push(grad(-1.0), f.value - (s.target - s.band));
    ineq.push([(e, -1.0)], 0.0);
    ineq.pulse_limits(u, lim);
    for k in 0..n {
        ineq.push_range(&[(k, 1.0)], -s.trust_radius, s.trust_radius);
    }
    let mut q = vec![0.0; nx];
    for (j, g) in m.groups.iter().enumerate() {
        q[n + j] = g.weight;
    }
    q[e] = s.slack_weight;
    let mut p = vec![s.proximal; n];
    p.extend(std::iter::repeat_n(0.0, ng + 1));
    let x = ineq.solve(nx, diagonal(&p), &q)?;
    // Keep u + d within the limits exactly (round-off of the interior-point solution).
    let mut v: Vec<f64> = u.iter().zip(&x[..n]).map(|(a, b)| a + b).collect();
    clip_to_limits(&mut v, lim);
    Ok(v.iter().zip(u).map(|(a, b)| a - b).collect())
}
