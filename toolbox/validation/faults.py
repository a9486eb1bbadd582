"""The samples on which the controller held its command during a validation run.

The step API holds a sample whose measurement is bad (NaN, infinite or out of the
input's range, ``docs/step_api.md``, "Bad input"): the command stays the previous
one and ``ctrl.fault`` names the inputs. On a vehicle that is the right reaction to
a sensor dropout; in a validation it means the design was not measured on those
samples, so :func:`toolbox.validate` counts them per scenario
(:class:`HeldSamples`), a scenario with any held sample fails its verdict with the
reason (:meth:`HeldSamples.reason`), and a scenario held on every sample (the plant's
outputs never were a measurement the controller takes: a heading in the wrong unit,
a reversed speed) is a one-line :class:`~toolbox.errors.PlantError`
(:func:`check_not_all_held`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from toolbox.control.sample import INPUT_RANGES, INPUT_UNITS, INPUTS
from toolbox.errors import PlantError

#: Inputs the plant's output gives the controller (the others come from the reference).
FROM_PLANT: tuple[str, ...] = ("psi", "r", "beta", "speed")
#: The culprit of a sample whose law result was not finite (``HeadingController.fault``).
LAW = "law"


@dataclass(frozen=True)
class HeldSamples:
    """The controller's held samples in one scenario.

    Attributes
    ----------
    name : str
        The scenario.
    samples : int
        Controller samples of the run (up to a divergence).
    held : int
        How many of them held the previous command.
    inputs : dict of str to int
        Per culprit (an input of :data:`toolbox.control.sample.INPUTS`, or ``"law"``):
        the held samples it was bad on (a sample may have several culprits).
    first : dict of str to (float, float)
        Per culprit: the time (s) and the value given to the controller of its first
        bad sample (NaN for ``"law"``).
    """

    name: str
    samples: int = 0
    held: int = 0
    inputs: dict[str, int] = field(default_factory=dict)
    first: dict[str, tuple[float, float]] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """``name, samples, held, inputs, first`` (``first``: ``{culprit: {t_s, value}}``)."""
        return {
            "name": self.name,
            "samples": self.samples,
            "held": self.held,
            "inputs": dict(self.inputs),
            "first": {k: {"t_s": t, "value": v} for k, (t, v) in self.first.items()},
        }

    def culprits(self, times: bool = True) -> str:
        """The bad inputs in words, e.g. ``bad psi from the plant (1e+09 rad, outside
        [-1e+06, 1e+06] rad) from t = 5 s`` (with ``times``, the first bad sample's);
        with several, each with its count."""
        several = len(self.inputs) > 1
        parts = []
        for name, count in self.inputs.items():
            t, value = self.first[name]
            if name == LAW:
                text = "the law's command was not finite"
            else:
                i = INPUTS.index(name)
                (low, high), unit = INPUT_RANGES[i], INPUT_UNITS[i]
                source = "the plant" if name in FROM_PLANT else "the reference"
                text = (
                    f"bad {name} from {source} ({value:.4g} {unit}, outside "
                    f"[{low:.4g}, {high:.4g}] {unit})"
                )
            when = f" from t = {t:g} s" if times else ""
            parts.append(f"{text}{f' on {count}' if several else ''}{when}")
        return ", ".join(parts)

    def reason(self) -> str:
        """Why the scenario fails its verdict, in the style of the requirement reasons:
        ``the controller held its command on 12 of 3000 samples: bad psi from the plant
        (...) from t = 5 s (setpoint1)``; empty when nothing was held."""
        if not self.held:
            return ""
        return (
            f"the controller held its command on {self.held} of {self.samples} samples: "
            f"{self.culprits()} ({self.name})"
        )


class HeldTally:
    """Counts the controller samples of one run (``samples``, by the loop) and the held
    ones (:meth:`add`)."""

    def __init__(self, name: str) -> None:
        self.name, self.samples, self.held = name, 0, 0
        self.inputs: dict[str, int] = {}
        self.first: dict[str, tuple[float, float]] = {}

    def add(self, fault: tuple[str, ...], t: float, values: tuple[float, ...]) -> None:
        """One held sample (``samples`` counts every sample): ``fault`` as the controller
        reports it, at time ``t`` (s), ``values`` the seven :data:`INPUTS` it was given."""
        self.held += 1
        for name in fault:
            if name not in INPUTS and name != LAW:
                continue  # the controller's own prefilter: not stepped by the loop
            self.inputs[name] = self.inputs.get(name, 0) + 1
            if name not in self.first:
                value = math.nan if name == LAW else float(values[INPUTS.index(name)])
                self.first[name] = (t, value)

    def result(self) -> HeldSamples:
        """The tally as a :class:`HeldSamples`."""
        return HeldSamples(self.name, self.samples, self.held, dict(self.inputs), dict(self.first))


def check_not_all_held(held: HeldSamples, label: str) -> None:
    """Refuse a run on which the controller held every sample: the plant never gave a
    measurement the controller takes, so nothing of the design was measured (a
    one-line :class:`~toolbox.errors.PlantError` naming the plant and the input)."""
    if held.samples and held.held == held.samples:
        raise PlantError(
            f"plant {label}: the controller held its command on every sample of {held.name} "
            f"({held.held} of {held.samples}): {held.culprits(times=False)}; the design cannot be "
            "measured on this plant (check the output's units and signs, docs/validation.md)"
        )
