"""Replaying trials through the model: outputs and their sensitivities, fast.

One RK4 step of :func:`toolbox.plant.model.rk4` (the toolbox's model, on the
mass-normalised parameters of :func:`~toolbox.identification.family.normalised_plant`,
every term of the family present) is built on CasADi symbols with the rudder
command, the surge speed, the step and the rudder limit as inputs held over the
step. CasADi generates C for the step and for its Jacobians ``A = dx+/dx``,
``B = dx+/dp``; a short C loop (:data:`DRIVER`) replays each trial step by step
and propagates the forward sensitivities ``S_x+ = A S_x``, ``S_p+ = A S_p + B``.
The library is compiled once and cached beside the simulation kernels, keyed by
its source; without a C compiler the same recursion runs on CasADi's virtual
machine (slower, same numbers to rounding).

Absent terms of a structure have parameter 0: the identification library is
compiled once, for the whole family.
"""

from __future__ import annotations

import ctypes
import hashlib
from dataclasses import dataclass
from functools import cache
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from toolbox.identification.family import PARAMETERS, normalised_plant
from toolbox.ops.symbolic import CASADI
from toolbox.plant.model import rk4

Array = NDArray[np.float64]
#: States (v, r, psi, delta) and step inputs (delta_c, U, dt, delta_max).
NX, NU = 4, 4
NP = len(PARAMETERS)
FLAGS = ("-O2", "-ffp-contract=off")

#: The replay loop around CasADi's generated step functions (C99).
DRIVER = """
#include <stdlib.h>
#include <string.h>
#define NX 4
#define NU 4
#define NP %(np)d
/* Work arrays of a generated function, sized once per replay. */
typedef struct { casadi_int* iw; casadi_real* w; } work_t;
static int work_alloc(int (*work)(casadi_int*, casadi_int*, casadi_int*, casadi_int*), work_t* k) {
  casadi_int n_arg, n_res, n_iw, n_w;
  work(&n_arg, &n_res, &n_iw, &n_w);
  k->iw = (casadi_int*)malloc(sizeof(casadi_int) * (size_t)(n_iw + 1));
  k->w = (casadi_real*)malloc(sizeof(casadi_real) * (size_t)(n_w + 1));
  return k->iw == 0 || k->w == 0;
}
static void work_free(work_t* k) { free(k->iw); free(k->w); }
CASADI_SYMBOL_EXPORT int ident_replay(long long T, long long S, const long long* steps,
    const double* inputs, const double* p, const double* x0, int want_jac,
    double* X, double* Jp, double* Jx) {
  double x[NX], xn[NX], A[NX * NX], B[NX * NP], Sx[NX * NX], Sp[NX * NP];
  double Sxn[NX * NX], Spn[NX * NP];
  work_t wk;
  if (want_jac ? work_alloc(ident_step_jac_work, &wk) : work_alloc(ident_step_work, &wk)) {
    work_free(&wk);
    return 1;
  }
  for (long long t = 0; t < T; ++t) {
    memcpy(x, x0 + t * NX, sizeof x);
    memset(Sp, 0, sizeof Sp);
    memset(Sx, 0, sizeof Sx);
    for (int i = 0; i < NX; ++i) Sx[i * NX + i] = 1.0;
    for (long long k = 0; k < steps[t]; ++k) {
      const double* u = inputs + (t * S + k) * NU;
      const casadi_real* arg[3] = {x, u, p};
      if (want_jac) {
        casadi_real* res[3] = {xn, A, B};
        if (ident_step_jac(arg, res, wk.iw, wk.w, 0)) { work_free(&wk); return 1; }
        /* A, B column-major: A[i + NX s] = dxn_i/dx_s, B[i + NX j] = dxn_i/dp_j */
        for (int i = 0; i < NX; ++i) {
          for (int j = 0; j < NP; ++j) {
            double acc = B[i + NX * j];
            for (int s = 0; s < NX; ++s) acc += A[i + NX * s] * Sp[s * NP + j];
            Spn[i * NP + j] = acc;
          }
          for (int q = 0; q < NX; ++q) {
            double acc = 0.0;
            for (int s = 0; s < NX; ++s) acc += A[i + NX * s] * Sx[s * NX + q];
            Sxn[i * NX + q] = acc;
          }
        }
        memcpy(Sp, Spn, sizeof Sp);
        memcpy(Sx, Sxn, sizeof Sx);
        memcpy(Jp + ((t * S + k) * NX) * NP, Sp, sizeof Sp);
        memcpy(Jx + ((t * S + k) * NX) * NX, Sx, sizeof Sx);
      } else {
        casadi_real* res[1] = {xn};
        if (ident_step(arg, res, wk.iw, wk.w, 0)) { work_free(&wk); return 1; }
      }
      memcpy(x, xn, sizeof x);
      memcpy(X + (t * S + k) * NX, x, sizeof x);
    }
  }
  work_free(&wk);
  return 0;
}
"""


def step_functions() -> tuple[ca.Function, ca.Function]:
    """``x+ = F(x, u, p)`` and ``(x+, A, B) = F_jac(x, u, p)``; ``u = (delta_c, U, dt, d_max)``."""
    x, u, p = ca.SX.sym("x", NX), ca.SX.sym("u", NU), ca.SX.sym("p", NP)
    theta = {name: p[i] for i, name in enumerate(PARAMETERS)}
    plant = normalised_plant(theta, u[1], u[3], theta["rate_max"])
    xn = ca.vertcat(
        *rk4(plant, tuple(x[i] for i in range(NX)), u[0], (0.0, 0.0, 0.0), u[2], CASADI)
    )
    A = ca.densify(ca.jacobian(xn, x))
    B = ca.densify(ca.jacobian(xn, p))
    return (
        ca.Function("ident_step", [x, u, p], [xn]),
        ca.Function("ident_step_jac", [x, u, p], [xn, A, B]),
    )


