//! Termination reasons and the f-value histories behind TolFun, TolFunHist and
//! stagnation.

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};

/// Why a run (or the whole optimization) stopped. Names follow pycma's
/// `termination_criteria`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[non_exhaustive]
pub enum Termination {
    /// Global: the evaluation budget `max_fevals` is used up.
    MaxFevals,
    /// Local: the run reached `max_iterations` generations.
    MaxIter,
    /// Global: the best f so far is `<= target_f`.
    TargetF,
    /// Local TolFun: the f values of the generation and the recent best f values
    /// span less than `tol_fun`.
    TolFun,
    /// Local TolFunHist: the recent best f values span less than `tol_fun_hist`.
    TolFunHist,
    /// Local TolX: all of `sigma |p_c|` and `sigma sqrt(diag C)` are below `tol_x`.
    TolX,
    /// Local TolUpSigma: sigma grew by more than `tol_up_sigma` (divergence).
    TolUpSigma,
    /// Local: the best and median f values stagnated (Hansen 2016, B.3).
    Stagnation,
    /// Local ConditionCov: the condition number of C exceeds `tol_condition`,
    /// or C lost positive definiteness or finiteness numerically.
    ConditionCov,
    /// Global: the progress callback asked to stop.
    Callback,
}

impl Termination {
    /// Whether the rule ends only the current run, so that an IPOP restart may follow.
    pub fn is_local(self) -> bool {
        !matches!(self, Self::MaxFevals | Self::TargetF | Self::Callback)
    }
}

impl std::fmt::Display for Termination {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let s = match self {
            Self::MaxFevals => "maxfevals",
            Self::MaxIter => "maxiter",
            Self::TargetF => "ftarget",
            Self::TolFun => "tolfun",
            Self::TolFunHist => "tolfunhist",
            Self::TolX => "tolx",
            Self::TolUpSigma => "tolupsigma",
            Self::Stagnation => "tolstagnation",
            Self::ConditionCov => "conditioncov",
            Self::Callback => "callback",
        };
        f.write_str(s)
    }
}

/// Most generations kept for the stagnation rule.
const STAGNATION_MAX: usize = 20_000;

/// Per-run histories of the best and the median finite f value of each
/// generation (generations without a finite value are not recorded).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub(crate) struct History {
    /// Best f per generation, newest last, at most `STAGNATION_MAX`.
    pub best: VecDeque<f64>,
    /// Median f per generation, newest last, at most `STAGNATION_MAX`.
    pub median: VecDeque<f64>,
}

impl History {
    /// Records a generation's sorted finite f values.
    pub fn push(&mut self, sorted_finite: &[f64]) {
        if sorted_finite.is_empty() {
            return;
        }
        self.best.push_back(sorted_finite[0]);
        self.median.push_back(median_sorted(sorted_finite));
        if self.best.len() > STAGNATION_MAX {
            self.best.pop_front();
            self.median.pop_front();
        }
    }

    /// Range (max - min) of the last `len` best values, and whether `len` are available.
    pub fn recent_best_range(&self, len: usize) -> (f64, bool) {
        let k = len.min(self.best.len());
        let recent = self.best.iter().skip(self.best.len() - k);
        let (lo, hi) = recent.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
        (if k == 0 { f64::INFINITY } else { hi - lo }, k == len)
    }

    /// The stagnation rule of Hansen (2016), appendix B.3, at run generation `g`
    /// with dimension `n` and population `lambda`.
    pub fn stagnated(&self, g: usize, n: usize, lambda: usize) -> bool {
        let min_len = 120 + (30 * n).div_ceil(lambda);
        let window = min_len.max(g.div_ceil(5)).min(STAGNATION_MAX);
        if self.best.len() < window {
            return false;
        }
        let k = (3 * window).div_ceil(10);
        let worse = |h: &VecDeque<f64>| {
            let start = h.len() - window;
            let first: Vec<f64> = h.iter().skip(start).take(k).copied().collect();
            let last: Vec<f64> = h.iter().skip(h.len() - k).copied().collect();
            median(last) >= median(first)
        };
        worse(&self.best) && worse(&self.median)
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    median_sorted(&v)
}

fn median_sorted(v: &[f64]) -> f64 {
    let m = v.len() / 2;
    if v.len() % 2 == 1 {
        v[m]
    } else {
        0.5 * (v[m - 1] + v[m])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_and_stagnation() {
        let mut h = History::default();
        assert_eq!(h.recent_best_range(3), (f64::INFINITY, false));
        for g in 0..200 {
            h.push(&[1.0 + (g % 2) as f64, 5.0, 7.0]);
        }
        assert_eq!(h.recent_best_range(3), (1.0, true));
        assert!(h.stagnated(200, 2, 10));
        let mut improving = History::default();
        for g in 0..200 {
            let f = 1.0 / (1.0 + g as f64);
            improving.push(&[f, 2.0 * f]);
        }
        assert!(!improving.stagnated(200, 2, 10));
    }

    #[test]
    fn local_and_global_rules() {
        assert!(Termination::TolFun.is_local());
        assert!(!Termination::TargetF.is_local());
        assert_eq!(Termination::ConditionCov.to_string(), "conditioncov");
    }
}
