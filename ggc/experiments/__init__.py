"""The thesis's experiments as runs that write their files: each figure of Chapter 5 is one
function that simulates, writes its data (ggc-sim/1 results through :mod:`ggc.emit.sim_results`,
tidy sweep CSV) and its figure into an output folder, and returns a summary.
:data:`ggc.experiments.thesis.EXPERIMENTS` is the table ``ggc experiment`` runs: the well-mixed
figures (:mod:`~ggc.experiments.thesis`) and the kinematic engine's
(:mod:`~ggc.experiments.kinematic`).
"""
