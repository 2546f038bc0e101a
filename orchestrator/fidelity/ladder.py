"""The ladder: knobs and their rungs, i.e. what a fidelity ladder runs.

A *rung* is a set of overrides by dotted path on the workflow
(``experiments.0.geometry.particles=300``) in one *knob*; each knob has a most faithful
rung the others are compared with.

Default ladders, used when the workflow has no ``fidelity_ladder.rungs`` (one knob at a
time, everything else as the workflow gives it):

=================  ==========================================================  =========
knob               rungs                                                       faithful
=================  ==========================================================  =========
particles          0.5, 1, 2 x the experiment's ``geometry.particles`` (its    2 x
                   workflow value, else the geometry default); only for
                   experiments whose geometry has a ``particles`` field
youngs_modulus     5e6, 2e7, 1e8 Pa (5e6 is the engine's minimum)              1e8
timestep_fraction  0.1, 0.2, 0.3 of the Rayleigh time                          0.1
settle_velocity    0.002, 0.005, 0.02 m/s (RMS translational)                  0.002
speed              0.5, 1, 2 x every geometry field named ``*_speed``          0.5 x
                   (lift, piston, shear speeds), scaled together; only when
                   ``fidelity_ladder.knobs`` names it (a test condition)
coarse_graining    ``fidelity.particle_scale`` coarse graining by 1, 1.3, 1.6  1
                   (radii x factor, rig kept: 1, 0.46, 0.24 x the particles)
=================  ==========================================================  =========
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

from orchestrator.errors import ConfigError
from orchestrator.experiments import get_experiment
from orchestrator.workflow.configs import FidelityLadderConfig
from orchestrator.workflow.load import load_workflow
from orchestrator.workflow.overrides import apply_override, override_item
from orchestrator.workflow.schema import Workflow

#: Sections a rung's workflow does not need: it runs one experiment at given values.
DROPPED_SECTIONS = ("design", "calibration", "stages", "fidelity_ladder")

#: Default ladders: knob -> (values, or factors of the workflow's value for particles and
#: speed; which end is the most faithful).
DEFAULT_LADDERS: dict[str, tuple[tuple[float, ...], str]] = {
    "particles": ((0.5, 1.0, 2.0), "max"),
    "youngs_modulus": ((5.0e6, 2.0e7, 1.0e8), "max"),
    "timestep_fraction": ((0.1, 0.2, 0.3), "min"),
    "settle_velocity": ((0.002, 0.005, 0.02), "min"),
    "speed": ((0.5, 1.0, 2.0), "min"),
    "coarse_graining": ((1.0, 1.3, 1.6), "min"),
}
#: The knobs a default ladder runs: the numerical ones. A rig speed that a lab protocol
#: fixes (lift, drum, shear, piston speed) is a test condition, not a fidelity: it runs
#: only when ``fidelity_ladder.knobs`` names ``speed``.
DEFAULT_KNOBS = tuple(knob for knob in DEFAULT_LADDERS if knob != "speed")
#: The rung that runs every knob's recommendation together.
COMBINED = "combined"


@dataclass(frozen=True)
class Rung:
    """One fidelity: overrides by dotted path, in the knob it belongs to."""

    name: str
    knob: str
    overrides: dict[str, Any]
    #: The knob's value at this rung, for charts (None: the rung has no single value).
    value: float | None = None
    reference: bool = False

    def items(self, experiment_index: int) -> list[str]:
        """The overrides as ``path=value`` strings for ``apply_override``."""
        return [override_item(p, v, experiment_index) for p, v in self.overrides.items()]


def choose_experiment(workflow: Workflow, experiment: str | None = None) -> str:
    """The label the ladder runs: the argument, else the ladder's, else the only one."""
    ladder = workflow.fidelity_ladder
    label = experiment or (ladder.experiment if ladder is not None else None)
    if label is not None:
        return workflow.experiment(label).label
    if len(workflow.experiments) == 1:
        return workflow.experiments[0].label
    raise ConfigError(
        "--experiment: this workflow has several experiments "
        f"({', '.join(e.label for e in workflow.experiments)}); name the one to ladder",
        field="--experiment",
    )


def ladder_config(workflow: Workflow) -> FidelityLadderConfig:
    return workflow.fidelity_ladder or FidelityLadderConfig()


def ladder_rungs(workflow: Workflow, label: str) -> list[Rung]:
    """The workflow's explicit rungs, or the default ladders of its knobs."""
    config = ladder_config(workflow)
    if config.rungs is None:
        return default_rungs(workflow, label, config.knobs)
    varying = _varying_paths(config.rungs)
    return [
        Rung(
            r.name,
            r.knob,
            dict(r.overrides),
            _single_value({p: v for p, v in r.overrides.items() if p in varying[r.knob]}),
            r.reference,
        )
        for r in config.rungs
    ]


def _varying_paths(rungs) -> dict[str, set[str]]:
    """knob -> the override paths whose value differs between the knob's rungs (the
    knob's own setting; the others are held fixed)."""
    values: dict[str, dict[str, list]] = {}
    for r in rungs:
        for path in r.overrides:
            values.setdefault(r.knob, {}).setdefault(path, [])
    for r in rungs:
        for path, seen in values[r.knob].items():
            seen.append(json.dumps(r.overrides.get(path)))
    return {
        knob: {p for p, seen in paths.items() if len(set(seen)) > 1}
        for knob, paths in values.items()
    }


