"""Mutation check: deliberate bugs the engine-free tests must catch (issue 20).

Each mutation is applied to a temporary copy of the repository (its tracked files, and
untracked files that are not ignored, as they are in the working tree); the targeted
engine-free tests are run there with ``PYTHONPATH`` and ``DEMCAL_TEMPLATES`` pointing at
the copy, and must FAIL. The unmutated copy must pass the same tests first. Prints a table
``mutation | caught by | result`` and exits non-zero when a mutation survives, when a
mutation no longer applies (its text is gone from the file: update the mutation), or when
the unmutated copy fails.

Not collected by pytest (the name has no ``test_`` prefix); run by ``.ci/test``:

    .venv/bin/python tests/mutation_check.py [--jobs 2]
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SEMANTICS = "tests/unit/run/test_deck_semantics.py"
PAIRS = f"{SEMANTICS}::test_every_pair_value_reaches_its_type_pair"
TYPES = f"{SEMANTICS}::test_particles_are_type_1_and_every_wall_type_2"
COHESION = f"{SEMANTICS}::test_sjkr_cohesion_is_particle_particle_only_and_in_every_contact_law"
GUARDS = f"{SEMANTICS}::test_the_timestep_guards_are_on_before_the_first_run"
TIMESTEP = f"{SEMANTICS}::test_the_timestep_is_the_fraction_of_the_smallest_spheres_rayleigh_time"
DECK = "tests/unit/run/test_deck.py"
AOR = "tests/unit/measures/test_aor.py"
TIMEOUT_S = 300


@dataclass(frozen=True)
class Mutation:
    name: str
    path: str
    old: str
    new: str
    tests: tuple[str, ...]


def swap_in_macros(prop: str) -> Mutation:
    """Reverse a pair matrix in the template: the particle-particle value moves to
    wall-wall and particle-particle takes the particle-wall value."""
    old = f'peratomtypepair {{{{ n_types }}}} {{{{ {prop} | join(" ") }}}}'
    new = f'peratomtypepair {{{{ n_types }}}} {{{{ {prop} | reverse | join(" ") }}}}'
    return Mutation(f"macros.j2: {prop} matrix reversed", "templates/macros.j2", old, new, (PAIRS,))


def swap_in_context(name: str, particle: str, wall: str) -> Mutation:
    """Swap the particle and wall values handed to pair_matrix in contact_context."""
    old = f"pair_matrix(contact.{particle}, contact.{wall})"
    new = f"pair_matrix(contact.{wall}, contact.{particle})"
    return Mutation(
        f"contact_context: {name} particle/wall swapped",
        "orchestrator/run/deck.py",
        old,
        new,
        (PAIRS,),
    )


GUARD = (
    "fix dt_check all check/timestep/gran {{ check_steps }} {{ max_timestep_fraction }} "
    "{{ max_timestep_fraction }} error yes\n"
)

MUTATIONS = (
    swap_in_macros("restitution"),
    swap_in_macros("friction"),
    swap_in_macros("rolling_friction"),
    swap_in_context("restitution", "restitution", "wall_restitution_value"),
    swap_in_context("friction", "sliding_friction", "wall_sliding_friction"),
    swap_in_context("rolling friction", "rolling_friction", "wall_rolling_friction"),
    Mutation(
        "contact_context: cohesion on particle-wall pairs too",
        "orchestrator/run/deck.py",
        "pair_matrix(contact.cohesion_energy_density, 0.0)",
        "pair_matrix(contact.cohesion_energy_density, contact.cohesion_energy_density)",
        (COHESION,),
    ),
    Mutation(
        "deck.py: walls are type 1",
        "orchestrator/run/deck.py",
        "WALL_TYPE = 2",
        "WALL_TYPE = 1",
        (TYPES,),
    ),
    Mutation(
        "macros.j2: time-step guard line dropped", "templates/macros.j2", GUARD, "", (GUARDS,)
    ),
    Mutation(
        "macros.j2: time-step guard only warns",
        "templates/macros.j2",
        GUARD,
        GUARD.replace(" error yes", ""),
        (GUARDS,),
    ),
    Mutation(
        "macros.j2: lost atoms ignored",
        "templates/macros.j2",
        "thermo_modify lost error norm no flush yes",
        "thermo_modify lost ignore norm no flush yes",
        (GUARDS,),
    ),
    Mutation(
        "derived.py: time step from the largest particle",
        "orchestrator/inputs/derived.py",
        "material.min_radius, material.density",
        "material.max_radius, material.density",
        (TIMESTEP, DECK),
    ),
    Mutation(
        "derived.py: Rayleigh constant 0.8766 -> 0.8866",
        "orchestrator/inputs/derived.py",
        "(0.1631 * poisson + 0.8766)",
        "(0.1631 * poisson + 0.8866)",
        (TIMESTEP, DECK),
    ),
    Mutation(
        "aor.py: angle of repose sign flipped",
        "orchestrator/measures/aor.py",
        "aor_deg=float(values.mean())",
        "aor_deg=-float(values.mean())",
        (AOR,),
    ),
)


def repo_files() -> list[str]:
    out = subprocess.run(
        ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
        cwd=REPO,
        check=True,
        capture_output=True,
    ).stdout.decode()
    return sorted({f for f in out.split("\0") if f and (REPO / f).is_file()})


def copy_repo(files: list[str], into: Path) -> Path:
    for name in files:
        target = into / name
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(REPO / name, target)
    return into


def apply(mutation: Mutation, root: Path) -> str | None:
    """Apply ``mutation`` in ``root``; the problem when its text is not there once."""
    path = root / mutation.path
    text = path.read_text()
    count = text.count(mutation.old)
    if count != 1:
        return f"its text occurs {count} times in {mutation.path}"
    path.write_text(text.replace(mutation.old, mutation.new))
    return None


FAILED = re.compile(r"^FAILED (\S+)", re.MULTILINE)
ERROR = re.compile(r"^ERROR (\S+)", re.MULTILINE)


def run_tests(root: Path, tests: tuple[str, ...]) -> tuple[int, str]:
    env = {
        **os.environ,
        "PYTHONPATH": str(root),
        "DEMCAL_TEMPLATES": str(root / "templates"),
        "PYTHONDONTWRITEBYTECODE": "1",
    }
    argv = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", *tests]
    done = subprocess.run(
        argv, cwd=root, env=env, capture_output=True, text=True, timeout=TIMEOUT_S
    )
    return done.returncode, done.stdout + done.stderr


def uses_copy(root: Path) -> bool:
    """The copy's orchestrator is the one imported (not an installed one)."""
    env = {**os.environ, "PYTHONPATH": str(root), "PYTHONDONTWRITEBYTECODE": "1"}
    probe = [sys.executable, "-c", "import orchestrator; print(orchestrator.__file__)"]
    where = subprocess.run(probe, cwd=root, env=env, capture_output=True, text=True).stdout
    return Path(where.strip()).resolve().is_relative_to(root.resolve())


