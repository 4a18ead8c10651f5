"""Experiments described by files: :mod:`ggc.experiments.files` reads an experiment file (TOML: a
run, a sweep, an exact analysis or a grid layout, and its outputs) and executes it, as ``ggc
run`` does; the thesis's figures and every figure of the documentation ship as such files
(``experiments/``, installed as :data:`ggc.experiments.files.SHIPPED`), which ``ggc experiment
NAME`` runs by name.
"""
