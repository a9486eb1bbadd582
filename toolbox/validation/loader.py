"""A plant from ``MODULE:FACTORY`` (``sosmc validate --plant``).

``MODULE`` is an importable module (``my_sim.plants``) or a Python file
(``path/to/plant.py``, loaded under a private module name); ``FACTORY`` an
attribute of it, dotted for nested ones (``Vehicle.default``). A callable
factory is called with no arguments and returns the plant; an attribute that
already is a plant (has the protocol's methods) is used as it is.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

from toolbox.errors import ConfigError, PlantError
from toolbox.validation.protocol import REQUIRED


def load_plant(spec: str) -> Any:
    """The plant of ``spec`` (module docstring).

    Raises
    ------
    ConfigError
        A malformed spec, a missing module, file or attribute, or an import that fails.
    PlantError
        The factory raised.
    """
    where, sep, attr = spec.rpartition(":")
    if not sep or not where or not attr:
        raise ConfigError(f"--plant {spec!r}: expected MODULE:FACTORY (or FILE.py:FACTORY)")
    module = _module(spec, where)
    obj: Any = module
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise ConfigError(f"--plant {spec!r}: {where} has no attribute {attr!r}")
        obj = getattr(obj, part)
    if not isinstance(obj, type) and all(callable(getattr(obj, m, None)) for m in REQUIRED):
        return obj
    if not callable(obj):
        raise ConfigError(f"--plant {spec!r}: {attr} is neither a plant nor a factory")
    try:
        return obj()
    except (Exception, SystemExit) as exc:  # foreign code: one line, no traceback or exit
        raise PlantError(f"--plant {spec!r}: {attr}() raised {type(exc).__name__}: {exc}") from None


def _module(spec: str, where: str) -> ModuleType:
    """Import the module part of a spec (a dotted name or a ``.py`` file)."""
    if where.endswith(".py") or "/" in where or "\\" in where:
        return _file_module(spec, Path(where))
    try:
        return importlib.import_module(where)
    except ModuleNotFoundError as exc:
        if exc.name is not None and (where == exc.name or where.startswith(f"{exc.name}.")):
            raise ConfigError(f"--plant {spec!r}: no module named {where!r}") from None
        raise ConfigError(f"--plant {spec!r}: importing {where} raised {exc}") from None
    except (Exception, SystemExit) as exc:
        raise ConfigError(
            f"--plant {spec!r}: importing {where} raised {type(exc).__name__}: {exc}"
        ) from None


def _file_module(spec: str, path: Path) -> ModuleType:
    """A Python file as a module (registered under a name derived from its path)."""
    if not path.is_file():
        raise ConfigError(f"--plant {spec!r}: file {path} not found")
    digest = hashlib.sha1(str(path.resolve()).encode()).hexdigest()[:12]
    name = f"_sosmc_plant_{path.stem}_{digest}"
    loaded = sys.modules.get(name)
    if loaded is not None:
        return loaded
    found = importlib.util.spec_from_file_location(name, path)
    if found is None or found.loader is None:
        raise ConfigError(f"--plant {spec!r}: {path} is not a Python module")
    module = importlib.util.module_from_spec(found)
    sys.modules[name] = module  # dataclasses and pickling look modules up by name
    try:
        found.loader.exec_module(module)
    except (Exception, SystemExit) as exc:
        del sys.modules[name]
        raise ConfigError(
            f"--plant {spec!r}: importing {path} raised {type(exc).__name__}: {exc}"
        ) from None
    return module
