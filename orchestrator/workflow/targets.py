"""A lab target: a value with its measurement error, given directly, from replicates
(mean and Student-t half-width) or from side-view photos measured by the same image
algorithm the simulations use."""

from __future__ import annotations

import math
from typing import Any

from pydantic import Field, model_serializer, model_validator

from orchestrator.errors import ConfigError, MeasureError
from orchestrator.inputs.base import Strict
from orchestrator.measures.image_aor import image_angle_of_repose, load_image
from orchestrator.workflow.replicates import DEFAULT_CONFIDENCE, Band, band, read_replicates_csv


class Target(Strict):
    """A lab value with its measurement error.

    Three ways to give it: ``value`` and ``error``; an angle measured from a side-view
    photo (``photo``, with ``px_per_m`` and ``roi``) by the same image algorithm demcal
    applies to rendered simulations (``measures.image_aor``); or the lab's replicates
    (``replicates: [...]``, ``replicates_csv: file.csv`` or ``photos: [...]``), whose mean
    is the value and whose Student-t half-width at ``confidence`` is the error, or
    ``error_floor`` (the instrument's error) when that is larger
    (``workflow.replicates``).
    """

    value: float
    error: float = Field(gt=0, description="measurement error, the half-width of the band")
    px_per_m: float | None = Field(None, gt=0)
    roi: tuple[int, int, int, int] | None = None
    #: the photo(s) or CSV file ``value`` was measured from (set by ``photo``, ``photos``
    #: or ``replicates_csv``)
    measured_from: str | None = None
    #: the lab's replicates; when given, ``value`` and ``error`` are derived from them
    replicates: tuple[float, ...] | None = Field(None, min_length=2)
    confidence: float | None = Field(None, gt=0, lt=1)
    error_floor: float | None = Field(None, gt=0)

    @model_validator(mode="before")
    @classmethod
    def _value_from_photo(cls, data: Any) -> Any:
        if not isinstance(data, dict) or data.get("photo") is None:
            return data
        if data.get("value") is not None:
            raise ValueError(
                f"give value or photo, not both (got value={data['value']}, "
                f"photo={data['photo']!r})"
            )
        rest = {k: v for k, v in data.items() if k != "photo"}
        return {**rest, "value": _photo_angle(data["photo"], data), "measured_from": data["photo"]}

    @model_validator(mode="before")
    @classmethod
    def _from_replicates(cls, data: Any) -> Any:
        """``replicates``, ``replicates_csv`` or ``photos`` give value and error."""
        if not isinstance(data, dict):
            return data
        sources = [k for k in ("replicates", "replicates_csv", "photos") if data.get(k) is not None]
        if not sources:
            for key in ("confidence", "error_floor"):
                if data.get(key) is not None:
                    raise ConfigError(
                        f"{key}: applies to a target from replicates (replicates, "
                        f"replicates_csv or photos), and this target gives none",
                        field=key,
                    )
            return data
        if data.get("photo") is not None:
            raise ConfigError(
                f"photo: a target from {sources[0]} takes no photo (several photos are "
                "photos: [a.png, b.png])",
                field="photo",
            )
        if len(sources) > 1:
            raise ConfigError(
                f"{sources[1]}: give one of replicates, replicates_csv and photos, got "
                f"{' and '.join(sources)}",
                field=sources[1],
            )
        source = sources[0]
        data = dict(data)
        given = data.pop(source)
        if source == "replicates_csv":
            replicates = read_replicates_csv(given)
            data["measured_from"] = str(given)
        elif source == "photos":
            photos = [given] if isinstance(given, str) else list(given)
            replicates = [_photo_angle(p, data) for p in photos]
            data["measured_from"] = ", ".join(map(str, photos))
        else:
            if not isinstance(given, list | tuple) or not all(
                isinstance(x, int | float) and not isinstance(x, bool) for x in given
            ):
                raise ConfigError(
                    f"replicates: a list of numbers, got {given!r}", field="replicates"
                )
            replicates = list(given)
        confidence = data.get("confidence")
        if confidence is None:
            confidence = DEFAULT_CONFIDENCE
        try:
            result = band(replicates, confidence, data.get("error_floor"))
        except ValueError as exc:
            raise ConfigError(f"{source}: {exc}", field=source) from None
        derived = {"value": result.mean, "error": result.error}
        for key, number in derived.items():
            # A dumped target (workflow.json, a stage's sub-workflow) carries the derived
            # value and error beside its replicates; any other value is the user's, refused.
            mine = data.get(key)
            if mine is not None and not (
                isinstance(mine, int | float)
                and math.isclose(mine, number, rel_tol=1e-9, abs_tol=1e-12)
            ):
                raise ConfigError(
                    f"{key}: a target from {source} derives its {key} "
                    f"({'the mean' if key == 'value' else 'the Student-t half-width'} "
                    f"= {number:.6g}), got {key}={mine!r}; drop {key}"
                    + (" or set error_floor for the instrument's error" if key == "error" else ""),
                    field=key,
                )
        return {
            **data,
            **derived,
            "replicates": replicates,
            "confidence": confidence,
        }

    @model_serializer(mode="wrap")
    def _omit_unused_replicates(self, handler):
        """A target without replicates dumps as before (stage stamps hash the dump)."""
        data = handler(self)
        if isinstance(data, dict) and self.replicates is None:
            for key in ("replicates", "confidence", "error_floor"):
                data.pop(key, None)
        return data

    @property
    def band(self) -> Band | None:
        """The replicates' statistics (n, mean, s, half-width), if the target has any."""
        if self.replicates is None:
            return None
        return band(self.replicates, self.confidence or DEFAULT_CONFIDENCE, self.error_floor)


def _photo_angle(photo: str, data: dict) -> float:
    try:
        measured = image_angle_of_repose(
            load_image(photo),
            px_per_m=data.get("px_per_m"),
            roi=tuple(data["roi"]) if data.get("roi") else None,
        )
    except MeasureError as exc:
        raise ValueError(f"photo {photo!r}: {exc}") from None
    return measured.aor_deg
