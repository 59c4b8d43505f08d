//! Strategy parameters: the default constants of Hansen (2016), Table 1.

/// The constants of one CMA-ES run, derived from the dimension n and the
/// population size lambda as in Hansen (2016) "The CMA Evolution Strategy: A
/// Tutorial", arXiv:1604.00772, Table 1 (positive recombination weights only,
/// no active CMA).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct StrategyParameters {
    /// Dimension n of the search space.
    pub n: usize,
    /// Population size lambda (default `4 + floor(3 ln n)`).
    pub lambda: usize,
    /// Parent number mu = `floor(lambda / 2)`.
    pub mu: usize,
    /// Recombination weights w_1 >= ... >= w_mu > 0, summing to one:
    /// `w_i ∝ ln((lambda + 1) / 2) - ln i`.
    pub weights: Vec<f64>,
    /// Variance effective selection mass mu_eff = `1 / sum w_i^2`.
    pub mu_eff: f64,
    /// Learning rate for the step-size path p_sigma:
    /// c_sigma = `(mu_eff + 2) / (n + mu_eff + 5)`.
    pub c_sigma: f64,
    /// Step-size damping d_sigma = `1 + 2 max(0, sqrt((mu_eff - 1) / (n + 1)) - 1) + c_sigma`.
    pub d_sigma: f64,
    /// Learning rate for the rank-one path p_c: c_c = `(4 + mu_eff/n) / (n + 4 + 2 mu_eff/n)`.
    pub c_c: f64,
    /// Rank-one learning rate c_1 = `2 / ((n + 1.3)^2 + mu_eff)`.
    pub c1: f64,
    /// Rank-mu learning rate
    /// c_mu = `min(1 - c_1, 2 (mu_eff - 2 + 1/mu_eff) / ((n + 2)^2 + mu_eff))`.
    pub c_mu: f64,
    /// E||N(0, I)|| ≈ `sqrt(n) (1 - 1/(4n) + 1/(21 n^2))`.
    pub chi_n: f64,
    /// Evaluations between two eigendecompositions of C,
    /// `lambda / ((c_1 + c_mu) n 10)` as in purecma (lazy update, O(n^2) per sample).
    pub eigen_interval: f64,
}

impl StrategyParameters {
    /// The default population size `4 + floor(3 ln n)`.
    pub fn default_lambda(n: usize) -> usize {
        4 + (3.0 * (n as f64).ln()).floor() as usize
    }

    /// Derives all constants for dimension `n >= 1` and population `lambda >= 2`.
    pub fn new(n: usize, lambda: usize) -> Self {
        let nf = n as f64;
        let mu = lambda / 2;
        let raw: Vec<f64> = (1..=mu)
            .map(|i| ((lambda as f64 + 1.0) / 2.0).ln() - (i as f64).ln())
            .collect();
        let sum: f64 = raw.iter().sum();
        let weights: Vec<f64> = raw.iter().map(|w| w / sum).collect();
        let mu_eff = 1.0 / weights.iter().map(|w| w * w).sum::<f64>();
        let c_sigma = (mu_eff + 2.0) / (nf + mu_eff + 5.0);
        let d_sigma = 1.0 + 2.0 * (((mu_eff - 1.0) / (nf + 1.0)).sqrt() - 1.0).max(0.0) + c_sigma;
        let c_c = (4.0 + mu_eff / nf) / (nf + 4.0 + 2.0 * mu_eff / nf);
        let alpha_cov = 2.0;
        let c1 = alpha_cov / ((nf + 1.3).powi(2) + mu_eff);
        let c_mu = (1.0 - c1).min(
            alpha_cov * (mu_eff - 2.0 + 1.0 / mu_eff)
                / ((nf + 2.0).powi(2) + alpha_cov * mu_eff / 2.0),
        );
        let chi_n = nf.sqrt() * (1.0 - 1.0 / (4.0 * nf) + 1.0 / (21.0 * nf * nf));
        let eigen_interval = lambda as f64 / ((c1 + c_mu) * nf * 10.0);
        Self {
            n,
            lambda,
            mu,
            weights,
            mu_eff,
            c_sigma,
            d_sigma,
            c_c,
            c1,
            c_mu,
            chi_n,
            eigen_interval,
        }
    }

    /// History length for TolFun/TolFunHist: `10 + ceil(30 n / lambda)`.
    pub fn fun_history_len(&self) -> usize {
        10 + (30 * self.n).div_ceil(self.lambda)
    }

    /// Default per-run iteration limit, as pycma: `100 + 150 (n + 3)^2 / sqrt(lambda)`.
    pub fn default_max_iterations(&self) -> usize {
        100 + (150.0 * ((self.n + 3) as f64).powi(2) / (self.lambda as f64).sqrt()) as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_for_ten_dimensions() {
        let p = StrategyParameters::new(10, StrategyParameters::default_lambda(10));
        assert_eq!(p.lambda, 10);
        assert_eq!(p.mu, 5);
        assert!((p.weights.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        assert!(p.weights.windows(2).all(|w| w[0] > w[1]));
        // mu_eff for n = 10 as computed by numpy with the same formula.
        assert!(
            (p.mu_eff - 3.1672992814107017).abs() < 1e-12,
            "{}",
            p.mu_eff
        );
        assert!((p.c1 - 2.0 / (11.3f64.powi(2) + p.mu_eff)).abs() < 1e-15);
        assert!(p.c1 + p.c_mu <= 1.0);
        assert!(p.c_sigma > 0.0 && p.c_sigma < 1.0);
        assert!(p.d_sigma >= 1.0);
        assert!((p.chi_n - 3.0847).abs() < 1e-3);
    }

    #[test]
    fn small_populations_are_valid() {
        for lambda in 2..6 {
            let p = StrategyParameters::new(1, lambda);
            assert!(p.mu >= 1);
            assert!(p.c_mu >= 0.0 && p.c1 > 0.0 && p.c1 + p.c_mu <= 1.0);
        }
    }
}
