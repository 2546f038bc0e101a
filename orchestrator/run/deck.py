"""Deck rendering: the Jinja environment over templates/ and the derived quantities."""

from __future__ import annotations

import hashlib
import math
import os
import re
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING, Any

import jinja2
from jinja2 import nodes
from jinja2.compiler import CodeGenerator
from markupsafe import Markup

from orchestrator.errors import ConfigError
from orchestrator.experiments import get_experiment
from orchestrator.experiments.base import Scene, modelled_spec, steps
from orchestrator.inputs.derived import GRAVITY, particle_volume_of, timestep
from orchestrator.inputs.parameters import PARAMETERS
from orchestrator.inputs.psd import scale_sizes
from orchestrator.layout import DECK_NAME, FINAL_DUMP, RIG_FRAME_SUFFIX, final_rig_pattern
from orchestrator.seeds import engine_seeds

if TYPE_CHECKING:
    from orchestrator.inputs.contact import Contact
    from orchestrator.inputs.material import Material
    from orchestrator.run.runspec import RunSpec


#: Atom types: particles are type 1, every wall is type 2 (its own friction, restitution).
PARTICLE_TYPE = 1
WALL_TYPE = 2
#: Monte Carlo samples the engine draws to integrate a clump's mass and inertia tensor
#: (``particletemplate/multisphere ntry``): about 0.1 % on the mass, well under a second.
CLUMP_MC_TRIES = 1_000_000
#: Engine throughput for the predicted cost, sphere-steps per second (DESIGN.md).
SPHERE_STEPS_PER_S = 3.5e6


def templates_dir() -> Path:
    override = os.environ.get("DEMCAL_TEMPLATES")
    return Path(override) if override else Path(__file__).resolve().parents[2] / "templates"


#: Characters that end a line for the engine or for any reader of the deck (str.splitlines).
LINE_BREAKS = frozenset("\n\r\v\f\x1c\x1d\x1e\x85\u2028\u2029\x00")
#: Characters that mean something to the engine inside a line: ``#`` starts a comment
#: (the rest of the command is dropped), ``&`` at the end continues the line onto the
#: next, ``$`` substitutes a variable, quotes delimit the commands an ``if`` runs.
ENGINE_SYNTAX = frozenset("#&$\"'")


def one_line(value: Any) -> Any:
    """The environment's ``finalize``: a value rendered into a deck is a number or a word.

    Every ``{{ value }}`` passes here, so no string (a workflow's name, a field a new
    experiment forgets to validate) can start a deck line of its own (a name holding a
    newline and ``shell touch FILE`` made the engine run the command), continue a
    comment onto a command, or quote a command of its own into an ``if``. Template text a
    macro takes as an argument (a condition, commands) is marked ``|safe`` by the
    template and passes as it is.
    """
    if not isinstance(value, str) or isinstance(value, Markup):
        return value
    shown = repr(value) if len(value) <= 80 else repr(value[:77]) + "..."
    if not LINE_BREAKS.isdisjoint(value):
        raise ConfigError(
            f"deck value {shown} holds a line break; a value rendered into a deck must stay "
            "on its line (it would start an engine command of its own)"
        )
    syntax = sorted(ENGINE_SYNTAX.intersection(value))
    if syntax:
        raise ConfigError(
            f"deck value {shown} holds {' '.join(syntax)}; a value rendered into a deck is a "
            "number or a word, without the engine's comment (#), continuation (&), "
            "substitution ($) or quoting characters"
        )
    return value


class _DeckCodeGenerator(CodeGenerator):
    """Finalizes every rendered value except a macro's output: a macro writes whole lines
    of template text, and each value it renders inside was finalized there."""

    def _output_child_pre(self, node, frame, finalize):
        if isinstance(node, nodes.Call):
            finalize = finalize._replace(src=None)
        super()._output_child_pre(node, frame, finalize)

    def _output_child_post(self, node, frame, finalize):
        if isinstance(node, nodes.Call):
            finalize = finalize._replace(src=None)
        super()._output_child_post(node, frame, finalize)


