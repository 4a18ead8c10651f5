"""The ggc command line: one module per subcommand, and what they share.

This layer alone parses arguments, loads inputs (through :func:`ggc.pipeline.load`), writes
outputs and turns errors into exit statuses (decided by :mod:`ggc.errorcodes`); library
packages never import it. :func:`ggc.commands.main.main` runs a command line and returns its
exit status; :mod:`ggc.commands.common` and :mod:`ggc.commands.argtypes` hold what the
subcommands share.
"""
