//! Options of a CMA-ES run and the box bounds.

use serde::{Deserialize, Serialize};

use crate::Error;

/// Box bounds `lower[i] <= x[i] <= upper[i]`; a side may be infinite.
///
/// **Boundary handling: reflection, as a transformation of the search space.**
/// CMA-ES samples x in R^n as usual; the objective is evaluated at
/// `reflect(x)`, the point obtained by mirroring x at the violated bound
/// (periodically, if both sides are finite), so every evaluated candidate lies
/// in the box. The unreflected sample is what enters the update of m, C,
/// p_sigma and p_c (the update is not "Lamarckian").
///
/// Why this and not pycma's `BoundPenalty`: it has no penalty weight to adapt
/// against an unknown scale of f, the steps the update sees stay exactly
/// Gaussian (so step-size adaptation is unbiased), and it is deterministic and
/// O(n). An optimum on a bound becomes a kink of `f ∘ reflect`, which CMA-ES
/// approaches linearly like any non-smooth optimum. The distribution mean may
/// lie outside the box; [`CmaEs::mean`](crate::cmaes::CmaEs::mean) reports
/// its reflection.
///
/// Infinite bounds serialize as `null` in JSON (JSON has no infinity).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bounds {
    /// Lower bounds (length n); `-inf` for none.
    #[serde(with = "lower_side")]
    pub lower: Vec<f64>,
    /// Upper bounds (length n); `+inf` for none.
    #[serde(with = "upper_side")]
    pub upper: Vec<f64>,
}

impl Bounds {
    /// Bounds from per-coordinate vectors.
    pub fn new(lower: Vec<f64>, upper: Vec<f64>) -> Self {
        Self { lower, upper }
    }

    /// The same interval `[lower, upper]` for each of `n` coordinates.
    pub fn uniform(n: usize, lower: f64, upper: f64) -> Self {
        Self {
            lower: vec![lower; n],
            upper: vec![upper; n],
        }
    }

    /// Checks lengths against `n` and `lower < upper` in each coordinate.
    pub fn validate(&self, n: usize) -> Result<(), Error> {
        for (what, v) in [("bounds.lower", &self.lower), ("bounds.upper", &self.upper)] {
            if v.len() != n {
                return Err(Error::DimensionMismatch {
                    what,
                    expected: n,
                    found: v.len(),
                });
            }
        }
        for (index, (&lower, &upper)) in self.lower.iter().zip(&self.upper).enumerate() {
            let ordered = lower.partial_cmp(&upper) == Some(std::cmp::Ordering::Less);
            if !ordered || lower == f64::INFINITY || upper == f64::NEG_INFINITY {
                return Err(Error::InvalidBounds {
                    index,
                    lower,
                    upper,
                });
            }
        }
        Ok(())
    }

    /// Whether `x` lies in the box.
    pub fn contains(&self, x: &[f64]) -> bool {
        x.iter()
            .zip(self.lower.iter().zip(&self.upper))
            .all(|(v, (lo, hi))| lo <= v && v <= hi)
    }

    /// Reflects `x` into the box, coordinate-wise and in place.
    pub fn reflect(&self, x: &mut [f64]) {
        for (v, (&lo, &hi)) in x.iter_mut().zip(self.lower.iter().zip(&self.upper)) {
            *v = reflect_coordinate(*v, lo, hi);
        }
    }
}

/// Mirrors `v` at the violated bound; with both bounds finite the map is
/// periodic with period `2 (hi - lo)`. The result is clamped against rounding.
pub(crate) fn reflect_coordinate(v: f64, lo: f64, hi: f64) -> f64 {
    if (lo..=hi).contains(&v) {
        return v;
    }
    let r = match (lo.is_finite(), hi.is_finite()) {
        (true, true) => {
            let width = hi - lo;
            let t = (v - lo).rem_euclid(2.0 * width);
            if t > width {
                lo + (2.0 * width - t)
            } else {
                lo + t
            }
        }
        (true, false) => 2.0 * lo - v,
        (false, true) => 2.0 * hi - v,
        (false, false) => v,
    };
    r.clamp(lo, hi)
}