@cache
def _library() -> Any:
    """The compiled replay library (ctypes), or the CasADi functions without a compiler."""
    from toolbox.sim.compiled.build import _compile, cache_directory, find_compiler

    fns = step_functions()
    compiler = find_compiler()
    if compiler is None:
        return fns
    gen = ca.CodeGenerator("ident_step.c", {"with_header": False, "casadi_int": "long long int"})
    for fn in fns:
        gen.add(fn)
    source = gen.dump() + DRIVER % {"np": NP}
    key = hashlib.sha256((source + compiler + " ".join(FLAGS)).encode()).hexdigest()[:20]
    target = cache_directory() / f"ident_replay_{key}.so"
    if not target.is_file():
        _compile(source, target, compiler, FLAGS)
    lib = ctypes.CDLL(str(target))
    dbl = ctypes.POINTER(ctypes.c_double)
    lib.ident_replay.argtypes = [
        ctypes.c_longlong, ctypes.c_longlong, ctypes.POINTER(ctypes.c_longlong),
        dbl, dbl, dbl, ctypes.c_int, dbl, dbl, dbl,
    ]  # fmt: skip
    lib.ident_replay.restype = ctypes.c_int
    return lib


@dataclass(frozen=True)
class Batch:
    """Trials laid side by side for the simulator.

    Attributes
    ----------
    inputs : ndarray, shape (T, S, NU)
        Per trial and step: command and speed (held over the step), dt, delta_max;
        short trials padded (never simulated past their ``steps``).
    steps : ndarray of int64, shape (T,)
        Steps of each trial.
    """

    inputs: Array
    steps: NDArray[np.int64]

    @classmethod
    def of(cls, inputs: list[Array]) -> Batch:
        """A batch from each trial's (steps, NU) inputs."""
        steps = np.array([u.shape[0] for u in inputs], dtype=np.int64)
        out = np.zeros((len(inputs), int(steps.max()), NU))
        for i, u in enumerate(inputs):
            out[i, : u.shape[0]] = u
        return cls(np.ascontiguousarray(out), steps)

    def subset(self, index: list[int]) -> Batch:
        """The trials ``index`` of this batch."""
        return Batch(np.ascontiguousarray(self.inputs[index]), self.steps[index].copy())


def simulate(
    batch: Batch, p: Array, x0: Array, sensitivities: bool = False
) -> tuple[Array, Array | None, Array | None]:
    """Replay every trial of ``batch`` from ``x0``.

    Parameters
    ----------
    p : ndarray, shape (NP,)
        Parameters in :data:`PARAMETERS` order.
    x0 : ndarray, shape (T, NX)
        Initial states ``(v, r, psi, delta)``.
    sensitivities : bool
        Also return the Jacobians.

    Returns
    -------
    X : ndarray, shape (T, S, NX)
        The state after each step (rows past a trial's steps are 0).
    dX_dp : ndarray, shape (T, S, NX, NP), or None
    dX_dx0 : ndarray, shape (T, S, NX, NX), or None
    """
    T, S, _ = batch.inputs.shape
    p = np.ascontiguousarray(p, dtype=float)
    x0 = np.ascontiguousarray(x0, dtype=float).reshape(T, NX)
    X = np.zeros((T, S, NX))
    Jp = np.zeros((T, S, NX, NP)) if sensitivities else np.zeros(1)
    Jx = np.zeros((T, S, NX, NX)) if sensitivities else np.zeros(1)
    lib = _library()
    if isinstance(lib, tuple):
        _replay_vm(lib, batch, p, x0, sensitivities, X, Jp, Jx)
    else:
        dbl = ctypes.POINTER(ctypes.c_double)
        flag = lib.ident_replay(
            T, S, batch.steps.ctypes.data_as(ctypes.POINTER(ctypes.c_longlong)),
            batch.inputs.ctypes.data_as(dbl), p.ctypes.data_as(dbl), x0.ctypes.data_as(dbl),
            int(sensitivities), X.ctypes.data_as(dbl), Jp.ctypes.data_as(dbl),
            Jx.ctypes.data_as(dbl),
        )  # fmt: skip
        if flag:
            raise RuntimeError("the identification replay failed")
    return X, (Jp if sensitivities else None), (Jx if sensitivities else None)


def _replay_vm(
    fns: tuple[ca.Function, ca.Function],
    batch: Batch,
    p: Array,
    x0: Array,
    sensitivities: bool,
    X: Array,
    Jp: Array,
    Jx: Array,
) -> None:
    """The recursion of :data:`DRIVER` on CasADi's virtual machine (no C compiler)."""
    plain, jac = fns
    for t in range(batch.inputs.shape[0]):
        x, Sx, Sp = x0[t].copy(), np.eye(NX), np.zeros((NX, NP))
        for k in range(int(batch.steps[t])):
            u = batch.inputs[t, k]
            if sensitivities:
                xn, A, B = (np.asarray(a.full()) for a in jac(x, u, p))
                Sp, Sx = B + A @ Sp, A @ Sx
                Jp[t, k], Jx[t, k] = Sp, Sx
            else:
                xn = np.asarray(plain(x, u, p).full())
            x = xn.ravel()
            X[t, k] = x
