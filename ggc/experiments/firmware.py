"""The firmware the ``kinematic`` engine runs: the files ``ggc firmware`` writes for a rule set
(with the docking ports of the target's grid layout, the command's default settings), and
:func:`install`, which makes the engine use them (:func:`ggc.sim.kinematic.engine.set_firmware_source`).

The simulator does not import the emitters (docs/architecture.md): this layer, which may, hands
them to it. The commands that simulate install it; so does :func:`ggc.experiments.files.execute`.
"""

from __future__ import annotations

from ggc.rules.ir import RuleSet

__all__ = ["firmware_files", "install"]


def firmware_files(ruleset: RuleSet) -> dict[str, str]:
    """The C99 sources and headers and firmware.json of ``ruleset``'s module controller, with
    the ports of the target's grid layout found with ``ggc firmware``'s default settings: the
    files ``ggc firmware RULES -o DIR`` writes (without layout.json and size.txt). GgcError as
    ``ggc firmware`` (the layout's errors, ``firmware-too-large``)."""
    from ggc.emit import firmware
    from ggc.layout.model import DEFAULT_OPTIMISE_TIME, DEFAULT_TIMEOUT
    from ggc.pipeline import LayoutSettings, lay_out, layout_problem

    settings = LayoutSettings(DEFAULT_TIMEOUT, DEFAULT_OPTIMISE_TIME)
    layout = lay_out(layout_problem(ruleset.target.name, ruleset, settings), settings)
    files = firmware.convert(firmware.build_tables(ruleset, layout, None))
    files.pop("size.txt", None)
    return files


def install() -> None:
    """Make the ``kinematic`` engine of this process (and of the worker processes it starts)
    run the controller of :func:`firmware_files`."""
    from ggc.sim.kinematic.engine import set_firmware_source

    set_firmware_source(firmware_files)
