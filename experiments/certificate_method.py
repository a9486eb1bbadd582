"""Choose a design method on validation data: tune, then score on an enlarged validation set.

The certificate must judge a design on plants nothing else saw, so the design
method (ensemble, margins, screening) is chosen on the **validation** stream
only (``docs/tuning.md``, "Three roles of data"): this script tunes with a
profile and optional overrides for several optimizer seeds and scores every
winner on ``--validation`` plants of the validation stream
(``default_rng([robust.seed, 102, i])``), plant ``i`` on the validation noise
seed ``simulation.seed + 1000000 + i``, with the certificate's statistics
(:func:`toolbox.certificate.run.assess`). It never draws the certificate's
stream. One JSON line per run::

    python experiments/certificate_method.py --profile engineering --seeds 0 1 2 \\
        --set robust.members=32 --validation 1000 --out runs.jsonl
"""

from __future__ import annotations

import argparse
import time
import tomllib
from pathlib import Path
from typing import Any

from toolbox.certificate.run import assess, template_objective
from toolbox.config import Config
from toolbox.config_io import to_dict
from toolbox.jsonio import dumps
from toolbox.profiles import layer, load_profile
from toolbox.tuning.ensemble import HELD_OUT_STREAM, draw_members
from toolbox.tuning.run import tune
from toolbox.tuning.scores import OOS_SEED_OFFSET

#: Validation noise seeds stay below the tuning's (``simulation.seed + 2000000``).
VALIDATION_MAX = 1000


def overridden(cfg: Config, settings: list[str]) -> Config:
    """``cfg`` with ``section.key=value`` overrides (values in TOML syntax)."""
    from toolbox.config import config_from_dict

    data = to_dict(cfg)
    for item in settings:
        key, _, text = item.partition("=")
        *path, leaf = key.split(".")
        patch: dict[str, Any] = tomllib.loads(f"v = {text}")
        tree: dict[str, Any] = {}
        node = tree
        for part in path:
            node = node.setdefault(part, {})
        node[leaf] = patch["v"]
        data = layer(data, tree)
    return config_from_dict(data, "--set")


def validation_scores(cfg: Config, gains: Any, count: int) -> dict[str, Any]:
    """``gains`` on ``count`` validation plants, each on its own validation noise seed."""
    if not 1 <= count <= VALIDATION_MAX:
        raise SystemExit(f"--validation {count}: allowed 1..{VALIDATION_MAX}")
    template = template_objective(cfg, cfg.controller.kind)
    cases = draw_members(cfg, template.loop.law.name, count, HELD_OUT_STREAM)
    seeds = [cfg.simulation.seed + OOS_SEED_OFFSET + i for i in range(count)]
    g = template.loop.law.check_gains(gains)
    res = assess(template, cfg, g, cases, seeds, cfg.certificate)
    out = res.to_dict()
    keep = ("plants", "violations", "violation_rate_upper", "worst", "cost", "diverged")
    rows = {r["name"]: (r["violations"], r["worst"]) for r in out["requirements"]}
    return {**{k: out[k] for k in keep}, "per_requirement": rows, "elapsed_s": res.elapsed_s}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--profile", default="engineering")
    parser.add_argument("--config", default=None)
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0])
    parser.add_argument("--validation", type=int, default=1000)
    parser.add_argument("--label", default="")
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()
    cfg = overridden(load_profile(args.profile, args.config), args.set)
    for seed in args.seeds:
        start = time.perf_counter()
        res = tune(cfg, cfg.controller.kind, seed=seed, certify=False)
        wall = time.perf_counter() - start
        row = {
            "label": args.label,
            "settings": args.set,
            "seed": seed,
            "gains": res.best,
            "J_in": res.cost,
            "in_feasible": res.in_sample["deployable"] if res.in_sample else None,
            "J_validation_oos": res.out_of_sample["cost"] if res.out_of_sample else None,
            "opt_s": res.elapsed_s,
            "tune_s": wall,
            "nominal_deployable": res.nominal["deployable"] if res.nominal else None,
            "screen": (res.in_sample or {}).get("screen"),
            "validation": validation_scores(cfg, res.best_gains, args.validation),
        }
        line = dumps(row, indent=None)
        print(line, flush=True)
        if args.out is not None:
            with args.out.open("a") as fh:
                fh.write(line + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
