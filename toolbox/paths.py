"""Output paths, checked before anything is written: the kind (a folder or a file), the
name lengths the file system accepts, and that the folder they go into can be
written. Each check raises a one-line :class:`~toolbox.errors.ConfigError` naming the
option (or argument) and the path. The command line (``toolbox.commands.checks``)
and the library's writers (``toolbox.export``) share them.
"""

from __future__ import annotations

import os
from pathlib import Path

from toolbox.errors import ConfigError


def _kind(path: Path) -> str | None:
    """``"folder"``, ``"file"`` or ``None`` (missing, or a name the system refuses)."""
    try:
        return "folder" if path.is_dir() else ("file" if path.exists() else None)
    except OSError:
        return None


def _limits(path: Path) -> tuple[int, int]:
    """Longest file name and path the file system holding ``path`` accepts."""
    probe = next((p for p in (path, *path.parents) if _kind(p)), Path("."))
    try:
        return os.pathconf(probe, "PC_NAME_MAX"), os.pathconf(probe, "PC_PATH_MAX")
    except (OSError, ValueError):
        return 255, 4096


def check_path_length(path: Path, option: str) -> None:
    """Refuse a path with a name or total length the file system cannot hold."""
    name_max, path_max = _limits(path)
    if len(os.fsencode(path.absolute())) >= path_max:
        raise ConfigError(f"{option} {_short(path)}: path too long (limit {path_max} bytes)")
    for part in path.parts:
        if len(os.fsencode(part)) > name_max:
            raise ConfigError(
                f"{option} {_short(path)}: name '{_short(Path(part))}' too long "
                f"(limit {name_max} bytes)"
            )


def _short(path: Path, width: int = 60) -> str:
    """``path`` as text, cut in the middle when long."""
    text = str(path)
    return text if len(text) <= width else f"{text[:28]}...{text[-28:]}"


def _check_parents(path: Path, option: str) -> None:
    """The nearest existing ancestor of ``path`` is a folder this process may write
    into (so the path can be created)."""
    for parent in path.parents:
        if _kind(parent):
            if _kind(parent) != "folder":
                raise ConfigError(f"{option} {_short(path)}: {_short(parent)} is not a folder")
            _check_writable(parent, path, option)
            return


def _check_writable(folder: Path, path: Path, option: str) -> None:
    """Refuse ``path`` when ``folder`` (a folder) cannot be written: no permission, or a
    read-only file system (``os.access`` says so for both, also for root)."""
    if not os.access(folder, os.W_OK | os.X_OK):
        why = "read-only file system" if _read_only(folder) else "permission denied"
        raise ConfigError(f"{option} {_short(path)}: cannot write into {_short(folder)} ({why})")


def _read_only(folder: Path) -> bool:
    """True when ``folder`` is on a file system mounted read-only."""
    try:
        return bool(os.statvfs(folder).f_flag & os.ST_RDONLY)
    except (OSError, AttributeError):
        return False


def check_output_dir(path: Path, option: str) -> None:
    """A folder to create or reuse: not a file, and creatable (no file on the way)."""
    path = Path(path)
    check_path_length(path, option)
    if _kind(path) == "file":
        raise ConfigError(f"{option} {_short(path)}: exists and is not a folder")
    if _kind(path) == "folder":
        _check_writable(path, path, option)
        return
    _check_parents(path, option)


def check_output_file(
    path: Path, option: str, create_parents: bool = False, new: bool = False
) -> None:
    """A file to write: not a folder, and its folder exists (or, with
    ``create_parents``, can be created); with ``new``, not there yet (not even as a
    dangling link)."""
    path = Path(path)
    check_path_length(path, option)
    if _kind(path) == "folder" or str(path).endswith(os.sep):
        raise ConfigError(f"{option} {_short(path)}: is a folder, expected a file name")
    if new and os.path.lexists(path):
        raise ConfigError(f"{option} {_short(path)}: exists; choose another file name")
    if create_parents:
        _check_parents(path, option)
        return
    parent = path.parent
    if _kind(parent) != "folder":
        what = "is not a folder" if _kind(parent) else "does not exist"
        raise ConfigError(f"{option} {_short(path)}: {_short(parent)} {what}")
    _check_writable(parent, path, option)


def as_path(value: object, what: str) -> Path:
    """``value`` as a :class:`Path` if it is a file name (str or path-like); a one-line
    :class:`ConfigError` naming ``what`` otherwise."""
    if isinstance(value, bytes) or not isinstance(value, (str, os.PathLike)):
        raise ConfigError(f"{what} = {value!r:.40}: expected a file or folder name (str or path)")
    return Path(value)
