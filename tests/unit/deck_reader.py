"""A small reader of LIGGGHTS decks for tests: the commands a rendered deck gives the
engine, read back the way the engine reads them, so that a test can ask which value a
property holds for which atom-type pair instead of searching the text.

It knows only what the demcal templates write: ``#`` comments (outside quotes), ``&``
line continuation, quoted words, and the arguments of ``fix ... property/global``,
``particletemplate/*``, ``particledistribution/discrete``, ``wall/gran``,
``mesh/surface``, ``check/timestep/gran``, ``create_box``, ``create_atoms``, ``set``,
``timestep`` and ``thermo_modify``.
"""

from __future__ import annotations

import shlex
from dataclasses import dataclass, field


@dataclass(frozen=True)
class Command:
    name: str
    args: tuple[str, ...]
    line: int  # 1-based line of the deck where the command starts


def _strip_comment(line: str) -> str:
    quote = None
    for i, char in enumerate(line):
        if quote:
            if char == quote:
                quote = None
        elif char in "\"'":
            quote = char
        elif char == "#":
            return line[:i]
    return line


def commands(text: str) -> list[Command]:
    """Every command of ``text`` in order, comments dropped and continuations joined."""
    found, pending, start = [], "", 0
    for number, raw in enumerate(text.splitlines(), start=1):
        line = _strip_comment(raw).rstrip()
        if not pending:
            start = number
        if line.endswith("&"):
            pending += line[:-1] + " "
            continue
        line, pending = pending + line, ""
        words = shlex.split(line, posix=True)
        if words:
            found.append(Command(words[0], tuple(words[1:]), start))
    return found


@dataclass(frozen=True)
class Fix:
    id: str
    group: str
    style: str
    args: tuple[str, ...]
    line: int

    def keyword(self, name: str, count: int = 1) -> tuple[str, ...]:
        """The ``count`` words after keyword ``name`` (KeyError when it is absent)."""
        if name not in self.args:
            raise KeyError(f"fix {self.id} ({self.style}) has no keyword {name!r}")
        at = self.args.index(name)
        return self.args[at + 1 : at + 1 + count]


def fixes(text: str, style: str | None = None) -> list[Fix]:
    """The ``fix`` commands (of ``style``), in deck order."""
    found = []
    for c in commands(text):
        if c.name == "fix" and len(c.args) >= 3 and (style is None or c.args[2] == style):
            found.append(Fix(c.args[0], c.args[1], c.args[2], c.args[3:], c.line))
    return found


@dataclass(frozen=True)
class PerTypePair:
    """A ``peratomtypepair N v11 v12 ... vNN`` matrix (row-major, 1-based types)."""

    n: int
    values: tuple[float, ...]

    def at(self, i: int, j: int) -> float:
        if not (1 <= i <= self.n and 1 <= j <= self.n):
            raise IndexError(f"type pair ({i}, {j}) outside a {self.n}x{self.n} matrix")
        return self.values[(i - 1) * self.n + (j - 1)]


@dataclass(frozen=True)
class GlobalProperty:
    name: str
    kind: str  # peratomtype, peratomtypepair or scalar
    values: tuple[float, ...]
    fix_id: str
    pair: PerTypePair | None = None

    def of_type(self, t: int) -> float:
        assert self.kind == "peratomtype", f"{self.name} is {self.kind}, not peratomtype"
        return self.values[t - 1]


def global_properties(text: str) -> dict[str, GlobalProperty]:
    """``fix ID all property/global NAME KIND values...`` by property NAME.

    A property defined twice is an error here: the deck would say two things.
    """
    found: dict[str, GlobalProperty] = {}
    for fix in fixes(text, "property/global"):
        name, kind, *rest = fix.args
        if name in found:
            raise ValueError(
                f"property {name} is defined twice (fix {found[name].fix_id}, {fix.id})"
            )
        if kind == "peratomtypepair":
            n, values = int(rest[0]), tuple(float(v) for v in rest[1:])
            if len(values) != n * n:
                raise ValueError(f"{name}: {len(values)} values for a {n}x{n} matrix")
            found[name] = GlobalProperty(name, kind, values, fix.id, PerTypePair(n, values))
        else:
            found[name] = GlobalProperty(name, kind, tuple(float(v) for v in rest), fix.id)
    return found


@dataclass(frozen=True)
class ParticleTemplate:
    id: str
    style: str  # sphere or multisphere
    atom_type: int
    density: float
    radius: float | None  # spheres
    spheres: tuple[tuple[float, float, float, float], ...] = field(default=())  # clumps

    @property
    def sphere_radii(self) -> tuple[float, ...]:
        return (self.radius,) if self.radius is not None else tuple(s[3] for s in self.spheres)


def particle_templates(text: str) -> dict[str, ParticleTemplate]:
    found = {}
    for fix in fixes(text):
        if not fix.style.startswith("particletemplate/"):
            continue
        style = fix.style.split("/", 1)[1]
        (atom_type,) = fix.keyword("atom_type")
        constant, density = fix.keyword("density", 2)
        assert constant == "constant", f"{fix.id}: density {constant}"
        radius, spheres = None, ()
        if style == "sphere":
            constant, value = fix.keyword("radius", 2)
            assert constant == "constant", f"{fix.id}: radius {constant}"
            radius = float(value)
        else:
            (count,) = fix.keyword("nspheres")
            words = fix.keyword("spheres", 4 * int(count))
            numbers = [float(w) for w in words]
            spheres = tuple(tuple(numbers[k : k + 4]) for k in range(0, len(numbers), 4))
        found[fix.id] = ParticleTemplate(
            fix.id, style, int(atom_type), float(density), radius, spheres
        )
    return found


def distribution(text: str) -> tuple[str, dict[str, float]]:
    """The one ``particledistribution/discrete[/numberbased]``: style and template -> fraction."""
    (fix,) = [f for f in fixes(text) if f.style.startswith("particledistribution/discrete")]
    count = int(fix.args[1])
    pairs = fix.args[2 : 2 + 2 * count]
    return fix.style, {pairs[k]: float(pairs[k + 1]) for k in range(0, len(pairs), 2)}


def values_of(text: str, name: str) -> list[tuple[str, ...]]:
    """The arguments of every command ``name``."""
    return [c.args for c in commands(text) if c.name == name]


def timestep(text: str) -> float:
    (args,) = values_of(text, "timestep")
    return float(args[0])


def box_types(text: str) -> int:
    (args,) = values_of(text, "create_box")
    return int(args[0])


def contact_model(words: tuple[str, ...]) -> str:
    """The ``model ... rolling_friction X`` words of a pair_style or wall/gran command."""
    start = words.index("model")
    end = words.index("rolling_friction") + 2
    return " ".join(words[start:end])