class DeckEnvironment(jinja2.Environment):
    code_generator_class = _DeckCodeGenerator


@cache
def environment(directory: str | None = None) -> jinja2.Environment:
    return DeckEnvironment(
        loader=jinja2.FileSystemLoader(directory or str(templates_dir())),
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
        trim_blocks=True,
        lstrip_blocks=True,
        autoescape=False,
        finalize=one_line,
    )


def template_sha256(name: str) -> str:
    """Hash of the template and the shared macros it imports: any edit changes run ids."""
    digest = hashlib.sha256()
    for file in (name, "macros.j2"):
        digest.update((templates_dir() / file).read_bytes())
    return digest.hexdigest()


def pair_matrix(particle_particle: float, particle_wall: float) -> list[float]:
    """A 2x2 peratomtypepair matrix (particles type 1, walls type 2), row-major."""
    return [particle_particle, particle_wall, particle_wall, particle_wall]


def contact_context(material: Material, contact: Contact) -> dict[str, Any]:
    """Material and contact values as the shared macros want them."""
    return {
        "n_types": 2,
        "particle_type": PARTICLE_TYPE,
        "wall_type": WALL_TYPE,
        "youngs_modulus": material.youngs_modulus,
        "poisson_ratio": material.poisson_ratio,
        "density": material.density,
        "size_classes": [(c.radius, c.fraction) for c in material.size_classes],
        "restitution": pair_matrix(contact.restitution, contact.wall_restitution_value),
        "friction": pair_matrix(contact.sliding_friction, contact.wall_sliding_friction),
        "rolling_friction": pair_matrix(contact.rolling_friction, contact.wall_rolling_friction),
        "rolling_viscous_damping": contact.rolling_viscous_damping,
        "rolling_stiffness": contact.rolling_stiffness,
        "normal_model": contact.normal_model,
        "rolling_model": contact.rolling_model,
        "cohesion_model": contact.cohesion_model,
        "cohesion_energy_density": pair_matrix(contact.cohesion_energy_density, 0.0),
        "liggghts_names": {name: p.liggghts for name, p in PARAMETERS.items()},
        "shape": material.shape,
        "size_basis": material.size_basis,
        "clump_spheres": [material.clump.scaled(c.radius) for c in material.size_classes]
        if material.is_clump
        else [],
        "clump_mc_tries": CLUMP_MC_TRIES,
    }


@dataclass(frozen=True)
class RenderedDeck:
    run_dir: Path
    deck: Path
    timestep: float
    warnings: list[str]


def scale_note(spec: RunSpec, modelled: RunSpec, scene: Scene, dt: float) -> str:
    """What the particle scale did: sizes, lost mass, particle count and predicted cost."""
    scale = spec.fidelity.particle_scale
    how = f"factor {scale.factor:g}" if scale.factor is not None else f"cut {scale.cut_radius:g} m"
    radii = ", ".join(f"{c.radius:g}" for c in spec.material.size_classes)
    scaled = ", ".join(f"{c.radius:g}" for c in modelled.material.size_classes)
    parts = [f"fidelity.particle_scale {scale.method} ({how}): radii {radii} -> {scaled} m"]
    if scale.method == "scalping":
        classes = spec.material.size_classes
        lost = scale_sizes(
            [c.radius for c in classes],
            [c.fraction for c in classes],
            [particle_volume_of(spec.material, c.radius) for c in classes],
            spec.material.size_basis,
            "scalping",
            cut_radius=scale.cut_radius,
        ).lost_mass_fraction
        parts.append(f"{100 * lost:.1f} % of the mass (the fines) removed")
    particles = scene.variables.get("particles")
    if isinstance(particles, int):
        before = getattr(spec.geometry, "particles", None)
        count = f"{before} -> {particles}" if before not in (None, particles) else f"{particles}"
        clump = modelled.material.clump
        spheres = particles * (1 if clump is None else clump.spheres)
        parts.append(
            f"{count} particles ({spheres} spheres), predicted about "
            f"{spheres / (dt * SPHERE_STEPS_PER_S):.3g} s of engine time per simulated second"
        )
    if scale.method == "exact":
        parts.append("the particle count stays; rig lengths sized from the particles grow")
    else:
        parts.append(
            "the rig stays where the geometry gives lengths in m or a particle count "
            "(lengths in particle diameters grow)"
        )
    parts.append("recalibrate after changing the size distribution (chapter §1.5.2)")
    return "; ".join(parts)


