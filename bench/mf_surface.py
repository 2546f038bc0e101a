"""Which co-kriging library: demcal's sklearn ``MultiFidelitySurface`` against SMT's MFK.

The analytic two-level problem of bench/multifidelity.py (faithful = bench/problems.py's
measures scattered by one band; cheap = a biased, flattened version scattered by 1.5
bands). Per seed: 16 cheap runs on a Sobol design and 6 faithful runs on its first
points, one fit per measure. Reported: the error of the faithful noise-free mean at
the truth (in band half-widths), the posterior std there, and the fit time; the
single-fidelity ``Surface`` on the 6 faithful runs alone as the baseline.

    .venv/bin/python bench/mf_surface.py --seeds 20   # ~3 min; SMT needs `pip install smt`
"""

from __future__ import annotations

import argparse
import importlib.util
import statistics
import sys
import time
import warnings

import numpy as np
import problems
from scipy.stats import qmc

SEEDS = (0, 1, 2, 3, 4)
CHEAP_RUNS = 16
FAITHFUL_RUNS = 6
ERRORS = dict(problems.CROSSING)
#: The cheap deck: its response flattened to this share about the box centre's value ...
CHEAP_SLOPE = 0.75
#: ... shifted by this many band half-widths times (0.5 + sliding friction in the unit box) ...
CHEAP_SHIFT = 2.0
#: ... and scattered this much more than the faithful deck.
CHEAP_SCATTER = 1.5
FAITHFUL_SCATTER = 1.0
CENTRE = problems.from_unit([0.5, 0.5])


def faithful(name: str, params) -> float:
    return problems.measure(name, params)


def cheap(name: str, params) -> float:
    """The cheap deck's noise-free measure: flatter and shifted by a bias that grows
    with sliding friction (as the smoke deck's lifting cylinder lies below the faithful
    one, and more so where sliding friction matters)."""
    centre = problems.measure(name, CENTRE)
    sliding = problems.to_unit(params)[0]
    flat = centre + CHEAP_SLOPE * (problems.measure(name, params) - centre)
    return flat + CHEAP_SHIFT * ERRORS[name] * (0.5 + sliding)


def runs(model, name, unit, scatter, rng) -> np.ndarray:
    return np.array(
        [model(name, problems.from_unit(u)) + scatter * ERRORS[name] * rng.normal() for u in unit]
    )


def data(seed: int):
    rng = np.random.default_rng([seed, 17])
    x_cheap = qmc.Sobol(2, scramble=True, seed=seed).random(CHEAP_RUNS)
    x_faithful = x_cheap[:FAITHFUL_RUNS]
    out = {}
    for name in ERRORS:
        out[name] = (
            (x_cheap, runs(cheap, name, x_cheap, CHEAP_SCATTER, rng)),
            (x_faithful, runs(faithful, name, x_faithful, FAITHFUL_SCATTER, rng)),
        )
    return out


def fit_demcal(levels):
    from orchestrator.calibrate.multifidelity import MultiFidelitySurface

    surface = MultiFidelitySurface(levels)
    return lambda x: surface.predict_mean(x), surface.rho[0]


def fit_single(levels):
    from orchestrator.calibrate.surrogate import Surface

    surface = Surface(*levels[-1])
    return lambda x: surface.predict_mean(x), float("nan")


def fit_smt(levels):
    from smt.applications import MFK

    model = MFK(theta0=[0.5, 0.5], eval_noise=True, print_global=False, seed=0)
    (x0, y0), (x1, y1) = levels
    model.set_training_values(x0, y0, name=0)
    model.set_training_values(x1, y1)
    model.train()

    def predict(x):
        return model.predict_values(x).ravel(), np.sqrt(
            np.maximum(model.predict_variances(x).ravel(), 0)
        )

    return predict, float("nan")


METHODS = {
    "sklearn MF (demcal)": fit_demcal,
    "SMT MFK": fit_smt,
    "single (faithful only)": fit_single,
}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=len(SEEDS), help="how many seeds")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    truth = problems.to_unit(problems.TRUTH)[None]
    methods = dict(METHODS)
    if importlib.util.find_spec("smt") is None:
        print("smt not installed (pip install smt): its column is left out", file=sys.stderr)
        del methods["SMT MFK"]
    rows = {m: {"error": [], "std": [], "time": [], "rho": []} for m in methods}
    for seed in range(args.seeds):
        for name, levels in data(seed).items():
            target = faithful(name, problems.TRUTH)
            for method, fit in methods.items():
                start = time.perf_counter()
                predict, rho = fit(levels)
                elapsed = time.perf_counter() - start
                mean, std = predict(truth)
                rows[method]["error"].append(abs(float(mean[0]) - target) / ERRORS[name])
                rows[method]["std"].append(float(std[0]) / ERRORS[name])
                rows[method]["time"].append(elapsed)
                rows[method]["rho"].append(rho)
    print(
        f"{args.seeds} seeds x {len(ERRORS)} measures; {CHEAP_RUNS} cheap + {FAITHFUL_RUNS} "
        f"faithful runs; true rho = {1 / CHEAP_SLOPE:.3f}"
    )
    print(
        f"{'method':24s} {'|err| at truth [band] median/max':34s} {'std [band]':11s} "
        f"{'fit s/measure':14s} rho median"
    )
    for method, r in rows.items():
        print(
            f"{method:24s} {statistics.median(r['error']):6.3f} / {max(r['error']):6.3f}"
            f"{'':20s} {statistics.median(r['std']):6.3f}      "
            f"{statistics.median(r['time']):6.3f}         "
            + ("-" if np.isnan(r["rho"]).all() else f"{np.nanmedian(r['rho']):.3f}")
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
