"""Analytic forward models for the calibration-efficiency benchmark (numpy only).

Two Python environments import this file: demcal's (bench/calibration_efficiency.py)
and the peers' (bench/peers_runner.py and bench/acces_user_script.py, with GrainLearning
and ACCES installed), so it must not import demcal. The measures are those of
tests/unit/analytic.py, written as one formula with a table of coefficients:

    y = base + a (1 - exp(-3 s)) + b s + c r      (s sliding, r rolling friction)

The hidden truth is off the centre of the box on purpose: ACCES (CMA-ES) starts its
search at the centre, and a truth there would be found by its first mean.
"""

from __future__ import annotations

import json
import os
import subprocess
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

NAMES = ("sliding_friction", "rolling_friction")
SPACE = {"sliding_friction": (0.1, 0.9), "rolling_friction": (0.0, 0.5)}
TRUTH = {"sliding_friction": 0.62, "rolling_friction": 0.17}
#: The box of the engine problem: that of bench/engine_problem.yaml, TRUTH inside.
ENGINE_SPACE = {"sliding_friction": (0.3, 0.8), "rolling_friction": (0.05, 0.4)}

#: measure -> (base, a, b, c); see the module docstring.
COEFFICIENTS = {
    "aor_deg": (18.0, 14.0, 0.0, 28.0),  # like an angle of repose: up with both frictions
    "mass_kg": (2.0, 0.0, 3.0, -4.0),  # up with sliding, down with rolling: crosses aor
    "twin_deg": (10.0, 7.0, 0.0, 15.0),  # nearly aor's combination: an ill-posed pair
}


def measure(name: str, params: Mapping[str, float]) -> float:
    base, a, b, c = COEFFICIENTS[name]
    s, r = params["sliding_friction"], params["rolling_friction"]
    return float(base + a * (1.0 - np.exp(-3.0 * s)) + b * s + c * r)


@dataclass(frozen=True)
class Problem:
    """Targets are the measures at TRUTH with band half-widths ``errors``."""

    name: str
    errors: dict[str, float]
    description: str
    noise: float = 0.0  # standard deviation of the scatter, as a share of each band
    fail_above: float | None = None  # runs fail where sliding_friction exceeds this
    unique: bool = True  # False: the bands overlap along a valley, no unique truth
    space: Mapping[str, tuple[float, float]] = field(default_factory=lambda: dict(SPACE))

    @property
    def targets(self) -> dict[str, float]:
        return {m: measure(m, TRUTH) for m in self.errors}

    def clean(self, params: Mapping[str, float]) -> dict[str, float] | None:
        """The measures at ``params`` without scatter (None where a run fails)."""
        if self.fails(params):
            return None
        return {m: measure(m, params) for m in self.errors}

    def distance_to_feasible(self, params: Mapping[str, float]) -> float | None:
        return distance_to_feasible(self, params)

    def fails(self, params: Mapping[str, float]) -> bool:
        return self.fail_above is not None and params["sliding_friction"] > self.fail_above

    def evaluate(self, params: Mapping[str, float], rng: np.random.Generator | None = None):
        """The measured values at ``params``, or None where the run fails."""
        if self.fails(params):
            return None
        values = {m: measure(m, params) for m in self.errors}
        if self.noise:
            rng = rng if rng is not None else np.random.default_rng()
            for m, e in self.errors.items():
                values[m] += self.noise * e * float(rng.standard_normal())
        return values

    def evaluate_many(
        self, points: Sequence[Mapping[str, float]], rng: np.random.Generator | None = None
    ) -> list[dict[str, float] | None]:
        """``evaluate`` of each point, in order (an engine problem runs them together)."""
        return [self.evaluate(params, rng) for params in points]

    def normalised(self, values: Mapping[str, float]) -> dict[str, float]:
        return {m: (values[m] - t) / self.errors[m] for m, t in self.targets.items()}

    def cumulative(self, values: Mapping[str, float]) -> float:
        """demcal's cumulative error: sum over measures of ((y - t) / e)^2."""
        return float(sum(z * z for z in self.normalised(values).values()))

    def inside(self, values: Mapping[str, float] | None) -> bool:
        return values is not None and all(abs(z) <= 1.0 for z in self.normalised(values).values())


