"""The table of every config key in ``docs/configuration.md``, generated from the settings.

Each row of :data:`KEYS` documents one key or a group of keys of one section: the
unit, the range or allowed values, and one line of meaning. Their types and
defaults are read from the settings dataclasses themselves (through
:class:`~toolbox.config.Config`), so the table cannot show a default the code does
not have; a test fails when a key of the dataclasses has no row, or a row names a
key they do not have. ``python experiments/config_docs.py`` rewrites the table in
``docs/configuration.md``.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from collections.abc import Iterator
from typing import Any, NamedTuple


class Key(NamedTuple):
    """One row: ``keys`` (comma-separated) of ``section``, their unit, range, meaning."""

    section: str
    keys: str
    unit: str
    range: str
    meaning: str


K = Key
#: Every key of a config file, in the order of the sections.
KEYS: tuple[Key, ...] = (
    K("plant", "coefficients", "-", "shipped name or `.toml` path", "the hydrodynamic coefficient set"),
    K("plant", "speed", "m/s", "[0.001, 10]", "surge speed U; the same range everywhere a speed is given (`--speed`, the step API's speeds, `speed_range` of `[uncertainty]` and `[campaign]`)"),
    K("plant", "rudder_time_constant", "s", "(0, 5]", "servo"),
    K("plant", "rudder_max_deg", "deg", "(0, 45]", "saturation (also the step API's `delta_max`, `Actuator`)"),
    K("plant", "rudder_rate_max_deg_s", "deg/s", "> 0 (inf = off)", "rudder rate limit"),
    K("plant", "current_speed, current_direction_deg", "m/s, deg", "[0, 3], any", "constant current"),
    K("disturbance", "bias, amplitude, omega, phase", "rad/s^2, rad/s^2, rad/s, rad", "abs(bias) <= 1, [0, 1], [0, 100], any", "`d(t) = bias + amplitude sin(omega t + phase)`; the amplitude times the largest `disturbance_scale` of `[uncertainty]` and `[campaign]` stays <= 1 too"),
    K("sensors", "heading_noise_deg, yaw_rate_noise_deg_s, sway_noise", "deg, deg/s, m/s", "[0, 10]", "std. deviations of the sensor noise"),
    K("controller", "kind", "-", "sosmc, fosmc, pid", "the control law"),
    K("controller", "rate_hz", "Hz", "[0.01, 10000], period a whole multiple of `simulation.dt`", "ZOH; the step API's `dt` and `ReferenceModel`'s take the same periods, [1e-4, 100] s"),
    K("controller", "use_beta", "-", "true, false", "measured sideslip in U_eq"),
    K("controller", "anti_windup", "-", "true, false", "conditional integration"),
    K("controller", "nominal_scale", "-", "three factors, the third > 0", "C1h, C2h, C3h vs the linearisation"),
    K("controller", "design_speed", "m/s", "(0, 10]", "`U_design`: the speed at which a speed-scheduled law's gains are expressed (its `C3h_design`); `docs/controller.md` section 7"),
    K("controller.sosmc", "lam, mu1, mu2, wt", "-", "each in [1e-6, 1e6]", "super-twisting gains (the gain range, below)"),
    K("controller.sosmc", "discretisation", "-", "explicit, implicit", "twisting term: `sign(x_k)` (the paper's reading) or solved at the predicted `x` (`docs/controller.md` section 5); `--discretisation` on `simulate` and `tune`"),
    K("controller.fosmc", "lam, k, phi", "-", "each in [1e-6, 1e6]", "first-order SMC gains and boundary layer"),
    K("controller.fosmc", "switching", "-", "sign, sat, tanh", "switching function"),
    K("controller.fosmc", "schedule", "-", "none, speed", "`speed`: the switching term times `C3h_design / C3h(U)` (`k` the amplitude at `design_speed`)"),
    K("controller.pid", "kp, ki, kd", "-", "kp in [1e-6, 1e6]; ki, kd in [0, 1e6]", "PID gains"),
    K("controller.pid", "schedule", "-", "none, speed", "`speed`: the feedback times `C3h_design / C3h(U)` (gains at `design_speed`)"),
    K("controller.pid", "feedforward", "-", "none, reference, model", "`reference`: `psi_d_ddot / C3h`; `model`: `(psi_d_ddot - C1h r - C2h beta) / C3h`, the nominal model as the super-twisting `U_eq` uses it"),
    K("simulation", "dt", "s", "(0, 0.1]", "RK4 step"),
    K("simulation", "scenarios", "-", "built-in (`setpoint1`..`setpoint4`) or custom names", "the scenarios run"),
    K("simulation", "seed", "-", "integer in [0, 2^63 - 1]", "all noise; every seed has this range (TOML's integers)"),
    K("simulation", "custom", "-", "array of tables: kind step, staircase, sine; unique names, not `setpointN`; duration in [10 dt, 3600] s", "user scenarios"),
    K("simulation.prefilter", "enabled, omega, zeta", "-, rad/s, -", "true, false; (0, 1000]; (0, 100]", "3rd-order reference model (also `ReferenceModel`)"),
    K("simulation.prefilter", "rate_max_deg_s, accel_max_deg_s2", "deg/s, deg/s^2", "> 0 (inf = off)", "the reference's turn-rate and turn-acceleration limits: Fossen's reference model with saturation (`docs/validation.md`, \"Scenarios that fit the vehicle\")"),
    K("simulation.fit", "authority, margin_s, round_s", "-, s, s", "(0, 1]; >= 0; > 0", "how `--vehicle` fits the reference model's limits and the scenario durations to the vehicle (`docs/validation.md`, \"Scenarios that fit the vehicle\")"),
    K("simulation.fit", "basis", "-", "auto, box, nominal", "the plant the reference's turn limits come from: the slowest corner of `[uncertainty]` (`box`; `auto`: when `[robust] members > 0`) or the nominal plant"),
    K("simulation.fit", "hold_share", "-", "(0, 1]", "largest share of the rudder that holding the heading on that plant may take; a larger disturbance (the top of the box's `disturbance_scale`, or `[disturbance]` with the nominal plant) is scaled down to it; 1 = kept (one it cannot hold is refused)"),
    K("metrics", "settle_fraction, settle_floor_deg", "-, deg", "(0, 1), >= 0", "settling band: a share of the step, at least the floor"),
    K("metrics", "final_window, steady_window", "s", "(0, 3600], a scenario's range", "final error, steady max error; a window longer than a scenario takes all of it"),
    K("metrics", "hf_cutoff_hz", "Hz", "finite, > 0", "chattering energy above this frequency"),
    K("objective", "rho, penalty", "-", "[0, 10], [1e5, 1e30]", "`J = mean RMSE + rho TV rate`; the penalty is finite and at most the optimizers' cost of a non-finite evaluation (1e30)"),
    K("tuning", "optimizer", "-", "sar ga ff gwo abc gso (or the `random` baseline), checked at load", "`sosmc tune`'s optimizer"),
    K("tuning", "space", "-", "paper (sosmc only), full, reduced (sosmc only)", "what is tuned: `wt` alone, every gain, or `lam` and the products `wt mu1`, `wt mu2` with `wt = 1`"),
    K("tuning", "budget, population, seed", "FEs, -, -", ">= 1 and at least the optimizer's initial batch; >= the optimizer's minimum; a seed", "same population for all; a budget that could not finish is refused (below)"),
    K("tuning", "history_limit", "-", ">= 0", "evaluated candidates a run keeps in memory (the first ones; 0 = all); the best-so-far curve is always complete"),
    K("tuning", "lam_bounds, mu1_bounds, mu2_bounds, wt_bounds", "-", "1e-6 <= low < high <= 1e6", "super-twisting search box, within the gain range (the `reduced` space's products `wt mu1`, `wt mu2` too)"),
    K("tuning.fosmc", "lam_bounds, k_bounds, phi_bounds", "-", "1e-6 <= low < high <= 1e6", "`sosmc tune --controller fosmc`"),
    K("tuning.pid", "kp_bounds, ki_bounds, kd_bounds", "-", "kp: 1e-6 <= low < high <= 1e6; ki, kd: 0 <= low < high <= 1e6", "`sosmc tune --controller pid`"),
    K("campaign", "optimizers, seeds, spaces", "-", "names of `[tuning] optimizer` (each once); >= 1; paper, full, reduced", "what `sosmc campaign` compares"),
    K("campaign", "budget, population, workers", "FEs, -, -", "0 = the `[tuning]` value (so are `--budget 0` and `--population 0` of `sosmc campaign`; `tune` and `pareto` refuse 0); workers >= 1", "every run's budget and population; local worker processes"),
    K("campaign", "robust_draws", "-", ">= 0", "Monte Carlo draws of the robustness study (its plants from `[campaign.uncertainty]`)"),
    K("campaign.uncertainty", "coef_scale, rudder_scale, rudder_factor, speed_range, disturbance_scale, coefficient_box", "as in `[uncertainty]`", "as in `[uncertainty]` (`rudder_factor` shared or each)", "the robustness study's box, drawn as `[uncertainty]` is; default every coefficient but m, Izz times its own factor in [0.7, 1.3] (the rudder's two too: `rudder_factor = \"each\"`), speeds [1, 2] m/s, disturbance x[0, 2]"),
    K("campaign", "success_error_deg, chattering", "deg, -", "> 0; true, false", "a robustness draw succeeds when the steady max error stays below this; run the chattering comparison"),
    K("campaign", "quick_seeds, quick_budget, quick_draws", "-, FEs, -", ">= 1, >= 1, >= 0", "what `--quick` uses instead of `seeds`, `budget`, `robust_draws`"),
    K("campaign", "baselines", "-", "random (or none)", "calibration rows tuned like the optimizers and reported beside them, outside the comparison's tests"),
    K("campaign", "budget_ladder", "FEs", "each >= 1; empty = none", "extra budgets at which every run is repeated (the budget ladder of `docs/campaign.md`)"),
    K("campaign", "equivalence_margin", "-", "[0, 1)", "equivalence test margin, a share of the compared quantity (0.001 = 0.1 %)"),
    K("campaign", "infeasible_rank", "-", "auto, violation, cost", "what orders infeasible winners (`docs/campaign.md`)"),
    K("campaign", "seed, permutations, exact_permutations", "-", ">= 0, >= 99, >= 0", "the Friedman test: its generator, random permutations, exact enumeration limit"),
    K("uncertainty", "coef_scale, rudder_scale", "-", "finite [low, high], 0 < low <= high", "factor on each hydrodynamic coefficient (drawn independently), on the rudder effectiveness (`Yuu_delta`, `Nuu_delta` together)"),
    K("uncertainty", "speed_range", "m/s", "[low, high] within `plant.speed`'s range", "surge speed of the drawn plants (the controller measures it)"),
    K("uncertainty", "disturbance_scale", "-", "finite [low, high], 0 <= low <= high", "factor on the disturbance amplitude"),
    K("uncertainty", "rudder_factor", "-", "shared (each: `[campaign.uncertainty]` only)", "one factor of `rudder_scale` on both rudder coefficients, or one each, drawn after the hydrodynamic factors (the interval certificate bounds one)"),
    K("uncertainty", "coefficient_box", "the coefficient's", "rows [name, low, high], low <= high; any numeric coefficient but m, Izz", "per-coefficient ranges drawn uniformly instead of scaled by `coef_scale` / `rudder_scale` (an identified vehicle's intervals; `--vehicle` fills it; `docs/identification.md`)"),
    K("requirements", "mode", "-", "report, enforce", "reported only, or constraints of the tuning (section \"Requirements\")"),
    K("requirements", "overshoot_pct, settling_time_s", "% of the step, s", "> 0 (inf = off)", "largest overshoot, settling time"),
    K("requirements", "final_max_abs_error_deg, final_rudder_p2p_deg", "deg", "> 0 (inf = off)", "over the last `metrics.steady_window`: largest |e|, rudder peak-to-peak"),
    K("requirements", "rudder_rate_rms_deg_s, limit_fraction", "deg/s, -", "> 0 (inf = off)", "RMS rudder rate; share of steps at a rudder limit"),
    K("requirements", "p2p_basis, plant_share, tuning_margin", "-", "total, excess, excess_exact; (0, 1]; [0, 1)", "what the peak-to-peak limit counts; share of the ensemble's plants that must meet every requirement; share of each limit the tuning constraint keeps free"),
    K("robust", "members, aggregate, cvar_alpha, seed", "-", "0..1000; mean, worst, cvar; (0, 1]; a seed", "the tuning ensemble of plants (`docs/tuning.md`, \"Robust tuning\")"),
    K("robust", "oos_noise_seeds, oos_members", "-", "0..1000", "the out-of-sample scores"),
    K("robust", "noise_seeds, noise_pairing", "-", "1..1000; all, cycle (at most one realisation per member used)", "sensor-noise realisations tuning sees and how they meet the plants"),
    K("robust", "screen_members, screen_restarts", "-", "0..1000, 1..1000 (budget >= restarts x population; needs `members >= 1`)", "screened restarts: the budget split over restarts, the winner violating the fewest of a pool of further tuning plants kept (`docs/tuning.md`, \"Screened restarts\"); 0 = one plain run"),
    K("certificate", "epsilon, confidence", "-", "(0, 1), (0, 1)", "largest acceptable probability that a random plant of `[uncertainty]` breaks a requirement, and the confidence of the Clopper-Pearson bound (`docs/tuning.md`, \"Certificate\")"),
    K("certificate", "plants", "-", "0 = the binomial minimum `ceil(ln(1 - confidence) / ln(1 - epsilon))` (90), else that minimum ..100000", "fresh plants N; `sosmc certify --plants`"),
    K("certificate", "seed, after_tune", "-", ">= 0; true, false", "the certificate's stream (the default is reserved: nothing else draws from it; `sosmc certify --seed`); certify every tuned design at the end of `tune`"),
)  # fmt: skip


def config_keys() -> Iterator[tuple[str, str, Any, Any]]:
    """``(section, key, annotation, default)`` of every leaf key of :class:`Config`."""
    from toolbox.config import Config

    yield from _leaves(Config, Config(), "")


def _leaves(cls: Any, obj: Any, prefix: str) -> Iterator[tuple[str, str, Any, Any]]:
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        tp, value = hints[f.name], getattr(obj, f.name)
        if dataclasses.is_dataclass(tp):
            yield from _leaves(tp, value, f"{prefix}.{f.name}" if prefix else f.name)
        else:
            yield prefix, f.name, tp, value


def type_text(tp: Any) -> str:
    """``float``, ``list of float``, ``array of tables``, ``int or str`` ..."""
    origin = typing.get_origin(tp)
    if origin is tuple:
        item = typing.get_args(tp)[0]
        return "array of tables" if dataclasses.is_dataclass(item) else f"list of {type_text(item)}"
    if origin is not None:  # a union
        return " or ".join(type_text(t) for t in typing.get_args(tp))
    return {float: "float", int: "int", bool: "bool", str: "str"}.get(tp, str(tp))


def default_text(value: Any) -> str:
    """A default as written in TOML (``inf``, ``true``, ``[1, 2]``, `` `sar` ``)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "inf" if math.isinf(value) else f"{value:g}"
    if isinstance(value, str):
        return f"`{value}`"
    if isinstance(value, tuple):
        if value and dataclasses.is_dataclass(value[0]):
            return f"{len(value)} tables"
        return "[" + ", ".join(default_text(v).strip("`") for v in value) + "]"
    return str(value)


def render() -> str:
    """The markdown table of every key (the generated part of docs/configuration.md)."""
    leaves = {(s, k): (tp, v) for s, k, tp, v in config_keys()}
    lines = [
        "| section | key | type | unit | default | range / values | meaning |",
        "|---|---|---|---|---|---|---|",
    ]
    for row in KEYS:
        names = [n.strip() for n in row.keys.split(",")]
        cells = [leaves[(row.section, n)] for n in names]
        types = list(dict.fromkeys(type_text(tp) for tp, _ in cells))
        defaults = ", ".join(default_text(v) for _, v in cells)
        lines.append(
            f"| {row.section} | {row.keys} | {', '.join(types)} | {row.unit} | {defaults} "
            f"| {row.range} | {row.meaning} |"
        )
    return "\n".join(lines)


def undocumented() -> tuple[list[str], list[str]]:
    """Keys of the dataclasses without a row, and keys of rows the dataclasses lack."""
    have = {f"{s}.{k}" for s, k, _, _ in config_keys()}
    rows = [f"{r.section}.{n.strip()}" for r in KEYS for n in r.keys.split(",")]
    return sorted(have - set(rows)), sorted(set(rows) - have)
