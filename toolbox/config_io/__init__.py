"""Settings files: strict TOML loading, TOML writing and range checks.

Three modules, one job each: :mod:`~toolbox.config_io.load` (TOML -> frozen
dataclasses, unknown keys are errors), :mod:`~toolbox.config_io.write` (TOML
text by ``tomli-w``) and :mod:`~toolbox.config_io.checks` (the one-line range
checks every settings dataclass runs). Their names are re-exported here, as
most of the package imports them from ``toolbox.config_io``.
"""

from toolbox.config_io.checks import (
    SEED_MAX,
    require,
    require_finite,
    require_int,
    require_interval,
    require_real,
    require_seed,
)
from toolbox.config_io.load import (
    from_dict,
    override,
    read_toml,
    require_fields,
    to_dict,
)
from toolbox.config_io.write import dumps_toml

__all__ = [
    "SEED_MAX",
    "dumps_toml",
    "from_dict",
    "override",
    "read_toml",
    "require",
    "require_fields",
    "require_finite",
    "require_int",
    "require_interval",
    "require_real",
    "require_seed",
    "to_dict",
]