REPO = Path(__file__).resolve().parent.parent
#: Where the engine problem's runs, ledger and targets live (git-ignored).
ENGINE_DIR = Path(os.environ.get("BENCH_ENGINE_DIR", REPO / "bench" / "out" / "engine"))
TARGETS_FILE = "targets.json"
#: Engine seeds of the target runs (from here on) and of an answer's check runs; the
#: seeds drawn for evaluations (``EngineProblem.evaluate_many``) lie above both.
TARGET_SEED = 101
CHECK_SEED = 201
DRAWN_SEEDS = (1000, 1_000_000)
#: Check runs of an answer (seeds CHECK_SEED on).
CHECKS = 5


def mean_of(runs: Sequence[Mapping[str, float] | None]) -> dict[str, float] | None:
    """Each measure's mean over ``runs``; None when a run failed or there is none."""
    if not runs or any(r is None for r in runs):
        return None
    return {m: float(np.mean([r[m] for r in runs])) for m in runs[0]}


@dataclass(frozen=True)
class EngineProblem(Problem):
    """The real forward model: the LIGGGHTS decks of bench/engine_problem.yaml run by
    demcal through bench/engine_forward.py in demcal's environment (so that the peers'
    environment can call it too). Each evaluation draws its engine seed from the
    caller's ``rng`` (a fresh draw of the scatter, cached on a rerun of the benchmark);
    the targets are the mean of the decks at TRUTH with seeds no evaluation draws
    (``engine_forward.py targets``); a failed or arched run is None, as a failed run of
    the analytic problems."""

    @property
    def targets(self) -> dict[str, float]:
        data = json.loads((ENGINE_DIR / TARGETS_FILE).read_text())
        return {m: data["mean"][m] for m in self.errors}

    def evaluate(self, params: Mapping[str, float], rng: np.random.Generator | None = None):
        return self.evaluate_many([params], rng)[0]

    def evaluate_many(self, points, rng=None, seeds: Sequence[int] | None = None):
        if seeds is None:
            seeds = [1] * len(points) if rng is None else rng.integers(*DRAWN_SEEDS, len(points))
        asked = [{**p, "seed": int(s)} for p, s in zip(points, seeds, strict=True)]
        out = forward("evaluate", json.dumps(asked))
        return [None if v is None else {m: v[m] for m in self.errors} for v in out]

    def clean(self, params: Mapping[str, float]) -> dict[str, float] | None:
        """The mean of CHECKS runs at ``params`` with the check seeds (None when fewer
        than all of them complete): the engine's noise-free measures, to its scatter
        over sqrt(CHECKS)."""
        return mean_of(self.check_runs(params))

    def check_runs(self, params: Mapping[str, float]) -> list[dict[str, float] | None]:
        seeds = [CHECK_SEED + k for k in range(CHECKS)]
        return self.evaluate_many([dict(params)] * CHECKS, seeds=seeds)

    def fails(self, params: Mapping[str, float]) -> bool:
        return False  # known only by running it

    def distance_to_feasible(self, params: Mapping[str, float]) -> float | None:
        return None  # would need the feasible region, which only runs map


def forward(command: str, stdin: str = "", *extra: str):
    """Run bench/engine_forward.py with demcal's interpreter and return its JSON."""
    python = os.environ.get("DEMCAL_PYTHON", str(REPO / ".venv" / "bin" / "python"))
    done = subprocess.run(
        [python, str(REPO / "bench" / "engine_forward.py"), command, *extra],
        input=stdin,
        capture_output=True,
        text=True,
        check=False,
    )
    if done.returncode != 0:
        raise RuntimeError(f"engine_forward.py {command} failed: {done.stderr.strip()[-800:]}")
    return json.loads(done.stdout)


CROSSING = {"aor_deg": 0.7, "mass_kg": 0.15}

