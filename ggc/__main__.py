"""``python -m ggc``: the ``ggc`` command, for environments where the console script is not on
``PATH`` (a virtualenv that is not activated, ``python -m`` in scripts and notebooks)."""

from ggc.commands.main import entry

if __name__ == "__main__":
    entry()
