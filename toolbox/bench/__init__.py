"""Benchmarks and synthetic recordings: above the library, below the command line.

``sosmc bench`` and ``experiments/bench_*.py`` measure the simulator
(:mod:`~toolbox.bench.simulator`, the hand-written bound :mod:`~toolbox.bench.bound`)
and the run recording (:mod:`~toolbox.bench.recording`, on the synthetic runs of
:mod:`~toolbox.bench.synthetic`, which tests use too). The library never imports
this package.
"""
