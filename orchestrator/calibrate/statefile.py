"""Ask/tell through a state file, for batch scripts on clusters: ``demcal ask`` prints the
next parameter sets, ``demcal tell`` records one result; the calibrator is rebuilt from
the file each time, so the scripts hold no state of their own."""

from __future__ import annotations

import json
from pathlib import Path

from orchestrator.calibrate.base import Calibrator, Result
from orchestrator.calibrate.factorial import Factorial
from orchestrator.calibrate.loop import make_calibrator
from orchestrator.workflow.load import load_workflow


def _state_calibrator(source, overrides, state: Path) -> tuple[Calibrator, dict]:
    workflow = load_workflow(source, overrides)
    calibrator = make_calibrator(workflow)
    data = json.loads(state.read_text()) if state.exists() else {"observations": []}
    if isinstance(calibrator, Factorial):
        calibrator.ask()
    for obs in data["observations"]:
        calibrator.tell(obs["parameters"], obs.get("measures"), failed=obs.get("failed"))
    return calibrator, data


def ask_batch(source, overrides, state: Path, n: int | None = None) -> list[dict[str, float]]:
    """The next parameter sets to run, given everything told into ``state`` so far."""
    calibrator, _ = _state_calibrator(source, overrides, Path(state))
    if isinstance(calibrator, Factorial):
        told = {tuple(o.params.values()) for o in calibrator.observations}
        todo = [p for p in calibrator.grid if tuple(p.values()) not in told]
        return todo[:n] if n else todo
    return calibrator.ask(n)


def tell_batch(
    source, overrides, state: Path, params: dict, measures: dict | None, failed: str | None
) -> int:
    """Record one result in ``state`` (validated by the calibrator); returns the count."""
    state = Path(state)
    calibrator, data = _state_calibrator(source, overrides, state)
    calibrator.tell(params, measures, failed=failed)
    data["observations"].append({"parameters": params, "measures": measures, "failed": failed})
    state.write_text(json.dumps(data, indent=2))
    return len(data["observations"])


def state_result(source, overrides, state: Path) -> Result:
    calibrator, _ = _state_calibrator(source, overrides, Path(state))
    return calibrator.result()