/// Options of [`CmaEs`](crate::cmaes::CmaEs) and
/// [`minimize`](crate::cmaes::minimize). All fields have defaults
/// (`Options::default()`); serde accepts partial tables.
///
/// Stopping rules are "local" (they end one run, and start the next IPOP
/// restart while `restarts` allows) or "global" (they end the optimization):
/// `max_fevals`, `target_f` are global, all others local.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Options {
    /// Seed of the ChaCha8 random number generator (default: `0`). Same seed, same
    /// options, same f: bit-identical result, whatever the number of threads.
    pub seed: u64,
    /// Population size lambda of the first run (default: `None`, meaning
    /// `4 + floor(3 ln n)`). Must be at least 2.
    pub population_size: Option<usize>,
    /// Box bounds (default: `None`, unbounded). See [`Bounds`] for the handling.
    pub bounds: Option<Bounds>,
    /// Number of IPOP restarts (Auger & Hansen 2005) after a local stopping rule
    /// (default: `0`). Each restart starts again from x0 and sigma0 with the
    /// population size multiplied by `population_factor`.
    pub restarts: usize,
    /// Factor of the population size at each restart (default: `2`, IPOP doubling).
    pub population_factor: usize,
    /// Global: stop once this many evaluations are done, over all restarts
    /// (default: `None`, no limit). The last generation is completed, so up to
    /// `lambda - 1` more are spent, unless `strict_budget`.
    pub max_fevals: Option<usize>,
    /// Make `max_fevals` a hard bound (default: `false`, pycma's rule): a generation
    /// is started only if all its `lambda` evaluations fit in the budget, so a run
    /// ends at or below `max_fevals` (with none at all if one generation does not fit).
    pub strict_budget: bool,
    /// Local: generations per run (default: `None`, meaning pycma's
    /// `100 + 150 (n + 3)^2 / sqrt(lambda)`).
    pub max_iterations: Option<usize>,
    /// Global: stop when the best f so far is `<= target_f` (default: `None`).
    pub target_f: Option<f64>,
    /// Local TolFun: stop if the range of the current f values and of the best f
    /// values of the last `10 + ceil(30 n / lambda)` generations is below this
    /// (default: `1e-11`).
    pub tol_fun: f64,
    /// Local TolFunHist: stop if the range of the best f values of the last
    /// `10 + ceil(30 n / lambda)` generations is below this (default: `1e-12`).
    pub tol_fun_hist: f64,
    /// Local TolX: stop if `sigma * |p_c,i|` and `sigma * sqrt(C_ii)` are below
    /// this in all coordinates (default: `1e-11`, absolute, as pycma).
    pub tol_x: f64,
    /// Local TolUpSigma: stop if `sigma / max(sqrt(eig C)) > sigma0 * tol_up_sigma`,
    /// a sign of divergence or creeping (default: `1e20`).
    pub tol_up_sigma: f64,
    /// Local ConditionCov: stop if the condition number of C exceeds this
    /// (default: `1e14`).
    pub tol_condition: f64,
    /// Local stagnation rule of Hansen (2016, appendix B.3) (default: `true`):
    /// over the last `max(120 + 30 n / lambda, 0.2 g)` generations (at most
    /// 20000), the medians of the most recent 30% of both the best and the median f
    /// values are not better than those of the first 30%.
    pub stagnation: bool,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            seed: 0,
            population_size: None,
            bounds: None,
            restarts: 0,
            population_factor: 2,
            max_fevals: None,
            strict_budget: false,
            max_iterations: None,
            target_f: None,
            tol_fun: 1e-11,
            tol_fun_hist: 1e-12,
            tol_x: 1e-11,
            tol_up_sigma: 1e20,
            tol_condition: 1e14,
            stagnation: true,
        }
    }
}

