"""Ask/tell through a state file, for batch scripts on clusters: ``demcal ask`` prints the
next parameter sets, ``demcal tell`` records one result; the calibrator is rebuilt from
the file each time, so the scripts hold no state of their own. Each ``ask`` saves what
the calibrator learned by asking (``Calibrator.loop_state``: GSMC's rounds, which its
stop compares), so a rebuilt calibrator stops as the one that never stopped would.

A multi-fidelity calibration (``calibration.fidelities``) asks each set at a rung: the
set ``ask`` prints carries it as ``level`` (run the set with that rung's overrides), and
``tell`` takes it back with the run's ``cost`` when the rung gives none."""

from __future__ import annotations

import json
from pathlib import Path

from orchestrator.calibrate.base import Calibrator, Result
from orchestrator.calibrate.factorial import Factorial
from orchestrator.calibrate.from_workflow import tell_at, told_calibrator
from orchestrator.calibrate.gsmc_mf import MultiFidelityGSMC
from orchestrator.errors import ConfigError
from orchestrator.workflow.load import load_workflow


def _state_calibrator(source, overrides, state: Path) -> tuple[Calibrator, dict]:
    data = json.loads(state.read_text()) if state.exists() else {"observations": []}
    workflow = load_workflow(source, overrides)
    return told_calibrator(workflow, data["observations"], data.get("loop", {})), data


def ask_batch(source, overrides, state: Path, n: int | None = None) -> list[dict[str, float]]:
    """The next parameter sets to run, given everything told into ``state`` so far."""
    state = Path(state)
    calibrator, data = _state_calibrator(source, overrides, state)
    if isinstance(calibrator, Factorial):
        told = {tuple(o.params.values()) for o in calibrator.observations}
        todo = [p for p in calibrator.grid if tuple(p.values()) not in told]
        return todo[:n] if n else todo
    asked = calibrator.ask(n)
    data["loop"] = calibrator.loop_state()
    state.write_text(json.dumps(data, indent=2, default=float))
    if isinstance(calibrator, MultiFidelityGSMC):
        return [
            {**p, "level": level} for p, level in zip(asked, calibrator.asked_levels, strict=True)
        ]
    return asked


def tell_batch(
    source,
    overrides,
    state: Path,
    params: dict,
    measures: dict | None,
    failed: str | None,
    level: str | None = None,
    cost: float | None = None,
) -> int:
    """Record one result in ``state`` (validated by the calibrator); returns the count.
    ``level`` and ``cost``: the rung the set ran at and the run's cost, for a
    multi-fidelity calibration (refused by any other)."""
    state = Path(state)
    calibrator, data = _state_calibrator(source, overrides, state)
    if level is None and "level" in params:
        level = params["level"]  # the set as ask printed it
    params = {k: v for k, v in params.items() if k != "level"}
    told = {"parameters": params, "measures": measures, "failed": failed}
    if level is not None or cost is not None:
        if not isinstance(calibrator, MultiFidelityGSMC):
            raise ConfigError(
                f"tell: level={level!r} / cost={cost!r} are for a multi-fidelity calibration "
                "(calibration.fidelities); this one has a single rung",
                field="level",
            )
        told |= {"level": level, "cost": cost}
    calibrator.tell(params, measures, failed=failed, **tell_at(told))
    data["observations"].append(told)
    state.write_text(json.dumps(data, indent=2))
    return len(data["observations"])


def state_result(source, overrides, state: Path) -> Result:
    calibrator, _ = _state_calibrator(source, overrides, Path(state))
    return calibrator.result()
