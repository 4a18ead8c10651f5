"""``ggc.cliutil``, the former home of what the subcommands share: ``from ggc.cliutil import
write_output`` keeps working. Writing outputs is :mod:`ggc.output`; the rest is
:mod:`ggc.commands.common` and :mod:`ggc.commands.argtypes`."""

from __future__ import annotations

from ggc.output import write_output

__all__ = ["write_output"]