PROBLEMS = {
    p.name: p
    for p in (
        Problem("crossing", dict(CROSSING), "aor + mass: isolines cross"),
        Problem(
            "three",
            {**CROSSING, "twin_deg": 0.5},
            "aor + mass + twin: three measures",
        ),
        Problem(
            "noisy",
            dict(CROSSING),
            "aor + mass, each run scattered by a fifth of the band",
            noise=0.2,
        ),
        Problem(
            "ill_posed",
            {"aor_deg": 0.7, "twin_deg": 0.5},
            "aor + twin: isolines nearly parallel",
            unique=False,
        ),
        Problem(
            "failing",
            dict(CROSSING),
            "aor + mass, runs fail where sliding friction > 0.7",
            fail_above=0.7,
        ),
        EngineProblem(
            "engine",
            {"dynamic_aor_deg": 1.5, "aor_lower_deg": 2.0, "shear_angle_upper_deg": 2.5},
            "LIGGGHTS: rotating drum + periodic draw-down, three measures",
            space=dict(ENGINE_SPACE),
        ),
    )
}


def problem_named(name: str, scatter: float | None = None) -> Problem:
    """The problem ``name``, its runs scattered by ``scatter`` x each band when given (the
    peers' processes get it as BENCH_SCATTER from bench/noise.py)."""
    problem = PROBLEMS[name]
    return problem if scatter is None else replace(problem, noise=float(scatter))


#: The problems a plain run of the benchmark uses (the engine one only with --engine).
ANALYTIC = tuple(name for name, p in PROBLEMS.items() if not isinstance(p, EngineProblem))


def drive(calibrator, problem: Problem, rng: np.random.Generator) -> list[tuple[dict, dict | None]]:
    """Ask and tell ``calibrator`` on ``problem`` until it is done (a failed evaluation is
    told as ``unstable``); the (parameters, measures or None) told, in order."""
    told = []
    while not calibrator.done:
        asked = calibrator.ask()
        if not asked:
            break
        for params, values in zip(asked, problem.evaluate_many(asked, rng), strict=True):
            if values is None:
                calibrator.tell(params, failed="unstable")
            else:
                calibrator.tell(params, values)
            told.append((params, values))
    return told


def bounds(space: Mapping[str, tuple[float, float]] = SPACE) -> tuple[np.ndarray, np.ndarray]:
    return np.array([space[n][0] for n in NAMES]), np.array([space[n][1] for n in NAMES])


def to_unit(params: Mapping[str, float], space=SPACE) -> np.ndarray:
    low, high = bounds(space)
    return (np.array([params[n] for n in NAMES]) - low) / (high - low)


def from_unit(unit, space=SPACE) -> dict[str, float]:
    low, high = bounds(space)
    values = low + np.asarray(unit, dtype=float) * (high - low)
    return dict(zip(NAMES, map(float, values), strict=True))


def unit_distance(a: Mapping[str, float], b: Mapping[str, float], space=SPACE) -> float:
    """Euclidean distance in the unit box (each parameter's range scaled to 1)."""
    return float(np.linalg.norm(to_unit(a, space) - to_unit(b, space)))


def distance_to_feasible(problem: Problem, params: Mapping[str, float], n: int = 201) -> float:
    """Unit-box distance from ``params`` to the nearest point where every noise-free
    measure is inside its band (0 inside; the honest error when the truth is not unique)."""
    u = np.linspace(0.0, 1.0, n)
    grid = np.column_stack([g.ravel() for g in np.meshgrid(u, u, indexing="ij")])
    low, high = bounds(problem.space)
    values = low + grid * (high - low)
    ok = np.ones(len(grid), dtype=bool)
    for m, t in problem.targets.items():
        base, a, b, c = COEFFICIENTS[m]
        y = base + a * (1 - np.exp(-3 * values[:, 0])) + b * values[:, 0] + c * values[:, 1]
        ok &= np.abs(y - t) <= problem.errors[m]
    if problem.fail_above is not None:
        ok &= values[:, 0] <= problem.fail_above
    if not ok.any():
        return float("inf")
    return float(np.min(np.linalg.norm(grid[ok] - to_unit(params, problem.space), axis=1)))
