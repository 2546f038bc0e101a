"""Charts of speed against accuracy (issue 8), from the table ``demcal fidelity`` writes.

``plot_runtime_deviation``: per judged measure, the mean wall time of every rung of one
knob (log axis, seed spread as error bars) against its deviation from the most faithful
rung (standard error from the seeds), the tolerance and the Pareto front.
``plot_measure_vs_knob``: per measure, its mean and seed spread against the knob's value,
with the most faithful rung's value and tolerance band. ``plot_runtime_overview``: the
wall time of every experiment's smoke deck on one log axis.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from orchestrator.measures.overlap import OVERLAP_WARNING_RATIO

if TYPE_CHECKING:
    import pandas as pd

MAX_COLUMNS = 3
FRONT_COLOR = "tab:red"
POINT_COLOR = "tab:blue"
STATUS_COLORS = {"complete": "tab:blue", "failed": "tab:red"}


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    return plt


def _grid(plt, count: int, width: float = 4.6, height: float = 3.6):
    columns = min(MAX_COLUMNS, max(1, count))
    rows = math.ceil(count / columns)
    fig, axes = plt.subplots(rows, columns, figsize=(width * columns, height * rows + 0.6))
    axes = np.atleast_1d(axes).ravel()
    for ax in axes[count:]:
        ax.set_visible(False)
    return fig, axes[:count]


def _finite(value) -> float:
    try:
        value = float(value)
    except (TypeError, ValueError):
        return math.nan
    return value if math.isfinite(value) else math.nan


def _zero_if_nan(values) -> np.ndarray:
    array = np.array([_finite(v) for v in values], dtype=float)
    return np.where(np.isfinite(array), array, 0.0)


def _round_ticks(times: np.ndarray) -> list[float] | None:
    """1-2-5 ticks across the times shown (a log axis over less than a decade has none)."""
    if not len(times):
        return None
    low, high = float(np.min(times)), float(np.max(times))
    ticks = [
        m * 10.0**e
        for e in range(math.floor(math.log10(low)) - 1, math.ceil(math.log10(high)) + 1)
        for m in (1, 2, 5)
    ]
    return [t for t in ticks if low / 1.6 <= t <= high * 1.6] or None


def _save(fig, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    _pyplot().close(fig)
    return path


def _short_name(rung: str) -> str:
    """``youngs_modulus=2e+07`` -> ``2e+07``: the axis already names the knob."""
    return rung.split("=", 1)[1] if "=" in rung else rung


def _plain_log_axis(ax, ticks=None) -> None:
    """A log x axis labelled in plain numbers (at ``ticks`` when given)."""
    from matplotlib.ticker import FuncFormatter, NullFormatter

    ax.set_xscale("log")
    if ticks is not None:
        ax.set_xticks(sorted(set(ticks)))
    ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    ax.xaxis.set_minor_formatter(NullFormatter())


def _mark_special(ax, x, y, rows: pd.DataFrame) -> None:
    """A star on the most faithful rung, a ring around the recommended one."""
    for flag, style in (
        ("reference", {"marker": "*", "s": 220, "color": "gold", "edgecolors": "k", "zorder": 5}),
        (
            "recommended",
            {
                "marker": "o",
                "s": 260,
                "facecolors": "none",
                "edgecolors": "tab:green",
                "linewidths": 2.2,
                "zorder": 6,
            },
        ),
    ):
        mask = rows[flag].fillna(False).astype(bool).to_numpy()
        if mask.any():
            ax.scatter(x[mask], y[mask], label=flag.replace("reference", "most faithful"), **style)


def plot_runtime_deviation(
    rows: pd.DataFrame, measures: list[str], path: str | Path, *, title: str = ""
) -> Path:
    """Wall time against |deviation from the most faithful rung|, one panel per measure."""
    plt = _pyplot()
    fig, axes = _grid(plt, len(measures))
    time = np.array([_finite(v) for v in rows["runtime_s"]])
    wall = np.array([_finite(v) for v in rows["wall_time_s_mean"]])
    time_err = _zero_if_nan(rows["wall_time_s_std"]) * np.nan_to_num(time / wall, nan=1.0)
    names = [_short_name(n) for n in rows["rung"]]
    for ax, m in zip(axes, measures, strict=True):
        deviation = np.abs([_finite(v) for v in rows[f"{m}_deviation"]])
        error = _zero_if_nan(rows[f"{m}_deviation_se"])
        ok = np.isfinite(time) & np.isfinite(deviation)
        ax.errorbar(
            time[ok],
            deviation[ok],
            xerr=time_err[ok],
            yerr=error[ok],
            fmt="o",
            color=POINT_COLOR,
            ecolor="0.55",
            capsize=3,
            label="rung (seed error bars)",
        )
        for k in np.flatnonzero(ok):
            ax.annotate(
                names[k],
                (time[k], deviation[k]),
                textcoords="offset points",
                xytext=(5, 5 if k % 2 == 0 else -11),
                fontsize=7,
            )
        front = rows[f"{m}_pareto"].fillna(False).astype(bool).to_numpy() & ok
        if front.any():
            order = np.argsort(time[front])
            ax.step(
                time[front][order],
                deviation[front][order],
                where="post",
                color=FRONT_COLOR,
                ls="--",
                lw=1.3,
                label="Pareto front",
            )
        tolerance = [_finite(v) for v in rows[f"{m}_tolerance"]]
        tolerance = [t for t in tolerance if math.isfinite(t)]
        if tolerance:
            ax.axhline(
                max(tolerance), color="k", ls=":", lw=1.2, label=f"tolerance {max(tolerance):.3g}"
            )
        _mark_special(ax, time, deviation, rows)
        failed = rows.loc[~ok, "rung"].tolist()
        if failed:
            ax.text(
                0.02,
                0.02,
                "no result: " + ", ".join(failed),
                transform=ax.transAxes,
                va="bottom",
                fontsize=7,
                color="tab:red",
            )
        _plain_log_axis(ax, ticks=_round_ticks(time[ok]))
        if ok.any():
            ax.set_xlim(np.nanmin(time[ok]) / 1.5, np.nanmax(time[ok]) * 2.0)
        ax.set_ylim(bottom=0)
        ax.set(
            xlabel="runtime per run [s], at equal load",
            ylabel=f"|{m} - most faithful|",
            title=m,
        )
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")
    fig.suptitle(title or "runtime against deviation")
    return _save(fig, path)


def plot_measure_vs_knob(
    rows: pd.DataFrame, measures: list[str], path: str | Path, *, title: str = "", knob: str = ""
) -> Path:
    """Each measure's mean and seed spread against the knob's value."""
    plt = _pyplot()
    measures = [m for m in measures if f"{m}_mean" in rows]
    fig, axes = _grid(plt, max(1, len(measures)))
    values = np.array([_finite(v) for v in rows["value"]])
    numeric = bool(np.isfinite(values).all())
    x = values if numeric else np.arange(len(rows), dtype=float)
    times = [_finite(v) for v in rows["runtime_s"]]
    for ax, m in zip(axes, measures, strict=False):
        mean = np.array([_finite(v) for v in rows[f"{m}_mean"]])
        spread = _zero_if_nan(rows[f"{m}_std"])
        ok = np.isfinite(mean)
        ax.errorbar(
            x[ok],
            mean[ok],
            yerr=spread[ok],
            fmt="o-",
            color=POINT_COLOR,
            ecolor="0.4",
            capsize=4,
            label="mean +- seed std",
        )
        reference = rows["reference"].fillna(False).astype(bool).to_numpy()
        if reference.any() and ok[reference].all():
            level = mean[reference][0]
            tol = _finite(rows.loc[reference, f"{m}_tolerance"].iloc[0])
            ax.axhline(level, color="goldenrod", lw=1)
            if math.isfinite(tol) and tol > 0:
                ax.axhspan(
                    level - tol,
                    level + tol,
                    color="gold",
                    alpha=0.25,
                    label=f"most faithful +- {tol:.3g}",
                )
        for k in np.flatnonzero(ok):
            if math.isfinite(times[k]):
                ax.annotate(
                    f"{times[k]:.0f} s",
                    (x[k], mean[k]),
                    textcoords="offset points",
                    xytext=(6, -10),
                    fontsize=7,
                    color="0.35",
                )
        _mark_special(ax, x, mean, rows)
        for k in np.flatnonzero(~ok):
            ax.annotate(
                f"no result\n{rows['failures'].iloc[k]}".replace(", ", "\n"),
                (x[k], 0.04),
                xycoords=("data", "axes fraction"),
                ha="center",
                fontsize=7,
                color="tab:red",
            )
        if m == "max_overlap_ratio" and np.nanmax(mean) > 0.5 * OVERLAP_WARNING_RATIO:
            ax.axhline(OVERLAP_WARNING_RATIO, color="tab:red", ls=":", label="overlap_too_large")
        if numeric and (x > 0).all() and x.max() / x.min() >= 4:
            _plain_log_axis(ax, ticks=x)
        if not numeric:
            ax.set_xticks(x, rows["rung"].tolist(), rotation=20, fontsize=7)
        ax.set(xlabel=knob or "rung", ylabel=m, title=m)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(title or f"measures against {knob}")
    return _save(fig, path)


def plot_runtime_overview(entries: list[dict], path: str | Path, *, title: str = "") -> Path:
    """Every experiment's smoke run on one log time axis.

    ``entries``: dicts with ``label``, ``wall_time_s``, ``status`` and optionally
    ``particles`` and ``note`` (shown beside the bar).
    """
    plt = _pyplot()
    shown = sorted(entries, key=lambda e: np.nan_to_num(_finite(e.get("wall_time_s"))))
    fig, ax = plt.subplots(figsize=(9, 0.45 * len(shown) + 1.6))
    y = np.arange(len(shown))
    times = np.array([_finite(e.get("wall_time_s")) for e in shown])
    colors = [STATUS_COLORS.get(e.get("status"), "0.5") for e in shown]
    ax.barh(y, np.where(np.isfinite(times), times, 0.0), color=colors, height=0.6)
    for k, e in enumerate(shown):
        parts = [f"{times[k]:.1f} s" if math.isfinite(times[k]) else "no time"]
        if e.get("particles"):
            parts.append(f"{e['particles']} particles")
        if e.get("particle_steps"):
            parts.append(f"{e['particle_steps']:.2g} particle-steps")
        if e.get("status") != "complete":
            parts.append(str(e.get("status")))
        if e.get("note"):
            parts.append(str(e["note"]))
        ax.text(
            times[k] * 1.05 if math.isfinite(times[k]) else 0.1,
            k,
            "  ".join(parts),
            va="center",
            fontsize=8,
        )
    ax.set_yticks(y, [e["label"] for e in shown])
    finite = times[np.isfinite(times)]
    _plain_log_axis(ax, ticks=_round_ticks(finite))
    if len(finite):
        ax.set_xlim(finite.min() / 2, finite.max() * 4)
    ax.set_xlabel("wall time of one smoke run [s] (log)")
    ax.grid(True, axis="x", which="both", alpha=0.3)
    ax.set_title(title or "default smoke fidelity of every experiment")
    return _save(fig, path)
