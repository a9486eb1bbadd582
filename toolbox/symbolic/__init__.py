"""Symbolic (CasADi) derivations of the sliding dynamics and the eq. 15 stability conditions.

:mod:`toolbox.symbolic.model` builds the plant and the sliding-variable derivatives from
:func:`toolbox.plant.model.rhs` and the law's own ``control`` on SX symbols (with the
CasADi operation bundle of :mod:`toolbox.ops.symbolic`),
:mod:`toolbox.symbolic.lyapunov` the Moreno-Osorio quadratic Lyapunov function,
:mod:`toolbox.symbolic.envelope` the operating envelope and
:mod:`toolbox.symbolic.conditions` the bound ``Phi = sup |a_dot|`` and the checks,
:mod:`toolbox.symbolic.certify` its certified upper bound, and
:mod:`toolbox.symbolic.box` / :mod:`toolbox.symbolic.box_report` the same certificate
over every plant of the ``[uncertainty]`` box.
"""