def shape_warnings(spec: RunSpec, text: str) -> list[str]:
    """Warnings about the particle shape of a rendered deck."""
    material, contact = spec.material, spec.contact
    if not material.is_clump:
        return []
    found = []
    rolling = {"rolling_friction": contact.rolling_friction}
    rolling["wall_rolling_friction"] = contact.wall_rolling_friction
    for name, value in rolling.items():
        if value > 0:
            found.append(
                f"contact.{name}={value:g} with material.shape={material.shape!r}: the "
                "chapter (§1.5.1.3) models clumps without rolling resistance (their default "
                "is 0); the clump's shape and the rolling friction now both stand for the "
                "particle shape"
            )
    if "particletemplate/multisphere" not in text:
        found.append(
            f"{spec.experiment} creates single spheres (radius {material.max_radius:g} m, the "
            f"clump's extent) instead of inserting particles: material.shape="
            f"{material.shape!r} is not modelled in this experiment"
        )
    return found


#: An estimated engine time above this always gets a warning (a day on one core).
COST_WARNING_S = 86_400.0
#: The fixed cost of starting the engine and reading a deck (DESIGN.md).
ENGINE_START_S = 0.5


def step_bound(text: str) -> int:
    """The most time steps a deck can run: every ``run N``, times the count of each
    ``variable X loop M`` ... ``next X`` loop around it (a settle phase that never settles
    runs to its cap, fidelity.settle_max_time_s)."""
    total, loops = 0, {}
    for line in text.splitlines():
        words = line.split()
        if len(words) >= 4 and words[0] == "variable" and words[2] == "loop":
            loops[words[1]] = int(words[3]) if words[3].isdigit() else 1
        elif len(words) == 2 and words[0] == "next":
            loops.pop(words[1], None)
        elif len(words) >= 2 and words[0] == "run" and words[1].isdigit():
            total += int(words[1]) * math.prod(loops.values())
    return total


def cost_warning(spec: RunSpec, scene: Scene, text: str, dt: float) -> str | None:
    """A warning when a run may cost more than its engine.timeout_s or a day of engine
    time: the particle-steps and wall time (``0.5 s + spheres * steps / 3.5e6``), an upper
    bound since every settle phase is counted at its cap."""
    particles = scene.variables.get("particles")
    if not isinstance(particles, int) or isinstance(particles, bool):
        return None
    clump = spec.material.clump
    spheres = particles * (1 if clump is None else clump.spheres)
    steps_ = step_bound(text)
    sphere_steps = spheres * steps_
    wall = ENGINE_START_S + sphere_steps / SPHERE_STEPS_PER_S
    timeout = spec.engine.timeout_s
    if wall <= min(timeout, COST_WARNING_S):
        return None
    hours = wall / 3600
    said = (
        f"{wall:.3g} s ({hours:.3g} h)" if hours < 48 else f"{wall:.3g} s ({hours / 24:.3g} days)"
    )
    return (
        f"cost: up to {spheres:,} spheres x {steps_:,} steps = {sphere_steps:.3g} "
        f"particle-steps, about {said} of engine time on one core at "
        f"{SPHERE_STEPS_PER_S:.2g} particle-steps/s (an upper bound: every settle phase "
        f"counted at fidelity.settle_max_time_s)"
        + (f"; engine.timeout_s={timeout:g} may stop it first" if wall > timeout else "")
    )


