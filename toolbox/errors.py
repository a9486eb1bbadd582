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
    tuning (``toolbox.requirements.feasible``); the command line exits with status 3."""