def shown(node_id: str) -> str:
    """A test id without its folders: ``test_aor.py::test_x[20.0]``."""
    path, _, rest = node_id.partition("::")
    return f"{Path(path).name}::{rest}"


def check(mutation: Mutation | None, files: list[str], scratch: Path) -> tuple[str, str, bool]:
    """(caught by, result, ok) for one mutation, or for the unmutated copy (None)."""
    with tempfile.TemporaryDirectory(dir=scratch) as tmp:
        root = copy_repo(files, Path(tmp))
        if mutation is None:
            tests = tuple(sorted({t for m in MUTATIONS for t in m.tests}))
            code, output = run_tests(root, tests)
            if code == 0 and uses_copy(root):
                return "-", "passes", True
            tail = "\n".join(output.strip().splitlines()[-15:])
            return "-", f"FAILS unmutated (exit {code}):\n{tail}", False
        problem = apply(mutation, root)
        if problem is not None:
            return "-", f"NOT APPLIED: {problem}", False
        code, output = run_tests(root, mutation.tests)
    if code == 1 and (hit := FAILED.search(output)):
        return shown(hit.group(1)), "caught", True
    if code == 0:
        return "-", "SURVIVED", False
    hit = ERROR.search(output)
    return (shown(hit.group(1)) if hit else "-"), f"ERROR (pytest exit {code})", False


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=2, help="mutations checked at once")
    args = parser.parse_args(argv)
    started = time.monotonic()
    files = repo_files()
    with tempfile.TemporaryDirectory(prefix="demcal-mutation-") as scratch:
        jobs = [None, *MUTATIONS]
        with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
            results = list(pool.map(lambda m: check(m, files, Path(scratch)), jobs))
    names = ["(unmutated copy)", *(m.name for m in MUTATIONS)]
    width = max(len("mutation"), *(len(n) for n in names))
    caught_width = max(len("caught by"), *(len(r[0]) for r in results))
    print(f"{'mutation':<{width}} | {'caught by':<{caught_width}} | result")
    print(f"{'-' * width}-|-{'-' * caught_width}-|-------")
    for name, (caught_by, result, _) in zip(names, results, strict=True):
        print(f"{name:<{width}} | {caught_by:<{caught_width}} | {result}")
    bad = [n for n, (_, _, ok) in zip(names, results, strict=True) if not ok]
    elapsed = time.monotonic() - started
    if bad:
        print(f"mutation check FAILED ({elapsed:.0f} s): {', '.join(bad)}", file=sys.stderr)
        return 1
    print(f"mutation check: all {len(MUTATIONS)} mutations caught ({elapsed:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
