"""Failures the engine hides behind exit 0 or garbled output are classified loudly."""

import contextlib
import os
import threading
from pathlib import Path

import pytest

from orchestrator.errors import SimulationError
from orchestrator.inputs.engine import EngineConfig
from orchestrator.io.enginelog import parse_log
from orchestrator.run.engine import run_engine
from orchestrator.run.pipeline import execute
from orchestrator.run.runspec import build_specs
from orchestrator.workflow.load import load_workflow
from tests.conftest import REPO

pytestmark = pytest.mark.engine

SMOKE = REPO / "workflows" / "lifting_cylinder_smoke.yaml"


def test_a_broken_deck_is_an_engine_error_with_the_liggghts_message(tmp_path):
    deck = tmp_path / "deck.in"
    deck.write_text("atom_style granular\nunits si\nfix nonsense all no/such/style 1\n")
    with pytest.raises(SimulationError) as info:
        run_engine(deck, EngineConfig(timeout_s=60))
    err = info.value
    assert err.kind == "engine_error"
    assert err.reason.startswith("ERROR")
    assert err.run_dir == tmp_path
    assert "ERROR" in err.log_tail


def test_liggghts_missing_from_path_is_missing_engine(tmp_path):
    deck = tmp_path / "deck.in"
    deck.write_text("units si\n")
    with pytest.raises(SimulationError) as info:
        run_engine(deck, EngineConfig(executable="liggghts-not-installed"))
    assert info.value.kind == "missing_engine"


def test_a_time_step_above_the_rayleigh_time_fails_loudly_not_silently(tmp_path):
    """At 2 Rayleigh times LIGGGHTS alone exits 0 after deleting the particles that fly out;
    the deck's checks must turn that into a recorded failure, never a measured angle."""
    workflow = load_workflow(
        SMOKE,
        [
            "fidelity.timestep_fraction=2.0",
            "fidelity.max_timestep_fraction=3.0",
            "experiments.0.geometry.particles=200",
        ],
    )
    (spec,) = build_specs(workflow)
    result = execute(spec, tmp_path / "run")
    assert result.status == "failed"
    # raising the fraction's guard leaves the check's skin criterion: the engine stops
    assert result.failure_kind == "engine_error"
    assert "check/timestep/gran" in result.failure_reason
    assert not result.measures


def test_a_timeout_kills_the_engine_and_says_so(tmp_path):
    workflow = load_workflow(SMOKE, ["engine.timeout_s=1.5"])
    (spec,) = build_specs(workflow)
    result = execute(spec, tmp_path / "run")
    assert result.status == "failed"
    assert result.failure_kind == "timeout"
    assert "1.5 s" in result.failure_reason


def test_two_mpi_ranks_run_the_same_scene(tmp_path):
    """``engine.mpi_ranks > 1`` goes through mpirun (slower here than one process, but a
    large scene on a cluster node needs it); the particles are all inserted and kept."""
    workflow = load_workflow(SMOKE, ["engine.mpi_ranks=2", "experiments.0.geometry.particles=200"])
    (spec,) = build_specs(workflow)
    result = execute(spec, tmp_path / "run")
    assert result.status == "complete", result.failure_reason
    assert result.measures["particles"] == 200
    assert "on 2 procs" in (tmp_path / "run" / "log.liggghts").read_text()


#: A tiny granular scene: 1 cm box corner to corner 10 cm, spheres of 2.5 mm, Hertz.
SCENE = """atom_style granular
atom_modify map array
boundary f f f
newton off
communicate single vel yes
units si
region domain block -0.05 0.05 -0.05 0.05 0.0 0.1 units box
create_box 1 domain
neighbor 0.002 bin
neigh_modify delay 0
fix m1 all property/global youngsModulus peratomtype 5.0e6
fix m2 all property/global poissonsRatio peratomtype 0.3
fix m3 all property/global coefficientRestitution peratomtypepair 1 0.5
fix m4 all property/global coefficientFriction peratomtypepair 1 0.5
pair_style gran model hertz tangential history
pair_coeff * *
timestep 1.0e-5
fix gravity all gravity 9.81 vector 0.0 0.0 -1.0
fix floor all wall/gran model hertz tangential history primitive type 1 zplane 0.0
fix pt all particletemplate/sphere 15485863 atom_type 1 density constant 2500 radius constant 0.0025
fix pdd all particledistribution/discrete 32452843 1 pt 1.0
fix integrate all nve/sphere
thermo_style custom step atoms ke
thermo 100
"""


def engine_run(tmp_path, deck_text: str, **config) -> SimulationError:
    deck = tmp_path / "deck.in"
    deck.write_text(deck_text)
    with pytest.raises(SimulationError) as info:
        run_engine(deck, EngineConfig(timeout_s=60, **config))
    return info.value


def test_an_insertion_region_too_small_for_its_count_is_underfilled_though_it_exits_0(tmp_path):
    """A 2 cm cube holds some 60 spheres of 5 mm, not 400: LIGGGHTS warns and exits 0."""
    deck = SCENE + (
        "region fill block -0.01 0.01 -0.01 0.01 0.01 0.03 units box\n"
        "fix fill all insert/pack seed 49979687 distributiontemplate pdd insert_every once"
        " overlapcheck yes all_in yes particles_in_region 400 region fill\n"
        "run 200\n"
        'print "DEMCAL_DONE atoms=0 time=0"\n'
    )
    err = engine_run(tmp_path, deck)
    assert err.kind == "underfilled"
    assert err.returncode == 0
    inserted = parse_log((tmp_path / "log.liggghts").read_text(errors="replace")).inserted
    assert 0 < inserted < 400
    assert f"only {inserted} particles were inserted" in err.reason


