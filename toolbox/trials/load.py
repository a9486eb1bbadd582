"""One front door for trials: a path in, :class:`Trial` objects out, whatever the format.

=================================================  ==============================
path                                               read as
=================================================  ==============================
a folder with ``metadata.yaml``, or a ``.mcap``    ROS 2 bag (:mod:`.bag`)
whose MCAP profile is ``ros2``
a run folder (``summary.json``), its ``run.mcap``  toolbox run (:mod:`.runs`),
                                                   one trial per scenario
a ``.csv`` file                                    CSV (:mod:`.csv_reader`)
=================================================  ==============================

Decoding a bag costs about a second per 25,000 messages, so decoded bags are
kept in ``<cache>/trials/`` (the kernel cache folder: ``$SOSMC_CACHE_DIR``, ...)
as Parquet, keyed by the file's path, size and modification time, the mapping
and this package's source; a damaged or stale entry is decoded again.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Iterable
from dataclasses import asdict
from pathlib import Path

import pandas as pd

from toolbox.errors import ConfigError, first_line
from toolbox.paths import as_path
from toolbox.trials.mapping import TrialMapping, load_mapping
from toolbox.trials.trial import Trial

#: Environment variable that switches the decoded-bag cache off (``0``).
CACHE_ENV = "SOSMC_TRIAL_CACHE"


def _kind(path: Path) -> str:
    if path.is_dir():
        if (path / "metadata.yaml").is_file():
            return "ros2"
        if (path / "summary.json").is_file() or (path / "run.mcap").is_file():
            return "run"
        raise ConfigError(f"{path}: a folder that is neither a ROS 2 bag nor a run folder")
    if not path.exists():
        raise ConfigError(f"trial not found: {path}")
    if path.suffix.lower() == ".csv":
        return "csv"
    if path.suffix.lower() == ".mcap":
        return "ros2" if _mcap_profile(path) == "ros2" else "run"
    raise ConfigError(f"{path}: unknown trial format (expected a bag, a run, .mcap or .csv)")


def _mcap_profile(path: Path) -> str:
    from mcap.reader import make_reader

    if path.stat().st_size == 0:
        raise ConfigError(f"{path}: empty file (0 bytes), not an MCAP file")
    try:
        with path.open("rb") as fh:
            return str(make_reader(fh).get_header().profile)
    except Exception as exc:  # a damaged file: one line
        raise ConfigError(f"{path}: not a readable MCAP file ({first_line(exc)})") from None


def _mapping(mapping: TrialMapping | str | Path | None) -> TrialMapping:
    return mapping if isinstance(mapping, TrialMapping) else load_mapping(mapping)


def load_trials(
    paths: Iterable[str | os.PathLike[str]], mapping: TrialMapping | str | Path | None = None
) -> list[Trial]:
    """Every trial of ``paths`` (a run folder gives one per scenario), in order.

    Raises
    ------
    ConfigError
        A missing or unreadable file, a topic, field or column the mapping names
        that is not there, gaps, non-monotonic stamps, NaN, implausible units,
        empty or constant trials, two trials of one name: one line naming them.
    """
    m = _mapping(mapping)
    out: list[Trial] = []
    single = isinstance(paths, (str, os.PathLike))  # one file, not its characters
    if not single and not isinstance(paths, Iterable):
        raise ConfigError(f"trials = {paths!r:.40}: expected a file name or a list of them")
    for p in [paths] if single else paths:
        path = as_path(p, "trial")
        kind = _kind(path)
        if kind == "run":
            from toolbox.trials.runs import read_run

            out.extend(read_run(path, m))
        elif kind == "csv":
            from toolbox.trials.csv_reader import read_csv

            out.append(read_csv(path, m))
        else:
            out.append(_cached_bag(path, m))
    names = [t.name for t in out]
    dupes = sorted({n for n in names if names.count(n) > 1})
    if dupes:
        raise ConfigError(f"two trials are named {dupes[0]} (give each trial once)")
    return out


def load_trial(
    path: str | os.PathLike[str], mapping: TrialMapping | str | Path | None = None
) -> Trial:
    """The one trial of ``path``; a run with several scenarios is an error (use load_trials)."""
    trials = load_trials([path], mapping)
    if len(trials) != 1:
        names = ", ".join(t.name for t in trials)
        raise ConfigError(f"{path}: holds {len(trials)} trials ({names}); use load_trials")
    return trials[0]


def _cache_key(path: Path, mapping: TrialMapping) -> str:
    st = path.stat() if path.is_file() else max((f.stat() for f in path.iterdir()), key=_mtime)
    src = Path(__file__).parent
    code = b"".join(f.read_bytes() for f in sorted(src.glob("*.py")))
    text = json.dumps(
        [str(path.resolve()), st.st_size, st.st_mtime_ns, asdict(mapping)], sort_keys=True
    )
    return hashlib.sha256(text.encode() + code).hexdigest()[:32]


def _mtime(st: os.stat_result) -> int:
    return st.st_mtime_ns


def _cached_bag(path: Path, mapping: TrialMapping) -> Trial:
    from toolbox.trials.bag import read_bag

    if os.environ.get(CACHE_ENV, "1") == "0":
        return read_bag(path, mapping)
    from toolbox.sim.compiled.build import cache_directory

    folder = cache_directory() / "trials"
    key = _cache_key(path, mapping)
    data, meta = folder / f"{key}.parquet", folder / f"{key}.json"
    try:
        info = json.loads(meta.read_text())
        return Trial(info["name"], pd.read_parquet(data), info["metadata"])
    except (OSError, ValueError, KeyError):
        pass
    trial = read_bag(path, mapping)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        tmp = data.with_suffix(f".{os.getpid()}.tmp")
        trial.frame.to_parquet(tmp)
        os.replace(tmp, data)
        tmp_meta = meta.with_suffix(f".{os.getpid()}.tmp")
        tmp_meta.write_text(json.dumps({"name": trial.name, "metadata": trial.metadata}))
        os.replace(tmp_meta, meta)
    except OSError:
        pass  # a read-only cache only costs the decoding next time
    return trial