#: An insertion command: the text up to its distribution template, and the rest.
_INSERTION = re.compile(r"^(fix \S+ \S+ insert/\S+ .*?distributiontemplate \S+)(.*)$", re.MULTILINE)
#: Insertion attempts per clump (LIGGGHTS' default is 50).
CLUMP_INSERT_ATTEMPTS = 1000


def clump_insertions(text: str) -> str:
    """Every insertion command of ``text`` set up for clumps, unless it says otherwise.

    ``orientation random``: LIGGGHTS inserts a clump in its template's orientation
    otherwise (measured here: every tri_pyramid lay flat in the x-y plane), which biases
    the packing. ``maxattempt``: the overlap check sees each sphere, so clumps fill a
    region less densely; with the default 50 attempts per particle, 200 tri_pyramid clumps
    of overlap 0.2 filled only 189 places at the experiments' insertion solid fraction of
    0.2 (sizing.INSERT_PACKING), with 1000 all of them. The experiments'
    templates need not know.
    """

    def for_clumps(match: re.Match) -> str:
        head, tail = match.group(1), match.group(2)
        if "orientation" not in match.group(0):
            head += " orientation random"
        if "maxattempt" not in match.group(0):
            head += f" maxattempt {CLUMP_INSERT_ATTEMPTS}"
        return head + tail

    return _INSERTION.sub(for_clumps, text)


def render_text(spec: RunSpec) -> tuple[str, Scene, float]:
    """The deck text of ``spec`` with the experiment's scene and the time step."""
    requested = spec
    spec = modelled_spec(spec)
    experiment = get_experiment(spec.experiment)
    dt = timestep(spec.material, spec.fidelity)
    try:
        scene = experiment.scene(spec, dt)
    except (OverflowError, ZeroDivisionError) as exc:  # huge or tiny values of a workflow
        raise ConfigError(
            f"experiments ({spec.label}).geometry: its values give a rig out of numeric "
            f"range ({exc}); give lengths, speeds and counts of a bench test",
            field="geometry",
        ) from None
    f = spec.fidelity
    seeds = engine_seeds(spec.seed, 2 + len(spec.material.size_classes))
    variables = {
        **contact_context(spec.material, spec.contact),
        "dt": dt,
        "gravity": GRAVITY,
        "seeds": seeds,
        "thermo_steps": steps(f.thermo_interval_s, dt),
        "check_steps": steps(f.settle_check_interval_s, dt),
        "max_checks": max(1, math.ceil(f.settle_max_time_s / f.settle_check_interval_s)),
        "settle_velocity": f.settle_velocity,
        "max_timestep_fraction": f.max_timestep_fraction,
        "final_dump": FINAL_DUMP,
        "rig_frame_suffix": RIG_FRAME_SUFFIX,
        "final_rig_pattern": final_rig_pattern,
        "experiment": spec.experiment,
        **scene.variables,
    }
    try:
        text = environment().get_template(experiment.template).render(**variables)
    except jinja2.UndefinedError as exc:
        raise ConfigError(
            f"template {experiment.template}: {exc.message}; the experiment must provide it"
        ) from None
    if spec.material.is_clump:
        text = clump_insertions(text)
        scene.warnings.extend(shape_warnings(spec, text))
    if requested.fidelity.particle_scale is not None:
        scene.warnings.append(scale_note(requested, spec, scene, dt))
    cost = cost_warning(spec, scene, text, dt)
    if cost is not None:
        scene.warnings.append(cost)
    return text, scene, dt


def render(spec: RunSpec, run_dir: Path) -> RenderedDeck:
    """Write the deck and its geometry files for ``spec`` into ``run_dir``."""
    text, scene, dt = render_text(spec)
    run_dir.mkdir(parents=True, exist_ok=True)
    for name, content in scene.files.items():
        (run_dir / name).write_text(content)
    deck = run_dir / DECK_NAME
    deck.write_text(text)
    return RenderedDeck(run_dir=run_dir, deck=deck, timestep=dt, warnings=scene.warnings)