def test_particles_leaving_the_box_are_lost_atoms_with_the_lost_guard_raised(tmp_path):
    """Twenty spheres shot sideways at 5 m/s leave the 10 cm box in ~600 steps; with
    ``thermo_modify lost error`` (the decks' guard) the engine stops. (LIGGGHTS prints the
    current count twice: "original 18 current 18".)"""
    deck = SCENE + (
        "thermo_modify lost error\n"
        "region fill block -0.02 0.02 -0.02 0.02 0.01 0.05 units box\n"
        "fix fill all insert/pack seed 49979687 distributiontemplate pdd vel constant 5.0 0.0 0.0"
        " insert_every once overlapcheck yes all_in yes particles_in_region 20 region fill\n"
        "run 3000\n"
        'print "DEMCAL_DONE atoms=0 time=0"\n'
    )
    err = engine_run(tmp_path, deck)
    assert err.kind == "lost_atoms"
    assert err.reason.startswith("ERROR: Lost atoms")
    summary = parse_log((tmp_path / "log.liggghts").read_text(errors="replace"))
    assert summary.inserted == 20 and not summary.has("DEMCAL_DONE")


def test_a_speed_blow_up_is_unstable_though_the_engine_finishes(tmp_path):
    """A hundred 5 mm spheres inserted without overlap check into a 1 cm cube fly apart at
    tens of m/s; the speed check the templates write after each run (macros.j2
    unstable_check, here with a 30 m/s bound) marks it, and the run is unstable even
    though the deck reaches its end and exits 0."""
    deck = SCENE.replace(
        "thermo_style custom step atoms ke\n",
        "variable speed2 atom vx*vx+vy*vy+vz*vz\n"
        "compute max_speed2 all reduce max v_speed2\n"
        "variable vmax equal sqrt((c_max_speed2>0)*c_max_speed2)\n"
        "thermo_style custom step atoms ke v_vmax\n",
    ) + (
        "thermo_modify lost ignore\n"
        "region fill block -0.005 0.005 -0.005 0.005 0.01 0.02 units box\n"
        "fix fill all insert/pack seed 49979687 distributiontemplate pdd"
        " insert_every once overlapcheck no particles_in_region 100 region fill\n"
        "run 20\n"
        'if "${vmax} > 30" then "print \'DEMCAL_UNSTABLE phase=fill vmax=${vmax} bound=30\'"'
        ' "jump SELF demcal_abort"\n'
        "label demcal_abort\n"
        'print "DEMCAL_DONE atoms=100 time=0"\n'
    )
    err = engine_run(tmp_path, deck)
    assert err.kind == "unstable"
    assert err.reason.startswith("speed blow-up: phase=fill vmax=")
    assert float(err.reason.split("vmax=")[1].split()[0]) > 30.0
    assert err.returncode == 0


def test_an_error_on_the_screen_only_after_the_log_is_closed_is_still_an_engine_error(tmp_path):
    err = engine_run(tmp_path, "log none\nunits si\ndemcal_no_such_command 1\n")
    assert err.kind == "engine_error"
    assert err.reason.startswith("ERROR: Unknown command: demcal_no_such_command")
    assert "ERROR" not in (tmp_path / "log.liggghts").read_text(errors="replace")
    assert err.reason in (tmp_path / "engine.stdout").read_text(errors="replace")


def test_a_one_rank_error_aborts_through_mpi_and_is_an_engine_error(tmp_path):
    """``read_restart`` of a missing file is a one-process error: LIGGGHTS calls MPI_Abort,
    which Open MPI reports on stderr; with the log closed the screen has the ERROR."""
    err = engine_run(tmp_path, "log none\natom_style granular\nread_restart no.such.restart\n")
    assert err.kind == "engine_error"
    assert err.reason.startswith("ERROR on proc 0: Cannot open restart file no.such.restart")
    assert "MPI_ABORT" in (tmp_path / "engine.stderr").read_text(errors="replace")
    assert err.returncode != 0


def test_an_engine_stopped_on_request_is_ended_and_reported_interrupted(tmp_path):
    deck = SCENE + (
        "region fill block -0.02 0.02 -0.02 0.02 0.01 0.05 units box\n"
        "fix fill all insert/pack seed 49979687 distributiontemplate pdd insert_every once"
        " overlapcheck yes all_in yes particles_in_region 50 region fill\n"
        "run 100000000\n"
    )
    stop = threading.Event()
    stop.set()  # before the first poll: the engine is ended at once, no clock in the test
    deck_path = tmp_path / "deck.in"
    deck_path.write_text(deck)
    with pytest.raises(SimulationError) as info:
        run_engine(deck_path, EngineConfig(timeout_s=60), stop=stop)
    assert info.value.kind == "interrupted"
    # ended, not left running in the folder (LIGGGHTS exits 0 on SIGTERM here); on a
    # loaded machine it may be ended before it opened its log
    log = tmp_path / "log.liggghts"
    assert not log.exists() or "Loop time" not in log.read_text(errors="replace")
    assert engines_in(tmp_path) == []


def engines_in(folder) -> list[int]:
    """Processes whose working directory is ``folder`` (Linux /proc)."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            with contextlib.suppress(OSError):
                if Path(os.readlink(entry / "cwd")) == folder.resolve():
                    found.append(int(entry.name))
    return found
