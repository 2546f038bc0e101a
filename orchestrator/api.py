"""The Python API behind the CLI commands: check, render and run a workflow."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from orchestrator.calibrate.objective import compare
from orchestrator.run.deck import render, render_text
from orchestrator.run.pipeline import RunResult, execute
from orchestrator.run.runspec import build_specs
from orchestrator.workflow.schema import Workflow, load_workflow

#: make(label) -> (update(sim_time, phase), close())
ProgressFactory = Callable[[str], tuple[Callable[[float, str], None], Callable[[], None]]]


def check_workflow(source, overrides: list[str] | None = None) -> tuple[Workflow, list[str]]:
    """Validate the workflow and render every deck in memory; return the warnings."""
    workflow = load_workflow(source, overrides)
    warnings = []
    for spec in build_specs(workflow):
        _, scene, _ = render_text(spec)
        warnings += [f"{spec.label}: {w}" for w in scene.warnings]
    return workflow, warnings


def render_decks(source, overrides, experiments, out: Path) -> list[Path]:
    workflow = load_workflow(source, overrides)
    return [
        render(spec, Path(out) / spec.label).deck
        for spec in build_specs(workflow, experiments=experiments or None)
    ]


def run_once(
    source,
    overrides: list[str] | None = None,
    experiments: list[str] | None = None,
    out: Path | None = None,
    progress: ProgressFactory | None = None,
) -> list[RunResult]:
    """Run each selected experiment once; failures come back as failed results."""
    workflow = load_workflow(source, overrides)
    base = Path(out) if out is not None else workflow.output_dir
    results = []
    for spec in build_specs(workflow, experiments=experiments or None):
        update, close = progress(spec.label) if progress else (None, lambda: None)
        try:
            result = execute(spec, base / "runs" / spec.run_id, on_progress=update)
        finally:
            close()
        targets = workflow.experiment(spec.label).targets
        result.targets = {c.measure: c.to_json() for c in compare(result.measures, targets)}
        results.append(result)
    return results


def view_run(run_dir: Path, out: Path | None = None) -> Path:
    """Side and top view of a run's final frame, as PNG (default RUN_DIR/final.png)."""
    from orchestrator.io.dump import read_dump
    from orchestrator.layout import FINAL_DUMP
    from orchestrator.report.views import plot_side_view

    run_dir = Path(run_dir)
    frame = read_dump(run_dir / FINAL_DUMP)
    return plot_side_view(frame, out or run_dir / "final.png", title=run_dir.name[:12])
