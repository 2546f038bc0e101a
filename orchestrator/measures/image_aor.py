"""Angle of repose from a side-view image of a heap (chapter §1.6.1: automated, the same
algorithm on lab photos and on simulations).

The heap is segmented from the background (Otsu threshold on the blurred grey image, the
polarity chosen so that the heap is the large blob standing on the bottom of the
picture, then the largest connected component after a morphological opening), its
silhouette is the top edge of that blob, and a line is fitted to each flank on its
straight part: between ``toe_fraction`` and ``1 - crest_fraction`` of the heap height,
the same fractions as the particle-based measure (``measures.aor``). Pixels are square,
so angles need no scale; ``px_per_m`` only turns heights and widths into metres.

``render_side_view`` draws a simulated heap the same way a camera sees it (particles as
discs, orthographic, from the side), so lab and simulation go through one function.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from orchestrator.errors import MeasureError
from orchestrator.io.frame import ParticleFrame


@dataclass(frozen=True)
class ImageAngle:
    aor_deg: float
    left_deg: float
    right_deg: float
    left_r2: float
    right_r2: float
    height_px: float
    base_px: float
    height_m: float | None = None
    base_width_m: float | None = None

    def as_measures(self) -> dict[str, float | None]:
        return {
            "aor_deg": self.aor_deg,
            "aor_left_deg": self.left_deg,
            "aor_right_deg": self.right_deg,
            "fit_r2": min(self.left_r2, self.right_r2),
            "heap_height_m": self.height_m,
            "heap_base_m": self.base_width_m,
        }


def render_side_view(
    frame: ParticleFrame,
    px_per_m: float,
    *,
    margin_m: float = 0.01,
    background: int = 235,
    particle: int = 40,
) -> np.ndarray:
    """A grey image (uint8) of the particles seen from the side (x right, z up)."""
    import cv2

    x, z, r = frame.positions[:, 0], frame.positions[:, 2], frame.radii
    x0, x1 = float((x - r).min() - margin_m), float((x + r).max() + margin_m)
    z0, z1 = float((z - r).min()), float((z + r).max() + margin_m)
    width = math.ceil((x1 - x0) * px_per_m)
    height = math.ceil((z1 - z0) * px_per_m) + 1
    image = np.full((height, width), background, dtype=np.uint8)
    order = np.argsort(frame.positions[:, 1])
    for k in order:
        center = (round((x[k] - x0) * px_per_m), round((z1 - z[k]) * px_per_m))
        cv2.circle(image, center, max(1, round(r[k] * px_per_m)), particle, -1, cv2.LINE_AA)
    return image


def load_image(path) -> np.ndarray:
    import cv2

    image = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
    if image is None:
        raise MeasureError(f"cannot read image {path} (missing, or not an image OpenCV reads)")
    return image


def image_angle_of_repose(
    image: np.ndarray,
    *,
    px_per_m: float | None = None,
    roi: tuple[int, int, int, int] | None = None,
    crest_fraction: float = 0.2,
    toe_fraction: float = 0.2,
    blur_px: int = 5,
) -> ImageAngle:
    """Both flank angles of the heap in ``image`` (grey or BGR), their mean and fit quality.

    ``roi`` is ``(x, y, width, height)`` in pixels; the heap's base must be inside it.
    """
    import cv2

    if image.ndim == 3:
        image = cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
    if roi is not None:
        x, y, w, h = roi
        if w <= 0 or h <= 0 or x < 0 or y < 0 or x + w > image.shape[1] or y + h > image.shape[0]:
            raise MeasureError(
                f"roi {roi} is not inside the {image.shape[1]}x{image.shape[0]} image"
            )
        image = image[y : y + h, x : x + w]
    mask = _heap_mask(image, blur_px)
    top = _silhouette(mask)
    columns = np.flatnonzero(top >= 0)
    base_row = int(np.max(np.nonzero(mask)[0]))
    heights = (base_row - top[columns]).astype(float)
    heights -= heights.min()  # the floor: a table in view, or the lowest toe
    peak_height = float(heights.max())
    if peak_height < 10:
        raise MeasureError(f"the heap is only {peak_height:.0f} px high; too small to measure")
    plateau = np.flatnonzero(heights >= heights.max() - 1.0)
    left_end, right_start = plateau.min(), plateau.max()
    lower, upper = toe_fraction * peak_height, (1.0 - crest_fraction) * peak_height
    fits = []
    for side in (np.arange(0, left_end + 1), np.arange(right_start, len(columns))):
        keep = side[(heights[side] >= lower) & (heights[side] <= upper)]
        if len(keep) < 3:
            raise MeasureError("a flank of the heap has fewer than 3 pixel columns to fit")
        fits.append(_line(columns[keep].astype(float), heights[keep]))
    (left_slope, left_at0, left_r2), (right_slope, right_at0, right_r2) = fits
    left = math.degrees(math.atan(abs(left_slope)))
    right = math.degrees(math.atan(abs(right_slope)))
    base_px = float(right_at0 - left_at0)  # between the toes of the two fitted flanks
    return ImageAngle(
        aor_deg=(left + right) / 2.0,
        left_deg=left,
        right_deg=right,
        left_r2=left_r2,
        right_r2=right_r2,
        height_px=peak_height,
        base_px=base_px,
        height_m=peak_height / px_per_m if px_per_m else None,
        base_width_m=base_px / px_per_m if px_per_m else None,
    )


def _heap_mask(image: np.ndarray, blur_px: int) -> np.ndarray:
    """The heap as a boolean mask: Otsu foreground, the polarity whose largest blob stands
    on the bottom of the picture, cleaned by an opening."""
    import cv2

    k = max(1, blur_px) | 1
    smooth = cv2.GaussianBlur(image, (k, k), 0)
    _, binary = cv2.threshold(smooth, 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k))
    best, best_area = None, 0
    for candidate in (binary, 255 - binary):
        opened = cv2.morphologyEx(candidate, cv2.MORPH_OPEN, kernel)
        count, labels, stats, _ = cv2.connectedComponentsWithStats(opened, connectivity=8)
        for label in range(1, count):
            _x, y, w, h, area = stats[label]
            on_floor = y + h >= image.shape[0] - max(3, image.shape[0] // 50)
            spans_all = w >= image.shape[1] - 2 and y <= 1  # the background itself
            if on_floor and not spans_all and area > best_area:
                best, best_area = labels == label, area
    if best is None:
        raise MeasureError(
            "no heap found: no blob stands on the bottom of the image (crop it with roi so "
            "that the heap's base is the bottom edge)"
        )
    return best


def _silhouette(mask: np.ndarray) -> np.ndarray:
    """Row of the topmost heap pixel in every column; -1 where the column is empty."""
    any_pixel = mask.any(axis=0)
    top = np.argmax(mask, axis=0)
    return np.where(any_pixel, top, -1)


def _line(x: np.ndarray, y: np.ndarray) -> tuple[float, float, float]:
    """Slope, the x where the line meets the base, and R² of a straight-line fit."""
    slope, intercept = np.polyfit(x, y, 1)
    residual = y - (slope * x + intercept)
    total = ((y - y.mean()) ** 2).sum()
    r2 = float(1.0 - (residual**2).sum() / total) if total > 0 else 0.0
    return float(slope), float(-intercept / slope) if slope else float("nan"), r2
