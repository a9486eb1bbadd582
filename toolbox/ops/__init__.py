"""The operation bundles: the bottom of the design.

The plant, the divergence rule and every control law are written once against an
:class:`~toolbox.ops.numeric.Ops` bundle: :data:`~toolbox.ops.numeric.NUMPY` (batches
of candidates), :data:`~toolbox.ops.numeric.SCALAR` (one vehicle, Python floats) and
:data:`~toolbox.ops.symbolic.CASADI` (CasADi SX, for the compiled kernel and the
symbolic analysis). This package imports no other part of the toolbox.
"""
