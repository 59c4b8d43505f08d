//! The state of one CMA-ES run (between two restarts) and its update equations.

use nalgebra::{DMatrix, DVector, SymmetricEigen};

use super::options::Options;
use super::parameters::StrategyParameters;
use super::termination::History;

/// Distribution and path state of one run, in Hansen's (2016) notation.
#[derive(Clone, Debug)]
pub(crate) struct Run {
    /// Strategy constants for (n, lambda).
    pub params: StrategyParameters,
    /// Generation limit of this run (`Options::max_iterations` or pycma's default).
    pub max_iterations: usize,
    /// Distribution mean m (unreflected; may lie outside the box).
    pub mean: DVector<f64>,
    /// Step size sigma.
    pub sigma: f64,
    /// Covariance matrix C (symmetric positive definite, n x n).
    pub c: DMatrix<f64>,
    /// Eigenvectors B of C (columns), from the last eigendecomposition.
    pub b: DMatrix<f64>,
    /// Square roots D of the eigenvalues of C, from the last eigendecomposition.
    pub d: DVector<f64>,
    /// Conjugate evolution path p_sigma (step-size control).
    pub p_sigma: DVector<f64>,
    /// Evolution path p_c (rank-one update of C).
    pub p_c: DVector<f64>,
    /// Generations completed in this run.
    pub generation: usize,
    /// Evaluations done in this run.
    pub evaluations: usize,
    /// Value of `evaluations` at the last eigendecomposition.
    pub eigen_evaluations: usize,
    /// Best and median f of each generation.
    pub history: History,
    /// Best finite f of this run (`+inf` if none yet).
    pub best_f: f64,
}

impl Run {
    /// A fresh run: m = x0, sigma = sigma0, C = B = I, D = 1, p_sigma = p_c = 0.
    pub fn new(x0: &[f64], sigma0: f64, lambda: usize, options: &Options) -> Self {
        let n = x0.len();
        let params = StrategyParameters::new(n, lambda);
        let max_iterations = options
            .max_iterations
            .unwrap_or_else(|| params.default_max_iterations());
        Self {
            params,
            max_iterations,
            mean: DVector::from_column_slice(x0),
            sigma: sigma0,
            c: DMatrix::identity(n, n),
            b: DMatrix::identity(n, n),
            d: DVector::from_element(n, 1.0),
            p_sigma: DVector::zeros(n),
            p_c: DVector::zeros(n),
            generation: 0,
            evaluations: 0,
            eigen_evaluations: 0,
            history: History::default(),
            best_f: f64::INFINITY,
        }
    }

    /// The sample `m + sigma B (D ∘ z)` for a standard normal z.
    pub fn sample(&self, z: &DVector<f64>) -> DVector<f64> {
        &self.mean + self.sigma * (&self.b * z.component_mul(&self.d))
    }

    /// One generation of Hansen (2016), eqs. (39)–(47), given the unreflected
    /// samples and their indices sorted by f (best first).
    pub fn update(&mut self, samples: &[Vec<f64>], order: &[usize]) {
        let p = &self.params;
        let n = p.n as f64;
        let sigma = self.sigma;
        self.evaluations += samples.len();
        self.generation += 1;

        // Selection and recombination: y_i = (x_i:lambda - m) / sigma, y_w = sum w_i y_i.
        let ys: Vec<DVector<f64>> = order[..p.mu]
            .iter()
            .map(|&i| (DVector::from_column_slice(&samples[i]) - &self.mean) / sigma)
            .collect();
        let mut y_w = DVector::zeros(p.n);
        for (w, y) in p.weights.iter().zip(&ys) {
            y_w.axpy(*w, y, 1.0);
        }
        self.mean.axpy(sigma, &y_w, 1.0); // c_m = 1

        // Step-size path with C^{-1/2} y_w = B D^{-1} B^T y_w.
        let c_inv_sqrt_y_w = &self.b * self.b.tr_mul(&y_w).component_div(&self.d);
        let cs = p.c_sigma;
        self.p_sigma *= 1.0 - cs;
        self.p_sigma
            .axpy((cs * (2.0 - cs) * p.mu_eff).sqrt(), &c_inv_sqrt_y_w, 1.0);
        let ps_norm = self.p_sigma.norm();

        // Stall the rank-one path while ||p_sigma|| is large (h_sigma).
        let decay = 1.0 - (1.0 - cs).powi(2 * self.generation.min(1 << 20) as i32);
        let h_sigma = ps_norm / decay.sqrt() < (1.4 + 2.0 / (n + 1.0)) * p.chi_n;
        let cc = p.c_c;
        self.p_c *= 1.0 - cc;
        if h_sigma {
            self.p_c
                .axpy((cc * (2.0 - cc) * p.mu_eff).sqrt(), &y_w, 1.0);
        }

        // C <- (1 + c1 delta(h) - c1 - c_mu) C + c1 p_c p_c^T + c_mu sum w_i y_i y_i^T.
        let delta_h = if h_sigma { 0.0 } else { cc * (2.0 - cc) };
        let keep = 1.0 + p.c1 * delta_h - p.c1 - p.c_mu;
        self.c.ger(p.c1, &self.p_c, &self.p_c, keep);
        for (w, y) in p.weights.iter().zip(&ys) {
            self.c.ger(p.c_mu * w, y, y, 1.0);
        }

        // Cumulative step-size adaptation (CSA), the exponent capped at 1.
        self.sigma *= ((cs / p.d_sigma) * (ps_norm / p.chi_n - 1.0))
            .min(1.0)
            .exp();

        if (self.evaluations - self.eigen_evaluations) as f64 > p.eigen_interval {
            self.decompose();
        }
    }

    /// C = B D^2 B^T, after symmetrizing C. A non-finite C yields D = NaN, which
    /// the ConditionCov rule reports.
    fn decompose(&mut self) {
        self.eigen_evaluations = self.evaluations;
        let n = self.params.n;
        for i in 0..n {
            for j in 0..i {
                let v = 0.5 * (self.c[(i, j)] + self.c[(j, i)]);
                self.c[(i, j)] = v;
                self.c[(j, i)] = v;
            }
        }
        if !self.c.iter().all(|v| v.is_finite()) {
            self.d.fill(f64::NAN);
            return;
        }
        let eig = SymmetricEigen::new(self.c.clone());
        self.b = eig.eigenvectors;
        // A non-positive eigenvalue gives D_i = 0: infinite condition number.
        self.d = eig.eigenvalues.map(|l| l.max(0.0).sqrt());
    }

    /// Condition number of C, `(max D / min D)^2` (NaN after a numerical breakdown).
    pub fn condition(&self) -> f64 {
        if self.d.iter().any(|v| v.is_nan()) {
            return f64::NAN;
        }
        (self.d.max() / self.d.min()).powi(2)
    }
}
