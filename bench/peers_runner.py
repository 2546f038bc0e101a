"""Drive the peer calibrators on the bench problems; run with the peers' Python.

GrainLearning (iterative Bayesian filter) and ACCES (``coexist``, CMA-ES) live in their
own environment (bench/.venv-peers, see bench/README.md), so bench/calibration_efficiency.py
runs this script with that environment's interpreter. It imports only bench/problems.py,
never demcal, and prints one JSON object on stdout: for every problem and seed the points
the peer evaluated (in order), its answer and the wall time. Everything the peers print
goes to stderr.

    bench/.venv-peers/bin/python bench/peers_runner.py grainlearning --problems crossing
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import pickle
import sys
import tempfile
import time
import traceback
from pathlib import Path

import numpy as np
import problems

HERE = Path(__file__).resolve().parent
#: ACCES's default population (``Access.learn(num_solutions=8)``) and target sigma.
ACCES_POPULATION = 8
ACCES_TARGET_SIGMA = 0.1


def named(values) -> dict[str, float]:
    return dict(zip(problems.NAMES, map(float, values), strict=True))


def point(params, values, failed=None) -> dict:
    return {"params": params, "measures": values, "failed": failed}


# --- GrainLearning ------------------------------------------------------------------------
def grainlearning(problem: problems.Problem, seed: int, budget: int) -> dict:
    """GrainLearning's BayesianCalibration with a Python callback (its linear-regression
    tutorial's shape), the sampling settings of its DEM (two-particle collision) tutorial,
    and its rule of thumb for the ensemble size, 6 d ln d samples per iteration (8 here).

    The observation covariance is ``sigma * w_j * obs_j^2``; with ``inv_obs_weight``
    ``w_j = (e_j / t_j)^2`` each measure is weighed by its band, as demcal's cumulative
    error does. GrainLearning has no notion of a failed run; the callback hands it
    values far outside every band there (NaN turns its whole posterior into NaN)."""
    from grainlearning import BayesianCalibration

    names = list(problem.errors)
    targets = problem.targets
    low, high = problems.bounds(problem.space)
    d = len(problems.NAMES)
    num_samples = int(6 * d * math.log(d))
    rng = np.random.default_rng([seed, 1])
    points: list[dict] = []

    def run_sim(calib):
        data = []
        batch = [named(row) for row in calib.system.param_data]
        for params, values in zip(batch, problem.evaluate_many(batch, rng), strict=True):
            if values is None:
                points.append(point(params, None, "unstable"))
                values = {m: targets[m] + 1e3 * problem.errors[m] for m in names}
            else:
                points.append(point(params, values))
            data.append(np.array([[values[m]] for m in names]))
        calib.system.set_sim_data(data)

    calibration = BayesianCalibration.from_dict(
        {
            "num_iter": budget // num_samples,
            "callback": run_sim,
            "system": {
                "param_min": low.tolist(),
                "param_max": high.tolist(),
                "param_names": list(problems.NAMES),
                "num_samples": num_samples,
                "obs_names": names,
                "obs_data": [[targets[m]] for m in names],
                "inv_obs_weight": [(problem.errors[m] / targets[m]) ** 2 for m in names],
                "sim_name": f"bench_{problem.name}",
            },
            "inference": {
                "Bayes_filter": {"ess_target": 0.3, "scale_cov_with_max": False},
                "sampling": {
                    "max_num_components": 1,
                    "covariance_type": "full",
                    "random_state": seed,
                    "slice_sampling": True,
                },
                "initial_sampling": "halton",
            },
            "save_fig": -1,
        }
    )
    calibration.run()
    best = calibration.get_most_prob_params()
    iterations = len(points) // num_samples
    stop = (
        f"its own stopping rule (sigma below sigma_tol) after {iterations} iteration(s)"
        if iterations < budget // num_samples
        else f"{iterations} iterations of {num_samples} samples"
    )
    system = calibration.system
    return {
        "points": points,
        "answer": dict(zip(problems.NAMES, map(float, best), strict=True)),
        "spread": {
            "posterior mean": named(system.estimated_params[-1]),
            "posterior CV": named(system.estimated_params_cv[-1]),
        },
        "answer_kind": "most probable sample of the last iteration",
        "stop": stop,
        "sigma": float(np.ravel(calibration.system.sigma_max)[0]),
    }


# --- ACCES --------------------------------------------------------------------------------
class BudgetSpent(Exception):
    pass


def budgeted_scheduler(budget: int):
    """ACCES has no evaluation budget (it stops on its target sigma): this scheduler, its
    plug-in for launching evaluations, refuses the first one past ``budget``."""
    from coexist.schedulers import Scheduler

    class Budgeted(Scheduler):
        def schedule(self, dirpath, index):
            if index >= budget:
                raise BudgetSpent(f"budget of {budget} evaluations spent")
            return ["nice", "-n", "10", sys.executable]

    return Budgeted()


def acces(problem: problems.Problem, seed: int, budget: int) -> dict:
    """``coexist.Access(script).learn(...)`` with its defaults (8 per epoch, target sigma
    0.1) on bench/acces_user_script.py, whose error is demcal's cumulative error."""
    import coexist

    os.environ.update(BENCH_DIR=str(HERE), BENCH_PROBLEM=problem.name, BENCH_SEED=str(seed))
    with tempfile.TemporaryDirectory(prefix="bench_acces_") as scratch:
        cwd = os.getcwd()
        os.chdir(scratch)
        try:
            access = coexist.Access(
                str(HERE / "acces_user_script.py"), scheduler=budgeted_scheduler(budget)
            )
            try:
                access.learn(
                    num_solutions=ACCES_POPULATION,
                    target_sigma=ACCES_TARGET_SIGMA,
                    random_seed=seed,
                    verbose=0,
                )
                stop = f"its target sigma {ACCES_TARGET_SIGMA} reached"
            except BudgetSpent as spent:
                stop = str(spent)
            data = coexist.AccessData.read(access.paths.directory)
            results_dir = Path(access.paths.results)
            history = data.results
            points = []
            for i, row in enumerate(history.itertuples(index=False)):
                params = {n: float(getattr(row, n)) for n in problems.NAMES}
                extra = results_dir / f"extra.{i}.pickle"
                if (results_dir / f"result.{i}.pickle").is_file() and extra.is_file():
                    with extra.open("rb") as f:
                        points.append(point(params, pickle.load(f)))
                else:
                    points.append(point(params, None, "unstable"))
            answer = {n: float(data.parameters.at[n, "value"]) for n in problems.NAMES}
        finally:
            os.chdir(cwd)
    return {
        "points": points,
        "answer": answer,
        "spread": {
            "CMA-ES mean": named(data.epochs.iloc[-1, : len(problems.NAMES)]),
            "ACCES sigma": named(data.parameters["sigma"]),
        },
        "answer_kind": "best evaluated point (least error)",
        "stop": stop,
        "epochs": int(data.num_epochs),
    }


