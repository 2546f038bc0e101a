"""Deck rendering: the Jinja environment over templates/ and the derived quantities."""

from __future__ import annotations

import hashlib
import math
import os
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING, Any

import jinja2

from orchestrator.errors import ConfigError
from orchestrator.params import PARAMETERS
from orchestrator.seeds import engine_seeds

if TYPE_CHECKING:
    from orchestrator.runspec import RunSpec
    from orchestrator.workflow import Contact, Fidelity, Material

GRAVITY = 9.81
DECK_NAME = "deck.in"
FINAL_DUMP = "final.dump"

#: Atom types: particles are type 1, every wall is type 2 (its own friction, restitution).
PARTICLE_TYPE = 1
WALL_TYPE = 2


def templates_dir() -> Path:
    override = os.environ.get("DEMCAL_TEMPLATES")
    return Path(override) if override else Path(__file__).resolve().parents[1] / "templates"


@cache
def environment(directory: str | None = None) -> jinja2.Environment:
    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(directory or str(templates_dir())),
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
        trim_blocks=True,
        lstrip_blocks=True,
        autoescape=False,
    )


def template_sha256(name: str) -> str:
    """Hash of the template and the shared macros it imports: any edit changes run ids."""
    digest = hashlib.sha256()
    for file in (name, "macros.j2"):
        digest.update((templates_dir() / file).read_bytes())
    return digest.hexdigest()


def rayleigh_time(radius: float, density: float, youngs_modulus: float, poisson: float) -> float:
    """Rayleigh time of a sphere, ``pi r sqrt(rho/G) / (0.1631 nu + 0.8766)``, in s."""
    shear_modulus = youngs_modulus / (2.0 * (1.0 + poisson))
    return math.pi * radius * math.sqrt(density / shear_modulus) / (0.1631 * poisson + 0.8766)


def timestep(material: Material, fidelity: Fidelity) -> float:
    """The time step as a fraction of the smallest particle's Rayleigh time.

    A fraction above ``max_timestep_fraction`` is refused: LIGGGHTS then silently loses
    particles and still exits 0 (DESIGN.md, engine facts).
    """
    if fidelity.timestep_fraction > fidelity.max_timestep_fraction:
        raise ConfigError(
            f"fidelity.timestep_fraction: {fidelity.timestep_fraction:g} of the Rayleigh time "
            f"exceeds the safe maximum {fidelity.max_timestep_fraction:g} "
            "(fidelity.max_timestep_fraction); choose a smaller fraction",
            field="fidelity.timestep_fraction",
        )
    t_r = rayleigh_time(
        material.min_radius, material.density, material.youngs_modulus, material.poisson_ratio
    )
    return fidelity.timestep_fraction * t_r


def particle_volume(radius: float) -> float:
    return 4.0 / 3.0 * math.pi * radius**3


def mean_particle_volume(material: Material) -> float:
    """Mean volume per particle of a mass-fraction size distribution."""
    per_mass = sum(c.fraction / particle_volume(c.radius) for c in material.size_classes)
    return 1.0 / per_mass


def steps(duration_s: float, dt: float) -> int:
    return max(1, math.ceil(duration_s / dt))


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
    }


@dataclass
class Scene:
    """What an experiment adds to a deck: template variables, files, warnings."""

    variables: dict[str, Any]
    files: dict[str, str] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)


@dataclass(frozen=True)
class RenderedDeck:
    run_dir: Path
    deck: Path
    timestep: float
    warnings: list[str]


def render_text(spec: RunSpec) -> tuple[str, Scene, float]:
    """The deck text of ``spec`` with the experiment's scene and the time step."""
    from orchestrator.experiments import get_experiment

    experiment = get_experiment(spec.experiment)
    dt = timestep(spec.material, spec.fidelity)
    scene = experiment.scene(spec, dt)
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
        "experiment": spec.experiment,
        "run_label": spec.label,
        **scene.variables,
    }
    try:
        text = environment().get_template(experiment.template).render(**variables)
    except jinja2.UndefinedError as exc:
        raise ConfigError(
            f"template {experiment.template}: {exc.message}; the experiment must provide it"
        ) from None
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
