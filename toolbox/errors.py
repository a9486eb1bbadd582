"""The toolbox's own error types.

Every error a user can cause (bad config, bad CLI value, unreadable file) is a
:class:`ToolboxError` whose message is one line naming the culprit. The CLI prints
that line and exits non-zero; it never shows a traceback for these.
"""


class ToolboxError(Exception):
    """A user-facing error: one line that names the file, key, value or range."""


class ConfigError(ToolboxError):
    """A configuration value or key is invalid."""


class LogReadError(ToolboxError):
    """A recorded run cannot be read (missing, corrupt or not an MCAP file)."""


class PlantError(ToolboxError):
    """A plant under validation failed: one of its methods raised, or it broke the
    protocol during a run (``toolbox.validation``)."""


class InfeasibleError(ToolboxError):
    """Requirements that no controller can meet on the nominal plant, found before any
    tuning (``toolbox.sim.feasible``); the command line exits with status 3."""


def first_line(exc: BaseException) -> str:
    """The first non-empty line of ``exc``'s message, or its type name when it has none
    (a foreign library's error quoted inside a one-line :class:`ToolboxError`)."""
    lines = [line for line in str(exc).splitlines() if line.strip()]
    return lines[0].strip() if lines else type(exc).__name__
