"""Contour overlays of a calibration, in the manner of the chapter's Figure 1.5.

One panel per measure (its surface, the target isoline and its shaded band, the grid
points, failed ones crossed), an overlay of all bands with the region (where every
measure is in its band with probability >= the region level) and the chosen point, and
the cumulative error. A measure's band is shaded where it holds with that probability.
With more than two free parameters every pair gets its own figure, sliced through the
chosen point.
"""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np

from orchestrator.calibrate.analysis import evaluate_bands
from orchestrator.calibrate.base import FLOW_MEASURE, Calibrator, Result
from orchestrator.calibrate.gsmc_mf import MultiFidelityGSMC
from orchestrator.inputs.parameters import PARAMETERS

RESOLUTION = 121
BAND_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown")


def axis_label(name: str) -> str:
    info = PARAMETERS.get(name)
    unit = info.unit if info else ""
    return f"{name} [{'-' if unit in ('', '1') else unit}]"


def plot_calibration(
    calibrator: Calibrator, result: Result, out_dir: str | Path, units: dict | None = None
) -> list[Path]:
    """Write ``calibration[_a_b].png/.svg`` for every pair of free parameters."""
    import matplotlib

    matplotlib.use("Agg")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    space = calibrator.space
    names = space.names
    pairs = list(itertools.combinations(range(space.dim), 2)) or [(0, None)]
    surfaces = calibrator.surfaces()
    best_unit = space.to_unit([result.analysis.best])[0]
    written = []
    for i, j in pairs:
        stem = "calibration" if len(pairs) == 1 else f"calibration_{names[i]}_{names[j]}"
        fig = _figure(calibrator, result, surfaces, best_unit, i, j, units or {})
        written += save_figure(fig, out_dir, stem)
    return written


def save_figure(fig, out_dir: Path, stem: str) -> list[Path]:
    """``stem``.png and ``stem``.svg in ``out_dir``; the figure is closed."""
    from matplotlib import pyplot as plt

    paths = [out_dir / f"{stem}{suffix}" for suffix in (".png", ".svg")]
    for path in paths:
        fig.savefig(path, dpi=110)
    plt.close(fig)
    return paths


def _slice(space, best_unit, i, j):
    u = np.linspace(0.0, 1.0, RESOLUTION)
    if j is None:
        points = np.tile(best_unit, (RESOLUTION, 1))
        points[:, i] = u
        return points, (u,)
    gu, gv = np.meshgrid(u, u, indexing="xy")
    points = np.tile(best_unit, (gu.size, 1))
    points[:, i] = gu.ravel()
    points[:, j] = gv.ravel()
    return points, (gu, gv)


