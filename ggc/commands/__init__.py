"""The ggc command line: one module per subcommand, and what they share.

This layer alone parses arguments, loads inputs (through :func:`ggc.pipeline.load`), writes
outputs and turns errors into exit statuses (decided by :mod:`ggc.errorcodes`); library
packages never import it. :func:`main` runs a command line and returns its exit status.
"""

from ggc.commands.main import entry, main

__all__ = ["main", "entry"]