DRIVERS = {"grainlearning": grainlearning, "acces": acces}


def versions(method: str) -> str:
    from importlib.metadata import version

    package = {"grainlearning": "grainlearning", "acces": "coexist"}[method]
    return f"{package} {version(package)}"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("method", choices=sorted(DRIVERS))
    parser.add_argument("--problems", nargs="+", default=list(problems.PROBLEMS))
    parser.add_argument("--seeds", nargs="+", type=int, default=[0])
    parser.add_argument("--budget", type=int, default=64)
    parser.add_argument("--scatter", type=float, help="runs scattered by this x each band")
    args = parser.parse_args(argv)
    if args.scatter is not None:
        os.environ["BENCH_SCATTER"] = str(args.scatter)
    out = {"method": args.method, "version": versions(args.method), "cases": []}
    for name in args.problems:
        for seed in args.seeds:
            start = time.perf_counter()
            case = {"problem": name, "seed": seed, "scatter": args.scatter}
            try:
                with contextlib.redirect_stdout(sys.stderr):
                    problem = problems.problem_named(name, args.scatter)
                    case.update(DRIVERS[args.method](problem, seed, args.budget))
            except Exception as exc:  # a peer that cannot be driven is a result to report
                traceback.print_exc(file=sys.stderr)
                case["error"] = f"{type(exc).__name__}: {exc}"
            case["wall_s"] = time.perf_counter() - start
            out["cases"].append(case)
    json.dump(out, sys.stdout)
    print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
