"""Tables from a sweep's ledger: the tidy run table, the repeat aggregate, the status.

One row per run with its parameters, seed, status, measures and times, as a pandas
DataFrame; ``aggregate`` groups repeats (same experiment and parameters, other seeds)
into mean and standard deviation per measure.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from orchestrator.errors import ConfigError
from orchestrator.sweep.ledger import Ledger

if TYPE_CHECKING:
    import pandas as pd

FORMATS = ("csv", "parquet", "json", "table")
RUN_COLUMNS = ("run_id", "experiment", "label")
TAIL_COLUMNS = (
    "loop_time_s",
    "wall_time_s",
    "attempts",
    "host",
    "started_at",
    "finished_at",
    "failure_kind",
    "failure_reason",
)
TABLE_TAIL = ("wall_time_s", "failure_kind")


def _ordered_keys(dicts: list[dict[str, Any]]) -> list[str]:
    keys: dict[str, None] = {}
    for d in dicts:
        keys.update(dict.fromkeys(d))
    return list(keys)


def results_frame(out_dir: Path, *, aggregate: bool = False) -> pd.DataFrame:
    """The runs recorded in ``out_dir``'s ledger, one row each (or grouped repeats)."""
    import pandas as pd

    with Ledger.of(out_dir, create=False) as ledger:
        rows = ledger.rows()
    parameters = _ordered_keys([r["parameters"] for r in rows])
    measures = [m for m in _ordered_keys([r["measures"] for r in rows]) if m not in parameters]
    records = []
    for r in rows:
        record = {"run_id": r["id"], "experiment": r["experiment"], "label": r["label"]}
        record |= {p: r["parameters"].get(p) for p in parameters}
        record |= {"seed": r["seed"], "status": r["status"]}
        record |= {m: r["measures"].get(m) for m in measures}
        record |= {k: r[k] for k in TAIL_COLUMNS}
        records.append(record)
    columns = [*RUN_COLUMNS, *parameters, "seed", "status", *measures, *TAIL_COLUMNS]
    frame = pd.DataFrame.from_records(records, columns=columns)
    frame.attrs |= {"parameters": parameters, "measures": measures}
    return _aggregate(frame) if aggregate else frame


def _aggregate(frame: pd.DataFrame) -> pd.DataFrame:
    """Mean and std of every numeric measure over the complete repeats of each set."""
    import pandas as pd

    parameters, measures = frame.attrs["parameters"], frame.attrs["measures"]
    keys = ["experiment", "label", *parameters]
    counts = frame.groupby(keys, dropna=False, sort=False).agg(
        runs=("run_id", "size"), complete=("status", lambda s: int((s == "complete").sum()))
    )
    complete = frame[frame["status"] == "complete"]
    numeric = [
        m
        for m in measures
        if pd.api.types.is_numeric_dtype(complete[m]) or pd.api.types.is_bool_dtype(complete[m])
    ]
    values = complete[keys + numeric].copy()
    values[numeric] = values[numeric].astype(float)
    stats = values.groupby(keys, dropna=False, sort=False)[numeric].agg(["mean", "std"])
    stats.columns = [f"{m}_{stat}" for m, stat in stats.columns]
    table = counts.join(stats).reset_index()
    table.attrs |= {"parameters": parameters, "measures": numeric}
    return table


def render_results(frame: pd.DataFrame, fmt: str, path: Path | None = None) -> str | Path:
    """The table as text (csv, json, table) or written to ``path`` (any; parquet needs it)."""
    if fmt not in FORMATS:
        raise ConfigError(f"--format: {fmt!r} is not one of {', '.join(FORMATS)}", "--format")
    if fmt == "parquet":
        if path is None:
            raise ConfigError("--format parquet is binary: give --output FILE", "--output")
        frame.to_parquet(path, index=False)
        return Path(path)
    if fmt == "csv":
        text = frame.to_csv(index=False)
    elif fmt == "json":
        text = frame.to_json(orient="records", indent=2)
    else:
        text = _table(frame)
    if path is not None:
        Path(path).write_text(text)
        return Path(path)
    return text


def _table(frame: pd.DataFrame) -> str:
    if frame.empty:
        return "(no runs)"
    shown = frame.copy()
    if "run_id" in shown:
        shown["run_id"] = shown["run_id"].str[:12]
        keep = [c for c in shown.columns if c not in TAIL_COLUMNS or c in TABLE_TAIL]
        shown = shown[keep].drop(columns=["experiment"])
    return shown.to_string(index=False, float_format=lambda v: f"{v:.4g}")


def sweep_status(out_dir: Path) -> dict[str, Any]:
    """Run counts by status and the failures with their kinds and reasons."""
    with Ledger.of(out_dir, create=False) as ledger:
        counts = ledger.counts()
        failed = ledger.rows("failed")
    return {
        "out_dir": str(out_dir),
        "total": sum(counts.values()),
        "counts": counts,
        "failures": [failure_summary(row) for row in failed],
    }


def failure_summary(row: dict[str, Any]) -> dict[str, Any]:
    """What a reader needs to know about a failed run: which one, and why."""
    keys = ("id", "label", "parameters", "seed", "failure_kind", "failure_reason")
    return {k: row[k] for k in keys}