impl Options {
    /// Checks the options for an n-dimensional problem.
    pub fn validate(&self, n: usize) -> Result<(), Error> {
        let bad =
            |name: &'static str, reason: String| Err(Error::InvalidParameter { name, reason });
        if let Some(lambda) = self.population_size.filter(|&l| l < 2) {
            return bad(
                "population_size",
                format!("must be at least 2, found {lambda}"),
            );
        }
        if self.population_factor < 1 {
            return bad("population_factor", "must be at least 1, found 0".into());
        }
        for (name, v) in [
            ("tol_fun", self.tol_fun),
            ("tol_fun_hist", self.tol_fun_hist),
            ("tol_x", self.tol_x),
            ("tol_up_sigma", self.tol_up_sigma),
            ("tol_condition", self.tol_condition),
        ] {
            if v.is_nan() || v < 0.0 {
                return bad(name, format!("must be >= 0, found {v}"));
            }
        }
        if self.target_f.is_some_and(f64::is_nan) {
            return bad("target_f", "must not be NaN".into());
        }
        if let Some(b) = &self.bounds {
            b.validate(n)?;
        }
        Ok(())
    }
}

/// serde for a bound vector whose infinite entries are written as `null`.
macro_rules! side_module {
    ($name:ident, $inf:expr) => {
        mod $name {
            use serde::{Deserialize, Deserializer, Serialize, Serializer};

            pub fn serialize<S: Serializer>(v: &[f64], s: S) -> Result<S::Ok, S::Error> {
                let o: Vec<Option<f64>> = v.iter().map(|x| x.is_finite().then_some(*x)).collect();
                o.serialize(s)
            }

            pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
                let o = Vec::<Option<f64>>::deserialize(d)?;
                Ok(o.into_iter().map(|x| x.unwrap_or($inf)).collect())
            }
        }
    };
}
side_module!(lower_side, f64::NEG_INFINITY);
side_module!(upper_side, f64::INFINITY);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reflection_lands_in_the_box() {
        let (lo, hi) = (-1.0, 2.0);
        for k in -2000..2000 {
            let v = k as f64 * 0.0137;
            let r = reflect_coordinate(v, lo, hi);
            assert!((lo..=hi).contains(&r), "{v} -> {r}");
        }
        assert_eq!(reflect_coordinate(2.5, lo, hi), 1.5);
        assert_eq!(reflect_coordinate(-1.5, lo, hi), -0.5);
        assert_eq!(reflect_coordinate(5.5, lo, hi), -0.5); // 2 periods: 5.5 - 6 = -0.5 -> -0.5
        assert_eq!(reflect_coordinate(-3.0, 0.0, f64::INFINITY), 3.0);
        assert_eq!(reflect_coordinate(3.0, f64::NEG_INFINITY, 1.0), -1.0);
    }

    #[test]
    fn invalid_bounds_are_rejected() {
        let e = Bounds::new(vec![0.0, 1.0], vec![1.0, 1.0])
            .validate(2)
            .unwrap_err();
        assert!(
            matches!(
                e,
                Error::InvalidBounds {
                    index: 1,
                    lower,
                    upper
                } if lower == 1.0 && upper == 1.0
            ),
            "{e}"
        );
        let e = Bounds::uniform(3, 0.0, 1.0).validate(2).unwrap_err();
        assert_eq!(
            e.to_string(),
            "dimension mismatch in bounds.lower: expected 2, found 3"
        );
        assert!(Bounds::new(vec![f64::NAN], vec![1.0]).validate(1).is_err());
    }

    #[test]
    fn infinite_bounds_roundtrip_through_json() {
        let b = Bounds::new(vec![f64::NEG_INFINITY, 0.0], vec![1.0, f64::INFINITY]);
        let s = serde_json::to_string(&b).unwrap();
        assert_eq!(s, r#"{"lower":[null,0.0],"upper":[1.0,null]}"#);
        assert_eq!(serde_json::from_str::<Bounds>(&s).unwrap(), b);
    }

    #[test]
    fn partial_options_parse_to_defaults() {
        let o: Options = serde_json::from_str(r#"{"seed": 3}"#).unwrap();
        assert_eq!(
            o,
            Options {
                seed: 3,
                ..Options::default()
            }
        );
        assert!(serde_json::from_str::<Options>(r#"{"sed": 3}"#).is_err());
    }
}
