//! [`Snapshot`]: the serializable state of a [`CmaEs`], to resume a run.

use nalgebra::{DMatrix, DVector};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::RunRecord;
use super::options::Options;
use super::run::Run;
use super::strategy::CmaEs;
use super::termination::{History, Termination};
use crate::Error;

/// Format version written by this crate.
const VERSION: u32 = 1;

/// Everything needed to continue a [`CmaEs`] bit-identically: options, x0 and
/// sigma0 (for restarts), the ChaCha8 state as seed + stream + word position,
/// counters, best so far, finished runs, the pending candidates of an ask
/// without tell, and the current run's m, sigma, C, B, D, p_sigma, p_c,
/// generation and f histories.
///
/// B and D are stored rather than recomputed because the eigendecomposition is
/// lazy: the uninterrupted run samples with the B, D of the last decomposition.
/// Matrices are column-major. JSON (serde_json) round-trips every f64 exactly;
/// infinite best values are written as `null`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Snapshot {
    version: u32,
    options: Options,
    x0: Vec<f64>,
    sigma0: f64,
    rng_seed: [u8; 32],
    rng_stream: u64,
    /// u128 as a decimal string: not every format has 128-bit integers.
    #[serde(with = "u128_string")]
    rng_word_pos: u128,
    restarts: usize,
    evaluations: usize,
    generations: usize,
    best_x: Vec<f64>,
    #[serde(with = "f64_or_inf")]
    best_f: f64,
    pending: Option<Vec<Vec<f64>>>,
    runs: Vec<RunRecord>,
    termination: Option<Termination>,
    run: RunSnapshot,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RunSnapshot {
    population_size: usize,
    mean: Vec<f64>,
    sigma: f64,
    c: Vec<f64>,
    b: Vec<f64>,
    d: Vec<f64>,
    p_sigma: Vec<f64>,
    p_c: Vec<f64>,
    generation: usize,
    evaluations: usize,
    eigen_evaluations: usize,
    history: History,
    #[serde(with = "f64_or_inf")]
    best_f: f64,
}

impl Snapshot {
    /// Total evaluations at the snapshot.
    pub fn evaluations(&self) -> usize {
        self.evaluations
    }

    /// Total generations at the snapshot.
    pub fn generations(&self) -> usize {
        self.generations
    }

    /// IPOP restarts at the snapshot.
    pub fn restarts(&self) -> usize {
        self.restarts
    }

    /// Best f so far at the snapshot (`+inf` if none).
    pub fn best_f(&self) -> f64 {
        self.best_f
    }

    /// Best x so far at the snapshot.
    pub fn best_x(&self) -> &[f64] {
        &self.best_x
    }

    /// The options of the run.
    pub fn options(&self) -> &Options {
        &self.options
    }
}

impl CmaEs {
    /// The complete state, to resume later with [`CmaEs::from_snapshot`].
    pub fn snapshot(&self) -> Snapshot {
        let r = &self.run;
        Snapshot {
            version: VERSION,
            options: self.options.clone(),
            x0: self.x0.clone(),
            sigma0: self.sigma0,
            rng_seed: self.rng.get_seed(),
            rng_stream: self.rng.get_stream(),
            rng_word_pos: self.rng.get_word_pos(),
            restarts: self.restarts,
            evaluations: self.evaluations,
            generations: self.generations,
            best_x: self.best_x.clone(),
            best_f: self.best_f,
            pending: self.pending.clone(),
            runs: self.runs.clone(),
            termination: self.termination,
            run: RunSnapshot {
                population_size: r.params.lambda,
                mean: r.mean.as_slice().to_vec(),
                sigma: r.sigma,
                c: r.c.as_slice().to_vec(),
                b: r.b.as_slice().to_vec(),
                d: r.d.as_slice().to_vec(),
                p_sigma: r.p_sigma.as_slice().to_vec(),
                p_c: r.p_c.as_slice().to_vec(),
                generation: r.generation,
                evaluations: r.evaluations,
                eigen_evaluations: r.eigen_evaluations,
                history: r.history.clone(),
                best_f: r.best_f,
            },
        }
    }

