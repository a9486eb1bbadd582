"""Per-candidate plants: the run-time plant inputs of the compiled kernel.

The kernel is compiled for a *structure* (the law's kind and discrete settings,
whether a rudder rate limit and a current exist, dt, hold, N), not for a plant:
the numbers of :class:`~toolbox.plant.parameters.PlantParameters`, the
controller's nominal model and rudder limit and a disturbance factor ride in the
carried vector of every candidate (:data:`CASE_PARAMS`). A :class:`PlantCase`
describes one candidate's plant; :func:`case_matrix` lays a batch of them out
for the kernel, :func:`stacked_plant` and :func:`stacked_law` for the numpy path
(fields as arrays of shape (B,)), so both evaluate the same operations.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, fields, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from toolbox.control.base import HeadingLaw, NominalModel
from toolbox.errors import ConfigError
from toolbox.plant.model import SwayYawModel
from toolbox.plant.parameters import COUPLINGS, PlantParameters

Array = NDArray[np.float64]
#: The plant's run-time inputs, in kernel order (the fields of ``PlantParameters``).
PLANT_PARAMS: tuple[str, ...] = tuple(f.name for f in fields(PlantParameters))
#: The controller's run-time inputs: nominal model (zero for PID) and rudder limit.
LAW_PARAMS: tuple[str, ...] = ("C1h", "C2h", "C3h", "law_delta_max")
#: Everything per candidate after the gains and ``EXTRA_PARAMS``.
CASE_PARAMS: tuple[str, ...] = (*PLANT_PARAMS, *LAW_PARAMS, "disturbance_scale")
#: Law fields that are run-time inputs (when the law has them).
LAW_FIELDS: tuple[str, ...] = ("nominal", "delta_max")
#: Value of an absent rate limit / current / cross-flow coupling in the kernel's inputs.
_ABSENT = {"rate_max": np.inf, "current_speed": 0.0} | {
    name: 0.0 for pair in COUPLINGS for name in pair
}


@dataclass(frozen=True)
class PlantCase:
    """One candidate's plant.

    Attributes
    ----------
    model : SwayYawModel
        The true plant.
    law : HeadingLaw, optional
        The controller as built for this plant (same kind and discrete settings
        as the closed loop's law; its nominal model and rudder limit are used).
        Default: the closed loop's law.
    disturbance_scale : float
        Factor on the scenario's disturbance ``d(t)`` (bias included), 1 = as sampled.
    """

    model: SwayYawModel
    law: HeadingLaw | None = None
    disturbance_scale: float = 1.0


@dataclass(frozen=True)
class PlantStructure:
    """What of the plant is compiled in: the rate limit's and the current's presence,
    and which optional cross-flow couplings (``Yvr``, ``Yrv``: their pairs) exist."""

    rate_limit: bool
    current: bool
    couplings: tuple[str, ...] = ()

    @classmethod
    def of(cls, *models: SwayYawModel | PlantParameters) -> PlantStructure:
        """The structure covering every model (a term exists when any model has it)."""
        params = [m.parameters if isinstance(m, SwayYawModel) else m for m in models]
        return cls(
            rate_limit=any(p.rate_max is not None for p in params),
            current=any(p.current_speed is not None for p in params),
            couplings=tuple(
                y for y, _ in COUPLINGS if any(getattr(p, y) is not None for p in params)
            ),
        )


def law_structure(law: HeadingLaw) -> HeadingLaw:
    """The law with its run-time fields (:data:`LAW_FIELDS`) blanked: what is compiled in."""
    blank = {name: None for name in LAW_FIELDS if hasattr(law, name)}
    return replace(law, **blank)  # type: ignore[type-var]


def symbolic_plant(structure: PlantStructure, p: Sequence[Any]) -> PlantParameters:
    """Plant parameters whose fields are the symbols ``p`` (in :data:`PLANT_PARAMS` order)."""
    values = dict(zip(PLANT_PARAMS, p, strict=True))
    if not structure.rate_limit:
        values["rate_max"] = None
    if not structure.current:
        values["current_speed"] = None
    for y, n in COUPLINGS:
        if y not in structure.couplings:
            values[y] = values[n] = None
    return PlantParameters(**values)


def with_law_values(law: HeadingLaw, c: Sequence[Any]) -> HeadingLaw:
    """The law with ``c = (C1h, C2h, C3h, delta_max)`` (symbols or arrays) in its fields."""
    values: dict[str, Any] = {"delta_max": c[3]}
    if hasattr(law, "nominal"):
        values["nominal"] = NominalModel(c[0], c[1], c[2])
    return replace(law, **values)  # type: ignore[type-var]


def law_row(law: HeadingLaw) -> list[float]:
    """:data:`LAW_PARAMS` of one law (nominal model zero for a law without one)."""
    nominal = getattr(law, "nominal", None)
    model = (0.0, 0.0, 0.0) if nominal is None else (nominal.C1h, nominal.C2h, nominal.C3h)
    return [*model, law.delta_max]


def plant_row(model: SwayYawModel) -> list[float]:
    """:data:`PLANT_PARAMS` of one plant; an absent rate limit or current as inf or 0."""
    p = model.parameters
    return [_ABSENT[n] if getattr(p, n) is None else getattr(p, n) for n in PLANT_PARAMS]


def resolve_cases(
    law: HeadingLaw, model: SwayYawModel, plants: Sequence[PlantCase] | None, batch: int
) -> list[PlantCase]:
    """One :class:`PlantCase` per candidate; ``None`` is the closed loop's plant for all.

    Raises
    ------
    ConfigError
        When the number of plants is not ``batch`` or a case's law differs from
        ``law`` in more than its run-time fields.
    """
    if plants is None:
        return [PlantCase(model, law)] * batch
    cases = [case if case.law is not None else replace(case, law=law) for case in plants]
    if len(cases) != batch:
        raise ConfigError(f"{len(cases)} plants for {batch} candidates: need one per candidate")
    template = law_structure(law)
    for case in cases:
        if law_structure(case.law) != template:  # type: ignore[arg-type]
            raise ConfigError(f"plant case law {case.law!r} differs in structure from {law!r}")
    return cases


def case_matrix(cases: Sequence[PlantCase]) -> Array:
    """The kernel inputs :data:`CASE_PARAMS` of every case, shape (B, len(CASE_PARAMS))."""
    rows = [
        [*plant_row(c.model), *law_row(c.law), float(c.disturbance_scale)]  # type: ignore[arg-type]
        for c in cases
    ]
    return np.array(rows, dtype=float).reshape(len(rows), len(CASE_PARAMS))


def stacked_plant(cases: Sequence[PlantCase]) -> PlantParameters:
    """The plants of ``cases`` as one :class:`PlantParameters` of (B,) arrays."""
    structure = PlantStructure.of(*(c.model for c in cases))
    columns = case_matrix(cases).T
    return symbolic_plant(structure, list(columns[: len(PLANT_PARAMS)]))


def stacked_law(cases: Sequence[PlantCase]) -> HeadingLaw:
    """The laws of ``cases`` as one law whose nominal model and rudder limit are (B,) arrays."""
    columns = case_matrix(cases).T
    first = len(PLANT_PARAMS)
    return with_law_values(cases[0].law, list(columns[first : first + len(LAW_PARAMS)]))  # type: ignore[arg-type]


def disturbance_scales(cases: Sequence[PlantCase]) -> Array:
    """The disturbance factors of ``cases``, shape (B,)."""
    return np.array([float(c.disturbance_scale) for c in cases])
