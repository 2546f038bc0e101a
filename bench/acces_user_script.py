"""ACCES user script: one evaluation of a bench problem (run by ACCES, never imported).

ACCES (the ``coexist`` package) reads the block between the two ``ACCESS PARAMETERS``
comments for the free parameters, then runs a generated copy of this file once per
evaluation, in its own Python process, with the parameters it chose substituted in.
The problem, seed and scatter come from the environment that bench/peers_runner.py sets. The
``parameters`` table is built with pandas in the format ``coexist.create_parameters``
makes (start at the centre, sigma 40 % of the range) so that each evaluation process
does not import coexist itself. A failed run raises: ACCES then has no result for it and
records its error as NaN (CMA-ES sets such values to the median of the epoch).
"""

# ACCESS PARAMETERS START
import os
import sys

import pandas as pd

sys.path.insert(0, os.environ["BENCH_DIR"])
import problems

problem = problems.problem_named(os.environ["BENCH_PROBLEM"], os.environ.get("BENCH_SCATTER"))
low, high = problems.bounds(problem.space)
parameters = pd.DataFrame(
    {
        "value": (low + high) / 2,
        "min": low,
        "max": high,
        "sigma": 0.4 * (high - low),
    },
    index=list(problems.NAMES),
)
access_id = 0  # ACCES sets the evaluation's index here
# ACCESS PARAMETERS END

import numpy as np  # noqa: E402

rng = np.random.default_rng([int(os.environ["BENCH_SEED"]), 2, access_id])
values = problem.evaluate({n: float(parameters.at[n, "value"]) for n in problems.NAMES}, rng)
if values is None:
    raise RuntimeError("the run failed (unstable)")
extra = values  # ACCES saves it next to the error: the measures of this evaluation
error = problem.cumulative(values)
