"""Manoeuvring trials in: ROS 2 bags, CSV files and the toolbox's own runs as tidy frames.

::

    from toolbox.trials import load_trial, load_trials

    trial = load_trial("../shared/data/trials/A01_zigzag10_U1.0")   # a rosbag2 folder
    trial.frame[["t", "u", "v", "r", "psi", "delta_cmd", "delta"]]
    trials = load_trials(["A02.csv", "logs/<run>"], mapping="my_mapping.toml")

See :mod:`toolbox.trials.trial` for the columns and units, ``default_mapping.toml``
for the topic, field and column mapping, and docs/identification.md.
"""

from __future__ import annotations

from toolbox.trials.load import load_trial, load_trials
from toolbox.trials.mapping import TrialMapping, load_mapping
from toolbox.trials.trial import Trial

__all__ = ["Trial", "TrialMapping", "load_mapping", "load_trial", "load_trials"]
