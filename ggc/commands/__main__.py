"""``python -m ggc.commands``: the ``ggc`` command without its console script."""

from ggc.commands.main import entry

entry()
