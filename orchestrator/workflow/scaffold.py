"""``demcal new``: a first workflow for a material and a list of tests, every key shown
with its default and meaning, read from the code (the experiments' geometry models, the
Material, Contact and Fidelity models), so the scaffold cannot drift from the schema.

Grades (DESIGN.md): ``calibration`` takes each experiment's own geometry defaults;
``smoke`` takes the reduced rig of the CI workflow ``workflows/<kind>_smoke.yaml``
(its lengths scaled to the given particle radius, so a rig keeps its size in particle
diameters) and that workflow's fidelity for the experiment. The targets are left as
comments to fill in: the file passes ``demcal check`` as written.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from orchestrator.errors import ConfigError
from orchestrator.experiments import REGISTRY, get_experiment
from orchestrator.experiments.describe import GeometryKey, describe_experiment
from orchestrator.inputs.base import TOKEN_RULE, check_token
from orchestrator.inputs.contact import Contact
from orchestrator.inputs.engine import EngineConfig
from orchestrator.inputs.fidelity import Fidelity
from orchestrator.inputs.parameters import PARAMETERS
from orchestrator.workflow.load import load_workflow

GRADES = ("smoke", "calibration")
ENGINE_DEFAULTS = EngineConfig()
WORKFLOWS_DIR = Path(__file__).resolve().parents[2] / "workflows"

#: Starting values of the material, to be replaced by the user's (only radius is asked).
MATERIAL_START = {"density": 2500.0, "youngs_modulus": 5.0e6, "poisson_ratio": 0.3}
#: The free parameters of a first calibration (chapter §1.7: sliding and rolling friction).
FREE_START = {"sliding_friction": (0.2, 0.8), "rolling_friction": (0.05, 0.5)}
CALIBRATION_START = {
    "smoke": "{method: gsmc, budget: 12, batch: 2}",
    "calibration": "{method: gsmc, budget: 30, batch: 2}",
}


@dataclass(frozen=True)
class NewWorkflow:
    text: str  # the commented YAML
    path: Path | None  # where it was written, if it was


def smoke_workflow(kind: str) -> Path:
    return WORKFLOWS_DIR / f"{kind}_smoke.yaml"


def _flow(value: Any) -> str:
    """One YAML scalar or list on one line; floats keep a dot in their mantissa (YAML 1.1
    reads ``5e+06`` as a string)."""
    if isinstance(value, float) and value != 0 and not 1e-3 <= abs(value) < 1e5:
        mantissa, exponent = f"{value:.6e}".split("e")
        mantissa = mantissa.rstrip("0")
        return f"{mantissa}0e{exponent}" if mantissa.endswith(".") else f"{mantissa}e{exponent}"
    if isinstance(value, list):
        return "[" + ", ".join(_flow(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k}: {_flow(v)}" for k, v in value.items()) + "}"
    return yaml.safe_dump(value, default_flow_style=True).strip().removesuffix("...").strip()


def _line(indent: int, key: str, value: Any, comment: str) -> str:
    text = f"{' ' * indent}{key}: {_flow(value)}"
    return f"{text:<44} # {comment}" if comment else text


def _smoke_geometry(kind: str, radius: float) -> tuple[dict[str, Any], dict[str, Any]]:
    """The smoke workflow's geometry of ``kind`` (lengths scaled to ``radius``) and its
    fidelity; nothing when there is no smoke workflow for it."""
    path = smoke_workflow(kind)
    if not path.exists():
        return {}, {}
    workflow = load_workflow(path)
    experiment = next(e for e in workflow.experiments if e.kind == kind)
    scale = radius / workflow.material.max_radius
    units = {k.name: k.unit for k in describe_experiment(kind).geometry}
    geometry = {
        name: float(f"{value * scale:.4g}")
        if units.get(name) == "m" and isinstance(value, int | float)
        else value
        for name, value in experiment.geometry.items()
    }
    fidelity = workflow.model_dump(mode="json", exclude_unset=True).get("fidelity", {})
    defaults = {n: f.default for n, f in Fidelity.model_fields.items()}
    changed = {k: v for k, v in {**fidelity, **experiment.fidelity}.items() if defaults.get(k) != v}
    return geometry, changed


def _geometry_lines(keys: list[GeometryKey], given: dict[str, Any]) -> list[str]:
    lines = ["    geometry:"]
    for key in keys:
        value = given.get(key.name, key.default)
        unit = f"{key.unit}, " if key.unit else ""
        if key.default is None:
            said = "default" in key.meaning or "(" in key.meaning
            default = "" if said else "default: derived from the particle size"
        else:
            default = f"default {_flow(key.default)}"
        source = "; here the smoke deck's" if key.name in given and value != key.default else ""
        comment = "; ".join(part for part in (f"{unit}{key.meaning}", default) if part) + source
        lines.append(_line(6, key.name, value, comment))
    return lines


def _target_lines(kind: str) -> list[str]:
    measures = describe_experiment(kind).measures
    experiment = get_experiment(kind)
    lines = [
        "    # The lab's results, what the calibration matches: replace {} by the lines of",
        "    # the measures you have, uncommented, with your value and error (same units),",
        "    # or {replicates: [v1, v2, ...], confidence: 0.95} to derive both.",
        "    targets: {}",
    ]
    for measure, unit in measures.items():
        own = measure in experiment.measures and "_std_" not in measure
        if not own or unit in ("bool", "1"):
            continue
        lines.append(f"    #   {measure}: {{value: VALUE, error: ERROR}}   # {unit}")
    return lines


def scaffold(material: str, tests: list[str], radius: float, grade: str = "smoke") -> str:
    """The commented workflow YAML for ``material`` and ``tests`` (experiment kinds)."""
    try:
        check_token(material)
    except ValueError:
        raise ConfigError(
            f"MATERIAL: {material!r} is not a name; a name is {TOKEN_RULE}", field="material"
        ) from None
    if not tests:
        raise ConfigError(
            f"--tests: name at least one experiment; known: {', '.join(REGISTRY)}",
            field="tests",
        )
    for kind in tests:
        if kind not in REGISTRY:
            raise ConfigError(
                f"--tests: unknown experiment {kind!r}; known: {', '.join(REGISTRY)}",
                field="tests",
            )
    if len(set(tests)) != len(tests):
        raise ConfigError(f"--tests: {tests} names an experiment twice", field="tests")
    if not (isinstance(radius, int | float) and math.isfinite(radius) and radius > 0):
        raise ConfigError(f"--radius: {radius!r} m; a particle radius > 0 m", field="radius")
    if grade not in GRADES:
        raise ConfigError(f"--grade: {grade!r}; allowed: {', '.join(GRADES)}", field="grade")

    lines = [
        f"# demcal workflow for {material}: {', '.join(tests)} at {grade} grade.",
        "# Written by `demcal new`. Fill in the material's values and the targets, then",
        f"#   demcal check {material}.yaml && demcal calibrate {material}.yaml",
        "# `demcal describe KIND` explains a test's geometry keys and measures. SI units,",
        "# angles in degrees. Keys left at their default may be deleted.",
        "schema_version: 1",
        f"name: {material}",
        f"engine: {{executable: {ENGINE_DEFAULTS.executable}, "
        f"timeout_s: {ENGINE_DEFAULTS.timeout_s:g}}}",
        "material:",
        _line(2, "radius", radius, "m, particle radius (or size_distribution: [...])"),
    ]
    for name, value in MATERIAL_START.items():
        info = PARAMETERS[name]
        unit = "" if info.unit == "1" else f"{info.unit}, "
        lines.append(_line(2, name, value, f"{unit}{info.description}: YOUR MATERIAL'S VALUE"))
    lines.append("contact:                                     # the values of fixed parameters")
    for name, field in Contact.model_fields.items():
        info = PARAMETERS.get(name)
        meaning = info.description if info else (field.description or "")
        default = field.get_default(call_default_factory=True)
        if default is None:
            lines.append(f"  # {name}: {meaning}; {field.description or 'unset'}")
        else:
            lines.append(_line(2, name, default, meaning))
    lines.append("fidelity:")
    for name in ("timestep_fraction", "settle_velocity", "settle_max_time_s"):
        field = Fidelity.model_fields[name]
        lines.append(_line(2, name, field.default, field.description or ""))
    lines.append("parameters:                                  # free: calibrated in these ranges")
    for name, (low, high) in FREE_START.items():
        lines.append(f"  {name}: {{low: {low:g}, high: {high:g}}}")
    lines.append(f"calibration: {CALIBRATION_START[grade]}")
    lines.append("experiments:")
    for kind in tests:
        description = describe_experiment(kind)
        geometry, fidelity = _smoke_geometry(kind, radius) if grade == "smoke" else ({}, {})
        lines += [f"  # {description.summary}", f"  # chapter: {description.chapter}"]
        lines.append(f"  - kind: {kind}")
        lines += _geometry_lines(description.geometry, geometry)
        if fidelity:
            lines.append(f"    fidelity: {_flow(fidelity)}   # the smoke deck's")
        lines += _target_lines(kind)
    lines.append(f"output: runs/{material}")
    return "\n".join(lines) + "\n"


def write_scaffold(
    material: str,
    tests: list[str],
    radius: float,
    grade: str = "smoke",
    out: Path | None = None,
    *,
    overwrite: bool = False,
) -> NewWorkflow:
    """``scaffold`` checked by loading it, and written to ``out`` when given (an existing
    file is refused unless ``overwrite``)."""
    text = scaffold(material, tests, radius, grade)
    load_workflow(yaml.safe_load(text))
    if out is None:
        return NewWorkflow(text, None)
    out = Path(out)
    if out.exists() and not overwrite:
        raise ConfigError(f"-o: {out} exists; choose another file or remove it", field="output")
    out.write_text(text)
    return NewWorkflow(text, out)
