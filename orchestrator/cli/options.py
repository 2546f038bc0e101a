"""The arguments and options of every ``demcal`` command, top-down as ``--help`` lists
them; ``cli.commands`` pairs each list with its command. The shared ones are defined
once so that a flag means the same everywhere."""

from __future__ import annotations

from pathlib import Path

import click

_file = click.Path(dir_okay=False, path_type=Path)
_folder = click.Path(file_okay=False, path_type=Path)
_existing = click.Path(file_okay=False, exists=True, path_type=Path)
_positive = click.IntRange(min=1)

WORKFLOW = [
    click.argument("workflow", type=_file),
    click.option(
        "--set",
        "overrides",
        multiple=True,
        metavar="KEY=VALUE",
        help="Override a value: rolling_friction=0.2 or contact.rolling_friction=0.2.",
    ),
]
OUT_DIR = click.argument("out", type=_existing)
FORMAT = click.option(
    "--format", "fmt", type=click.Choice(["table", "json"]), default="table", show_default=True
)
EXPERIMENTS = click.option(
    "--experiment", "experiments", multiple=True, help="Only this experiment."
)
EXECUTOR = [  # every command that launches runs
    click.option("--workers", type=_positive, default=None, help="Runs at a time."),
    click.option("--executor", "executor_kind", type=click.Choice(["local", "dask"]), default=None),
    click.option("--scheduler", metavar="ADDRESS", default=None, help="A running Dask scheduler."),
    click.option("--out", type=_folder, default=None),
]
STATE = click.option(
    "--state",
    type=_file,
    required=True,
    help="JSON file holding what was told so far (created by the first tell).",
)

CHECK = WORKFLOW
RENDER = [*WORKFLOW, EXPERIMENTS, click.option("--out", type=_folder, required=True)]
RUN = [*WORKFLOW, EXPERIMENTS, click.option("--out", type=_folder), FORMAT]
VIEW = [
    click.argument("run_dir", type=_existing),
    click.option("--out", type=_file, help="PNG to write (default RUN_DIR/final.png)."),
]
DENSITY = [
    *WORKFLOW,
    click.option("--experiment", help="The bulk_density experiment to use."),
    click.option("--out", type=_folder),
    click.option("--max-runs", type=int, default=4, show_default=True),
    FORMAT,
]
MEASURE_PHOTO = [
    click.argument("image", type=click.Path(dir_okay=False, exists=True, path_type=Path)),
    click.option("--px-per-m", type=float, help="Scale, for heights in metres."),
    click.option("--roi", metavar="X,Y,W,H", help="Region of interest in pixels."),
    FORMAT,
]
SWEEP = [
    *WORKFLOW,
    *EXECUTOR,
    click.option("--retry-failed", is_flag=True, help="Run the failed runs again too."),
    FORMAT,
]
STATUS = [
    OUT_DIR,
    FORMAT,
    click.option(
        "--repair", is_flag=True, help="Rebuild the ledger from the run directories first."
    ),
]
RESULTS = [
    OUT_DIR,
    click.option(
        "--format",
        "fmt",
        type=click.Choice(["table", "csv", "json", "parquet"]),
        default="table",
        show_default=True,
    ),
    click.option("--aggregate", is_flag=True, help="Mean and std over the repeats of each set."),
    click.option("--output", type=_file),
]
CALIBRATE = [
    *WORKFLOW,
    *EXECUTOR,
    click.option("--keep-going", is_flag=True, help="Staged: go on after a no_overlap stage."),
    FORMAT,
]
ANALYSE = [OUT_DIR, FORMAT]
ASK = [
    *WORKFLOW,
    STATE,
    click.option("--n", "count", type=_positive, help="How many sets."),
    click.option("--result", "show_result", is_flag=True, help="Print the result instead."),
]
TELL = [
    *WORKFLOW,
    STATE,
    click.option("--params", required=True, help='JSON: {"sliding_friction": 0.4, ...}'),
    click.option("--measures", help='JSON: {"aor_deg": 31.2, ...}'),
    click.option("--failed", metavar="KIND", help="The run failed (e.g. unstable)."),
    click.option(
        "--level",
        metavar="RUNG",
        help="Multi-fidelity: the rung the set ran at (the level ask printed).",
    ),
    click.option(
        "--cost",
        type=float,
        help="Multi-fidelity: the run's cost (e.g. its particle-steps), when the rung has none.",
    ),
]
REPORT = [OUT_DIR]
FIDELITY = [
    *WORKFLOW,
    click.option("--experiment", help="The experiment to ladder (its name)."),
    click.option("--seeds", type=_positive, help="Seeds per rung."),
    click.option("--workers", type=_positive, default=1, show_default=True),
    click.option("--out", type=_folder),
    click.option(
        "--apply",
        "apply_to",
        type=_file,
        help="Write a copy of WORKFLOW with the recommended fidelity here.",
    ),
    click.option(
        "--fidelities",
        "fidelities_to",
        type=_file,
        help="Write a copy of WORKFLOW with calibration.fidelities (multi-fidelity GSMC): "
        "the cheapest rung that follows the most faithful one across --sets, and the "
        "faithful deck.",
    ),
    click.option(
        "--sets",
        default=None,
        help="Run every rung at these parameter sets: low, high (friction corners of the "
        "box) and/or given (default with --fidelities: low,high).",
    ),
    FORMAT,
]
NEW = [
    click.argument("material"),
    click.option(
        "--tests",
        required=True,
        metavar="KIND,KIND",
        help="Experiment kinds, comma-separated (demcal describe KIND explains one).",
    ),
    click.option("--radius", type=float, required=True, help="Particle radius in m."),
    click.option(
        "--grade",
        type=click.Choice(["smoke", "calibration"]),
        default="smoke",
        show_default=True,
        help="smoke: the CI decks' reduced rigs; calibration: the experiments' defaults.",
    ),
    click.option("-o", "--output", type=_file, help="Write here (default: stdout)."),
    click.option("--force", is_flag=True, help="Overwrite an existing --output file."),
]
DESCRIBE = [click.argument("kind"), FORMAT]
QUALIFY = [
    *WORKFLOW,
    click.option("--experiment", help="The experiment to qualify (its name)."),
    click.option("--seeds", type=click.IntRange(min=5), default=5, show_default=True),
    click.option(
        "--sets",
        default="low,high",
        show_default=True,
        help="Parameter sets: low, high (friction corners of the box) and/or given.",
    ),
    click.option(
        "--knobs",
        default=None,
        help="Comma-separated knobs (default particles,youngs_modulus,timestep_fraction,"
        "depth; also speed, settle_velocity).",
    ),
    click.option("--workers", type=_positive, default=1, show_default=True),
    click.option("--out", type=_folder),
    click.option("--report-only", is_flag=True, help="Run nothing: judge what OUT's ledger holds."),
    FORMAT,
]
