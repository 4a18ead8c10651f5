"""The component types the verifier runs on, under the name ``Model``: they are the shared
:class:`ggc.model.types.ComponentTypes`."""

from __future__ import annotations

from ggc.model.types import ComponentTypes as Model

__all__ = ["Model"]