    /// Rebuilds the optimizer from a snapshot; it continues exactly as the
    /// original would have. Optional `options` replace the stored ones (e.g. a
    /// larger `max_fevals` for `--resume`), and must keep the dimension.
    ///
    /// A snapshot of a terminated optimizer continues if the stop no longer
    /// holds: a global stop ([`Termination::Callback`], or `MaxFevals`/`TargetF`
    /// under new options) is lifted and the last run goes on, bit-identically to
    /// a run that never stopped; after a local stop, a restart follows if the
    /// options now allow more `restarts`.
    ///
    /// Errors: unknown format version, inconsistent lengths, invalid options.
    pub fn from_snapshot(snapshot: Snapshot, options: Option<&Options>) -> Result<Self, Error> {
        let s = snapshot;
        let bad = |reason: String| Err(Error::InvalidSnapshot { reason });
        if s.version != VERSION {
            return bad(format!(
                "format version: expected {VERSION}, found {}",
                s.version
            ));
        }
        let n = s.x0.len();
        let options = options.cloned().unwrap_or(s.options);
        options.validate(n).map_err(|e| Error::InvalidSnapshot {
            reason: format!("x0 of length {n} does not fit the search: {e}"),
        })?;
        let r = s.run;
        let lengths = [
            ("best_x", s.best_x.len(), n),
            ("run.mean", r.mean.len(), n),
            ("run.c", r.c.len(), n * n),
            ("run.b", r.b.len(), n * n),
            ("run.d", r.d.len(), n),
            ("run.p_sigma", r.p_sigma.len(), n),
            ("run.p_c", r.p_c.len(), n),
        ];
        for (what, found, expected) in lengths {
            if found != expected {
                return bad(format!("{what}: expected length {expected}, found {found}"));
            }
        }
        if n == 0 || r.population_size < 2 || r.history.best.len() != r.history.median.len() {
            return bad("empty x0, population below 2 or unequal histories".into());
        }
        // An edited or corrupted state must not resume a search on NaN (every later candidate
        // would be NaN) or on a zero or negative step size.
        let finite = [
            ("x0", &s.x0),
            ("best_x", &s.best_x),
            ("run.mean", &r.mean),
            ("run.c", &r.c),
            ("run.b", &r.b),
            ("run.d", &r.d),
            ("run.p_sigma", &r.p_sigma),
            ("run.p_c", &r.p_c),
        ];
        for (what, v) in finite {
            if let Some(x) = v.iter().find(|x| !x.is_finite()) {
                return bad(format!("{what}: expected finite numbers, found {x}"));
            }
        }
        for (what, v) in [("sigma0", s.sigma0), ("run.sigma", r.sigma)] {
            if !(v.is_finite() && v > 0.0) {
                return bad(format!("{what}: expected a positive step size, found {v}"));
            }
        }
        if r.d.iter().any(|&x| x < 0.0) {
            return bad("run.d: expected non-negative axis lengths".into());
        }
        if let Some(p) = &s.pending {
            if p.len() != r.population_size || p.iter().any(|x| x.len() != n) {
                return bad(format!(
                    "pending: expected {} candidates of length {n}",
                    r.population_size
                ));
            }
        }
        let mut rng = ChaCha8Rng::from_seed(s.rng_seed);
        rng.set_stream(s.rng_stream);
        rng.set_word_pos(s.rng_word_pos);
        let mut run = Run::new(&r.mean, r.sigma, r.population_size, &options);
        run.c = DMatrix::from_column_slice(n, n, &r.c);
        run.b = DMatrix::from_column_slice(n, n, &r.b);
        run.d = DVector::from_column_slice(&r.d);
        run.p_sigma = DVector::from_column_slice(&r.p_sigma);
        run.p_c = DVector::from_column_slice(&r.p_c);
        run.generation = r.generation;
        run.evaluations = r.evaluations;
        run.eigen_evaluations = r.eigen_evaluations;
        run.history = r.history;
        run.best_f = r.best_f;
        let mut es = Self {
            options,
            x0: s.x0,
            sigma0: s.sigma0,
            rng,
            run,
            restarts: s.restarts,
            evaluations: s.evaluations,
            generations: s.generations,
            best_x: s.best_x,
            best_f: s.best_f,
            pending: s.pending,
            runs: s.runs,
            termination: s.termination,
        };
        es.reconsider_termination();
        Ok(es)
    }
}

/// serde for an f64 that may be `+inf`: written as `null`, read back as `+inf`.
pub(crate) mod f64_or_inf {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        v.is_finite().then_some(*v).serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::INFINITY))
    }
}

mod u128_string {
    use serde::{Deserialize, Deserializer, Serializer, de::Error};

    pub fn serialize<S: Serializer>(v: &u128, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&v.to_string())
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<u128, D::Error> {
        String::deserialize(d)?.parse().map_err(D::Error::custom)
    }
}
