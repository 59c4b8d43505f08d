#!/usr/bin/env python3
"""pycma reference figures for the hammer-optimize CMA-ES tests.

Runs pycma (``pip install cma``, reference version 4.6.0) on the 10-D sphere,
ellipsoid (condition 1e6) and Rosenbrock functions, seeded, with the default
population size and no restarts, until ``f < ftarget`` (1e-8). It records for
each function the evaluations of every seed, the number of successful runs
and the median evaluations over the successful runs (Rosenbrock from x0 = 0
sometimes converges to its local minimum; those runs count as failures and
are left out of the median).

Usage:
    python tools/pycma_reference.py            # recompute, write the JSON
    python tools/pycma_reference.py --check    # recompute, compare with the JSON

``--check`` exits with status 1 if a recomputed median differs from the
committed one by more than ``--rtol`` (default 0.1), 2 if pycma is missing.
The Rust test ``optimize/tests/cmaes_reference.rs`` reads the same JSON and
uses the x0, sigma0, seeds and target stored in it.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import warnings
from pathlib import Path

JSON_PATH = Path(__file__).with_name("pycma_reference.json")
DIMENSION = 10
FTARGET = 1e-8
SEEDS = list(range(1, 16))
# name -> (x0 value in every coordinate, sigma0)
PROBLEMS = {
    "sphere": (1.0, 0.5),
    "elli": (1.0, 0.5),
    "rosen": (0.0, 0.5),
}


def import_cma():
    """Import pycma quietly, or exit 2 with the install line."""
    warnings.filterwarnings("ignore")  # matplotlib is not needed
    try:
        import cma
    except ImportError:
        sys.stderr.write("pycma is missing: pip install cma numpy\n")
        sys.exit(2)
    return cma


def functions(cma):
    """The fitness functions, as defined in cma/fitness_functions.py."""
    return {
        "sphere": cma.ff.sphere,
        "elli": cma.ff.elli,  # sum_i 1e6^(i/(n-1)) x_i^2
        "rosen": cma.ff.rosen,  # sum_i 100 (x_i^2 - x_{i+1})^2 + (1 - x_i)^2
    }


def run_one(cma, f, x0: float, sigma0: float, seed: int) -> tuple[int, float]:
    """One pycma run without restarts: (evaluations, best f)."""
    es = cma.CMAEvolutionStrategy(
        DIMENSION * [x0],
        sigma0,
        {"seed": seed, "ftarget": FTARGET, "verbose": -9},
    )
    es.optimize(f)
    return int(es.result.evaluations), float(es.result.fbest)


def compute() -> dict:
    cma = import_cma()
    fs = functions(cma)
    out = {
        "generator": "tools/pycma_reference.py",
        "pycma_version": cma.__version__,
        "dimension": DIMENSION,
        "ftarget": FTARGET,
        "seeds": SEEDS,
        "options": "pycma defaults (popsize 4 + 3 ln n, CMA_active), no restarts",
        "functions": {},
    }
    for name, (x0, sigma0) in PROBLEMS.items():
        evals, fbest, successes = [], [], []
        for seed in SEEDS:
            e, fb = run_one(cma, fs[name], x0, sigma0, seed)
            evals.append(e)
            fbest.append(fb)
            if fb < FTARGET:
                successes.append(e)
        median = statistics.median(successes) if successes else None
        ert = sum(evals) / len(successes) if successes else None
        out["functions"][name] = {
            "x0": x0,
            "sigma0": sigma0,
            "evaluations": evals,
            "fbest": fbest,
            "successes": len(successes),
            "runs": len(SEEDS),
            "median_evaluations": median,
            "expected_running_time": ert,
        }
        print(
            f"{name:7s} successes {len(successes)}/{len(SEEDS)}  "
            f"median evaluations {median}  ERT {ert}",
            file=sys.stderr,
        )
    return out


def check(reference: dict, fresh: dict, rtol: float) -> bool:
    ok = True
    for name, ref in reference["functions"].items():
        new = fresh["functions"][name]
        a, b = ref["median_evaluations"], new["median_evaluations"]
        good = a is not None and b is not None and abs(a - b) <= rtol * a
        print(f"{name:7s} committed {a}  recomputed {b}  {'ok' if good else 'MISMATCH'}")
        ok &= good
    if reference["pycma_version"] != fresh["pycma_version"]:
        print(
            f"note: committed with pycma {reference['pycma_version']}, "
            f"recomputed with {fresh['pycma_version']}"
        )
    return ok


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="compare with the committed JSON")
    parser.add_argument("--rtol", type=float, default=0.1, help="relative tolerance of --check")
    args = parser.parse_args()
    fresh = compute()
    if args.check:
        reference = json.loads(JSON_PATH.read_text())
        return 0 if check(reference, fresh, args.rtol) else 1
    JSON_PATH.write_text(json.dumps(fresh, indent=2) + "\n")
    print(f"wrote {JSON_PATH}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
