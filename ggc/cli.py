"""``ggc.cli``, the command line's former module: ``from ggc.cli import main`` and ``python -m
ggc.cli`` keep working. The command line is :mod:`ggc.commands`."""

from __future__ import annotations

from ggc.commands.main import entry, main

__all__ = ["main", "entry"]

if __name__ == "__main__":  # pragma: no cover
    entry()
