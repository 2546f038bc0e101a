"""The output folder's layout: every file and folder name demcal writes, spelled once.

An output folder (``--out``, or ``output.dir`` of the workflow) holds::

    ledger.sqlite            the run store (one row per run)
    .sweep.lock              held while a sweep or run writes to the folder
    runs/<run id>/           one folder per run, named by the hash of its inputs
        inputs.json spec.json render.json deck.in *.stl   immutable inputs
        log.liggghts engine.stdout engine.stderr final.dump result.json   outputs
        final.vtp                the final frame for ParaView (every complete run)
        final_<mesh>_<step>.stl, final_<mesh>.vtp   each rig mesh where the run left it
        paraview/<dump>.pvd, paraview/<dump>/<step>.vtp   a deck's dump series
                                 (output.keep_dumps: all)
    calibration/             calibration.json workflow.json calibration.png ...
    stages/<stage>/stage.json and stages.json   the staged procedure
    fidelity/                fidelity.csv fidelity.json and charts
    qualify/<experiment>/    qualify.csv qualify.json qualify.md qualify.png
    report.html summary.md summary.json
"""

from __future__ import annotations

from pathlib import Path

LEDGER_NAME = "ledger.sqlite"
LOCK_NAME = ".sweep.lock"

RUNS_DIR = "runs"
INPUTS_NAME = "inputs.json"
SPEC_NAME = "spec.json"
RENDER_NAME = "render.json"
DECK_NAME = "deck.in"
LOG_NAME = "log.liggghts"
STDOUT_NAME = "engine.stdout"
STDERR_NAME = "engine.stderr"
FINAL_DUMP = "final.dump"
RUN_RESULT_NAME = "result.json"
SIDE_VIEW_NAME = "final.png"
FINAL_VTP = "final.vtp"
PARAVIEW_DIR = "paraview"

CALIBRATION_DIR = "calibration"
CALIBRATION_RESULT_NAME = "calibration.json"
WORKFLOW_COPY = "workflow.json"

STAGES_DIR = "stages"
STAGE_FILE = "stage.json"
STAGES_SUMMARY = "stages.json"

FIDELITY_DIR = "fidelity"
FIDELITY_TABLE = "fidelity.csv"
FIDELITY_SUMMARY = "fidelity.json"
FIDELITY_MD = "fidelity.md"

QUALIFY_DIR = "qualify"
QUALIFY_TABLE = "qualify.csv"
QUALIFY_SUMMARY = "qualify.json"
QUALIFY_MD = "qualify.md"
QUALIFY_CHART = "qualify.png"

REPORT_NAME = "report.html"
SUMMARY_MD = "summary.md"
SUMMARY_JSON = "summary.json"


def runs_dir(out_dir: Path) -> Path:
    return Path(out_dir) / RUNS_DIR


def run_dir(out_dir: Path, run_id: str) -> Path:
    return runs_dir(out_dir) / run_id


#: A rig mesh's frames of a dump series ``<series>.dump``: ``<series>_<mesh>_<step>`` +
#: this suffix (LIGGGHTS's ``dump mesh/stl`` puts the step where the ``*`` is).
RIG_FRAME_SUFFIX = ".rig.stl"


def rig_frame_pattern(series: str, mesh: str) -> str:
    """The ``dump mesh/stl`` file name of a rig mesh's frames in a dump series."""
    return f"{series}_{mesh}_*{RIG_FRAME_SUFFIX}"


#: The rig at the end of a run, for ParaView beside ``final.vtp``: each rig mesh the scene
#: still holds at its end, and a mesh removed before the end (the lifted cylinder) at its
#: last position, as ``final_<mesh>_<step>.stl`` (``write_dump mesh/stl`` needs the ``*``
#: and puts the step there) and as ``final_<mesh>.vtp``. The input ``<mesh>.stl`` files
#: are the rig where the deck reads it, before it moves.
FINAL_RIG_PREFIX = "final_"
FINAL_RIG_STL_SUFFIX = ".stl"
FINAL_RIG_VTP_SUFFIX = ".vtp"
#: Those files as a message names them.
FINAL_RIG_VTP_NAMES = f"{FINAL_RIG_PREFIX}<mesh>{FINAL_RIG_VTP_SUFFIX}"


def final_rig_pattern(mesh: str) -> str:
    """The ``write_dump mesh/stl`` file name of a rig mesh at the end of a run."""
    return f"{FINAL_RIG_PREFIX}{mesh}_*{FINAL_RIG_STL_SUFFIX}"


def final_rig_vtp(run_dir: Path, mesh: str) -> Path:
    """The ParaView file of a rig mesh at the end of a run."""
    return Path(run_dir) / f"{FINAL_RIG_PREFIX}{mesh}{FINAL_RIG_VTP_SUFFIX}"


def is_final_rig(name: str) -> bool:
    """Whether a run folder's file ``name`` is a rig mesh at the end of the run."""
    if not name.startswith(FINAL_RIG_PREFIX):
        return False
    if name.endswith(FINAL_RIG_VTP_SUFFIX):
        return True
    mesh, _, step = name[len(FINAL_RIG_PREFIX) :].removesuffix(FINAL_RIG_STL_SUFFIX).rpartition("_")
    return name.endswith(FINAL_RIG_STL_SUFFIX) and bool(mesh) and step.isdigit()


def series_files(run_dir: Path, dump_stem: str, steps) -> tuple[Path, list[Path]]:
    """The ``.pvd`` collection of one dump series and the ``.vtp`` file of each step."""
    folder = Path(run_dir) / PARAVIEW_DIR
    return folder / f"{dump_stem}.pvd", [folder / dump_stem / f"{s:012d}.vtp" for s in steps]


def ledger_path(out_dir: Path) -> Path:
    return Path(out_dir) / LEDGER_NAME


def calibration_dir(out_dir: Path) -> Path:
    return Path(out_dir) / CALIBRATION_DIR