def default_rungs(workflow: Workflow, label: str, knobs: list[str] | None = None) -> list[Rung]:
    """The default ladder of each knob (module docstring) that applies to ``label``;
    without ``knobs``, the knobs that do not apply are left out."""
    config = workflow.experiment(label)
    geometry = get_experiment(config.kind).Geometry.model_validate(config.geometry)
    rungs: list[Rung] = []
    for knob in knobs or list(DEFAULT_KNOBS):
        values, faithful = DEFAULT_LADDERS[knob]
        found = _knob_points(knob, values, geometry)
        if found is None:
            if knobs:
                raise ConfigError(
                    f"fidelity_ladder.knobs: {config.kind} has no geometry field for the "
                    f"{knob!r} knob; remove it or give rungs",
                    field="fidelity_ladder.knobs",
                )
            continue
        shown, points = found
        best = (max if faithful == "max" else min)(v for v, _ in points)
        rungs += [
            Rung(f"{shown}={v:g}", knob, overrides, float(v), v == best) for v, overrides in points
        ]
    return rungs


def _knob_points(knob: str, values, geometry) -> tuple[str, list[tuple[float, dict]]] | None:
    """The name shown for a default knob and its (value, overrides) points; None when the
    experiment has nothing to scale for it."""
    fields = type(geometry).model_fields
    if knob == "particles":
        if "particles" not in fields:
            return None
        counts = [max(1, round(f * geometry.particles)) for f in values]
        return knob, [(n, {"experiment.geometry.particles": n}) for n in counts]
    if knob == "youngs_modulus":
        return knob, [(v, {"material.youngs_modulus": v}) for v in values]
    if knob in ("timestep_fraction", "settle_velocity"):
        return knob, [(v, {f"experiment.fidelity.{knob}": v}) for v in values]
    if knob == "coarse_graining":
        return knob, [
            (f, {"experiment.fidelity.particle_scale": coarse_graining(f)}) for f in values
        ]
    speeds = [n for n in fields if n.endswith("_speed") and getattr(geometry, n) is not None]
    if not speeds:
        return None
    points = [
        (
            f * getattr(geometry, speeds[0]),
            {f"experiment.geometry.{n}": f * getattr(geometry, n) for n in speeds},
        )
        for f in values
    ]
    return (speeds[0] if len(speeds) == 1 else "speed"), points


def coarse_graining(factor: float) -> dict[str, Any] | None:
    """The ``fidelity.particle_scale`` of a coarse-graining rung (None: the particles as
    the material gives them)."""
    return None if factor == 1.0 else {"method": "coarse_graining", "factor": factor}


def _single_value(overrides: dict[str, Any]) -> float | None:
    values = [
        v for v in overrides.values() if isinstance(v, int | float) and not isinstance(v, bool)
    ]
    return float(values[0]) if len(values) == 1 and len(overrides) == 1 else None


def rung_workflow(base: Workflow, rung: Rung | None, label: str) -> Workflow:
    """The workflow of one rung: the overrides applied, only ``label``'s experiment kept,
    at the workflow's own parameter values (no design, calibration or stages)."""
    data = base.model_dump(mode="json", exclude_unset=True)
    index = [e.label for e in base.experiments].index(label)
    for item in rung.items(index) if rung is not None else []:
        apply_override(data, item)
    data["experiments"] = [data["experiments"][index]]
    for section in DROPPED_SECTIONS:
        data.pop(section, None)
    try:
        return load_workflow(data)
    except ConfigError as exc:
        raise ConfigError(f"rung {rung.name if rung else '(as given)'}: {exc}", exc.field) from None


def faithfulness(workflow: Workflow) -> dict[str, float]:
    """The knob values of a one-experiment workflow, signed so that larger is more faithful."""
    (config,) = workflow.experiments
    geometry = get_experiment(config.kind).Geometry.model_validate(config.geometry)
    fidelity = workflow.fidelity_for(config)
    values = {
        "youngs_modulus": workflow.material.youngs_modulus,
        "timestep_fraction": -fidelity.timestep_fraction,
        "settle_velocity": -fidelity.settle_velocity,
        "settle_max_time_s": fidelity.settle_max_time_s,
    }
    for name in type(geometry).model_fields:
        value = getattr(geometry, name)
        if name == "particles":
            values[name] = value
        elif name.endswith("_speed") and value is not None:
            values[name] = -value
    return values


def reference_rung(rungs: list[Rung], workflows: dict[str, Workflow]) -> Rung:
    """The most faithful rung of one knob: the flagged one, else the one at least as
    faithful as every other on every knob value."""
    flagged = [r for r in rungs if r.reference]
    if flagged:
        return flagged[0]
    vectors = {r.name: faithfulness(workflows[r.name]) for r in rungs}
    for rung in rungs:
        mine = vectors[rung.name]
        if all(mine[k] >= vectors[o.name][k] for o in rungs for k in mine):
            return rung
    raise ConfigError(
        f"fidelity_ladder.rungs: no rung of knob {rungs[0].knob!r} is the most faithful on "
        f"every knob ({', '.join(r.name for r in rungs)}); flag one with reference: true",
        field="fidelity_ladder.rungs",
    )