def _figure(cal: Calibrator, result: Result, surfaces, best_unit, i, j, units):
    from matplotlib import pyplot as plt

    space = cal.space
    points, grid = _slice(space, best_unit, i, j)
    region = result.analysis.region
    bands = evaluate_bands(points, region.inband, region.level)
    measures = list(cal.targets)
    panels = len(measures) + (2 if j is not None else 1)
    cols = 2 if panels == 4 else min(panels, 3)
    rows = -(-panels // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(5.2 * cols, 4.4 * rows), squeeze=False)
    flat = axes.ravel()
    for ax in flat[panels:]:
        ax.set_visible(False)
    if j is None:
        _one_parameter(fig, flat, cal, result, grid[0], bands, measures, units)
        return fig
    gu, gv = grid
    shape = gu.shape
    x = space.low[i] + gu * space.span[i]
    y = space.low[j] + gv * space.span[j]
    best = result.analysis.best
    observed = _observed(cal, i, j)

    for ax, name in zip(flat, measures, strict=False):
        target = cal.targets[name]
        z = bands.values[name].reshape(shape)
        filled = ax.contourf(x, y, z, levels=14, cmap="viridis")
        fig.colorbar(filled, ax=ax, label=f"{name} [{units.get(name, '')}]".replace(" []", ""))
        ax.contourf(
            x,
            y,
            bands.inside[name].reshape(shape).astype(float),
            levels=[0.5, 1.5],
            colors="white",
            alpha=0.45,
        )
        ax.contour(x, y, z, levels=[target.value], colors="black", linewidths=1.6)
        ax.contour(
            x,
            y,
            z,
            levels=sorted({target.value - target.error, target.value + target.error}),
            colors="black",
            linewidths=0.8,
            linestyles="--",
        )
        ax.set_title(f"{name}: target {target.value:g} ± {target.error:g}")
        _decorate(ax, space, i, j, observed, best)

    ax = flat[len(measures)]
    for k, name in enumerate(measures):
        ax.contourf(
            x,
            y,
            bands.inside[name].reshape(shape).astype(float),
            levels=[0.5, 1.5],
            colors=BAND_COLORS[k % len(BAND_COLORS)],
            alpha=0.35,
        )
        ax.plot([], [], color=BAND_COLORS[k % len(BAND_COLORS)], lw=8, alpha=0.5, label=name)
    feasible = bands.feasible.reshape(shape)
    if feasible.any():
        ax.contourf(x, y, feasible.astype(float), levels=[0.5, 1.5], colors="black", alpha=0.6)
        ax.plot([], [], color="black", lw=8, alpha=0.6, label=f"P(all bands) >= {bands.level:g}")
    if bands.blocked.any():
        ax.contourf(
            x,
            y,
            bands.blocked.reshape(shape).astype(float),
            levels=[0.5, 1.5],
            colors="none",
            hatches=["xx"],
        )
        ax.plot([], [], color="grey", lw=0, marker="s", label="did not flow")
    ax.set_title(f"overlay: {result.verdict}, P(answer in bands) = {result.probability:.2f}")
    _decorate(ax, space, i, j, observed, best)
    ax.legend(loc="upper right", fontsize=8, framealpha=0.8)

    ax = flat[len(measures) + 1]
    cumulative = np.log10(bands.cumulative.reshape(shape) + 1e-3)
    filled = ax.contourf(x, y, cumulative, levels=14, cmap="magma_r")
    fig.colorbar(filled, ax=ax, label="log10 cumulative error")
    ax.set_title("cumulative error Σ((y−t)/e)²")
    _decorate(ax, space, i, j, observed, best)

    sliced = "" if space.dim == 2 else " (other parameters at the chosen point)"
    fig.suptitle(
        f"{result.method} calibration: {result.verdict}, {result.runs} runs "
        f"({result.failed} failed){sliced}"
    )
    fig.tight_layout()
    return fig


def _observed(cal: Calibrator, i, j):
    names = cal.space.names
    ok, failed, stopped = [], [], []
    for obs in cal.observations:
        xy = (obs.params[names[i]], obs.params[names[j]])
        if not obs.ok:
            failed.append(xy)
        elif obs.measures.get(FLOW_MEASURE, True) is False:
            stopped.append(xy)
        else:
            ok.append(xy)
    ordered = cal.method == "gsmc"
    order = [(o.params[names[i]], o.params[names[j]]) for o in cal.observations] if ordered else []
    return ok, failed, stopped, order


def _decorate(ax, space, i, j, observed, best):
    ok, failed, stopped, order = observed
    if ok:
        ax.plot(*np.array(ok).T, "k.", ms=4, label="_runs")
    for k, (u, v) in enumerate(order, start=1):
        ax.annotate(str(k), (u, v), xytext=(3, 3), textcoords="offset points", fontsize=6)
    if stopped:
        ax.plot(*np.array(stopped).T, "^", color="grey", ms=5, label="_no flow")
    if failed:
        ax.plot(*np.array(failed).T, "rx", ms=7, mew=2, label="_failed")
    ax.plot(best[space.names[i]], best[space.names[j]], "*", color="red", ms=15, mec="white")
    ax.set_xlabel(axis_label(space.names[i]))
    ax.set_ylabel(axis_label(space.names[j]))
    ax.set_xlim(space.low[i], space.high[i])
    ax.set_ylim(space.low[j], space.high[j])


def _one_parameter(fig, axes, cal, result, u, bands, measures, units):
    """One free parameter: each measure against it with its band; the cumulative error."""
    space = cal.space
    name = space.names[0]
    x = space.low[0] + u * space.span[0]
    best = result.analysis.best[name]
    surfaces = cal.surfaces()
    for ax, measure in zip(axes, measures, strict=False):
        target = cal.targets[measure]
        mean, std = surfaces[measure].predict(u[:, None])
        ax.fill_between(
            x, mean - 2 * std, mean + 2 * std, color="tab:blue", alpha=0.2, label="surface ± 2σ"
        )
        ax.plot(x, mean, color="tab:blue", label="surface")
        ax.axhspan(
            target.value - target.error,
            target.value + target.error,
            color="grey",
            alpha=0.3,
            label="target band",
        )
        ax.axhline(target.value, color="black", lw=1)
        for obs in cal.observations:
            if obs.ok:
                ax.plot(obs.params[name], obs.measures[measure], "k.", ms=7)
            else:
                ax.axvline(obs.params[name], color="red", ls=":", lw=1)
        ax.set_title(f"{measure}: target {target.value:g} ± {target.error:g}")
        ax.set_ylabel(f"{measure} [{units.get(measure, '')}]".replace(" []", ""))
        ax.legend(fontsize=8)
    ax = axes[len(measures)]
    ax.semilogy(x, bands.cumulative + 1e-3, color="tab:purple")
    ax.set_title(f"cumulative error Σ((y−t)/e)²: {result.verdict}")
    for ax in axes[: len(measures) + 1]:
        if bands.feasible.any():
            ax.fill_between(
                x,
                0,
                1,
                where=bands.feasible,
                color="black",
                alpha=0.15,
                transform=ax.get_xaxis_transform(),
                label="inside every band",
            )
        ax.axvline(best, color="red", lw=1.5)
        ax.set_xlabel(axis_label(name))
        ax.set_xlim(space.low[0], space.high[0])
    fig.suptitle(
        f"{result.method} calibration: {result.verdict}, {result.runs} runs "
        f"({result.failed} failed)"
    )
    fig.tight_layout()


def plot_convergence(calibrator: Calibrator, out_dir: str | Path) -> list[Path]:
    """Best cumulative error so far against the runs, and, for a calibrator that asks in
    rounds (GSMC), the in-band probability after each round; a one-shot design (factorial)
    has no rounds, so it gets no panel for them rather than an empty one."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    out_dir = Path(out_dir)
    errors, best, running = [], [], np.inf
    for obs in calibrator.observations:
        if obs.ok:
            value = sum(
                calibrator.weights.get(n, 1.0) * ((float(obs.measures[n]) - t.value) / t.error) ** 2
                for n, t in calibrator.targets.items()
            )
            running = min(running, value)
        errors.append(np.nan if not obs.ok else value)
        best.append(running)
    runs = np.arange(1, len(best) + 1)
    history = getattr(calibrator, "history", [])
    if history:
        fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4))
    else:
        fig, left = plt.subplots(1, 1, figsize=(6, 4))
    left.semilogy(runs, np.array(errors) + 1e-3, "o", color="grey", ms=4, label="each run")
    left.semilogy(runs, np.array(best) + 1e-3, "-", color="tab:red", lw=2, label="best so far")
    left.axhline(
        len(calibrator.targets),
        color="black",
        ls="--",
        lw=1,
        label="every measure at its band edge",
    )
    failed = [k + 1 for k, o in enumerate(calibrator.observations) if not o.ok]
    for k in failed:
        left.axvline(k, color="red", ls=":", lw=1)
    left.set(
        xlabel="runs",
        ylabel="cumulative error Σ((y−t)/e)²",
        title="convergence (dotted: failed runs)",
    )
    left.legend(fontsize=8)
    if history:
        steps = [h["runs"] for h in history]
        right.plot(steps, [h["p_in_band"] for h in history], "o-", color="tab:green")
        right.set_ylim(-0.02, 1.02)
        right.set_ylabel("P(every measure in band) at the best point", color="tab:green")
        twin = right.twinx()
        twin.semilogy(
            steps,
            [max(h["expected_improvement"], 1e-6) for h in history],
            "s--",
            color="tab:blue",
        )
        twin.set_ylabel("expected improvement of the next batch", color="tab:blue")
        right.set(xlabel="runs", title="surrogate after each round")
    fig.tight_layout()
    return save_figure(fig, out_dir, "convergence")


def plot_fidelity_levels(
    calibrator: MultiFidelityGSMC, result: Result, out_dir: str | Path, units: dict | None = None
) -> list[Path]:
    """A multi-fidelity calibration, ``fidelity_levels.png/.svg``: per measure the
    cheapest rung's and the faithful rung's noise-free mean side by side, and faithful less
    cheap (how wrong the cheap deck is, and where), on the slice through the answer of
    the first two free parameters, every run marked at its rung; and the answer's
    cumulative error and in-band probability against the cost spent."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    units = units or {}
    space = calibrator.space
    surfaces = calibrator.surfaces()
    best = result.analysis.best
    best_unit = space.to_unit([best])[0]
    i, j = (0, 1) if space.dim > 1 else (0, None)
    points, grid = _slice(space, best_unit, i, j)
    measures = list(calibrator.targets)
    cheap, faithful = calibrator.levels[0], calibrator.levels[-1]
    fig, axes = plt.subplots(
        len(measures) + 1, 3, figsize=(15, 4.0 * (len(measures) + 1)), squeeze=False
    )
    top = len(calibrator.levels) - 1
    runs: dict[str, list[dict]] = {"cheap": [], "faithful": []}
    for obs, level in zip(calibrator.observations, calibrator.observation_levels, strict=True):
        if level in (0, top):
            runs["cheap" if level == 0 else "faithful"].append(obs.params)
    for row, name in zip(axes, measures, strict=False):
        surface = surfaces[name]
        low = surface.predict_mean_level(points, 0)[0]
        high = surface.predict_mean_level(points, -1)[0]
        unit = units.get(name, "")
        titles = (
            f"{name}: {cheap} (cheapest rung)",
            f"{name}: {faithful} (the answer's rung)",
            f"{faithful} - {cheap}; rho = {surface.rho[-1]:.2f}",
        )
        for ax, values, title in zip(row, (low, high, high - low), titles, strict=True):
            _level_panel(fig, ax, space, grid, i, j, values, f"{title} [{unit}]".replace(" []", ""))
            if j is not None:
                _mark_runs(ax, space.names[i], space.names[j], runs, best, ax is axes[0][0])
    _cost_panel(axes[-1], calibrator, result)
    fig.tight_layout()
    return save_figure(fig, out_dir, "fidelity_levels")


def _mark_runs(ax, x_name, y_name, runs, best, legend):
    """The cheapest rung's runs as dots, the faithful rung's as red squares, the answer."""
    styles = {
        "cheap": {"marker": ".", "color": "black", "ms": 4},
        "faithful": {"marker": "s", "mec": "red", "mfc": "none", "ms": 6, "mew": 1.5},
    }
    for kind, params in runs.items():
        if params:
            xs = [p[x_name] for p in params]
            ys = [p[y_name] for p in params]
            ax.plot(xs, ys, ls="none", label=f"{kind} runs", **styles[kind])
    ax.plot(best[x_name], best[y_name], "*", color="red", ms=14, mec="white", label="answer")
    if legend:
        ax.legend(fontsize=7, loc="upper right")


def _level_panel(fig, ax, space, grid, i, j, values, title):
    if j is None:
        x = space.low[i] + grid[0] * space.span[i]
        ax.plot(x, values, color="tab:blue")
        ax.set_xlabel(axis_label(space.names[i]))
    else:
        gu, gv = grid
        x = space.low[i] + gu * space.span[i]
        y = space.low[j] + gv * space.span[j]
        filled = ax.contourf(x, y, values.reshape(gu.shape), levels=14, cmap="viridis")
        fig.colorbar(filled, ax=ax)
        ax.set_xlabel(axis_label(space.names[i]))
        ax.set_ylabel(axis_label(space.names[j]))
    ax.set_title(title, fontsize=9)


def _cost_panel(row, calibrator: MultiFidelityGSMC, result: Result):
    """The answer's cumulative error and in-band probability after each round against
    the cost spent (faithful-run equivalents); runs and cost per rung."""
    left, middle, right = row
    history = [h for h in calibrator.history if "cost" in h]
    cost = [h["cost"] for h in history]
    left.semilogy(cost, [max(h["best_cumulative_error"], 1e-3) for h in history], "o-")
    left.axhline(len(calibrator.targets), color="black", ls="--", lw=1)
    left.set(
        xlabel="cost spent (runs of the faithful rung)",
        ylabel="cumulative error at the answer",
        title="the answer's error against the cost",
    )
    middle.plot(cost, [h["p_in_band"] for h in history], "o-", color="tab:green")
    middle.axhline(calibrator.confidence, color="black", ls="--", lw=1)
    middle.set(
        xlabel="cost spent (runs of the faithful rung)",
        ylabel="P(every measure in band) at the answer",
        ylim=(-0.02, 1.02),
        title="in-band probability against the cost",
    )
    extra = result.extra
    names = list(extra["runs_per_level"])
    x = np.arange(len(names))
    right.bar(x - 0.2, [extra["runs_per_level"][n] for n in names], 0.4, label="runs")
    right.bar(x + 0.2, [extra["cost_per_level"][n] for n in names], 0.4, label="cost")
    right.set_xticks(x, names)
    right.set_title("runs and cost per rung (cost in faithful runs)")
    right.legend()


def calibration_figures(
    calibrator: Calibrator, result: Result, out_dir: Path, units: dict[str, str]
) -> list[Path]:
    """Every figure of a calibration: the surfaces with their bands, and its convergence;
    a multi-fidelity one adds its rungs side by side (``plot_fidelity_levels``)."""
    files = plot_calibration(calibrator, result, out_dir, units=units) + plot_convergence(
        calibrator, out_dir
    )
    if isinstance(calibrator, MultiFidelityGSMC):
        files += plot_fidelity_levels(calibrator, result, out_dir, units)
    return files
