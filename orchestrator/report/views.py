"""Pictures of a particle frame, to see what a deck did before trusting its measure."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from orchestrator.io.frame import ParticleFrame


def plot_side_view(
    frame: ParticleFrame,
    path: str | Path,
    *,
    title: str = "",
    slab: float | None = None,
) -> Path:
    """A side view (x-z) and a top view (x-y) of the particles, drawn to scale, as PNG.

    ``slab`` keeps only particles with ``|y - median y| <= slab / 2`` in the side view, so a
    cross-section of a heap shows its slope instead of a cloud.
    """
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt
    from matplotlib.collections import EllipseCollection

    x, y, z = frame.positions.T
    side = np.ones(len(frame), dtype=bool)
    if slab is not None:
        side = np.abs(y - np.median(y)) <= slab / 2
    fig, (ax_side, ax_top) = plt.subplots(1, 2, figsize=(11, 4.5))
    for ax, (u, v), mask, color in (
        (ax_side, (x, z), side, y),
        (ax_top, (x, y), np.ones(len(frame), dtype=bool), z),
    ):
        d = 2 * frame.radii[mask]
        circles = EllipseCollection(
            d,
            d,
            np.zeros_like(d),
            units="xy",
            offsets=np.column_stack([u[mask], v[mask]]),
            offset_transform=ax.transData,
            array=color[mask],
            cmap="viridis",
            linewidths=0,
        )
        ax.add_collection(circles)
        ax.set_aspect("equal")
        _fit_to_spheres(ax, u[mask], v[mask], frame.radii[mask])
    ax_side.set(xlabel="x [m]", ylabel="z [m]", title="side (colour: y)")
    ax_top.set(xlabel="x [m]", ylabel="y [m]", title="top (colour: z)")
    fig.suptitle(title or f"{len(frame)} particles")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def _fit_to_spheres(ax, u: np.ndarray, v: np.ndarray, radii: np.ndarray) -> None:
    """Axes around the spheres' edges, not their centres: a one-layer bed keeps its
    height and no outer particle is cut (autoscaling sees only the offsets)."""
    if not len(u):
        return
    pad = 0.5 * float(radii.max())
    ax.set_xlim(float((u - radii).min()) - pad, float((u + radii).max()) + pad)
    ax.set_ylim(float((v - radii).min()) - pad, float((v + radii).max()) + pad)
