"""emit.verify_dot: one Graphviz file per failing property with a trace, none for a pass."""

from __future__ import annotations

from ggc.emit import verify_dot
from tests.emit.verify_reports import star_reports


def test_one_file_per_failing_traced_property() -> None:
    passing, failing = star_reports()
    assert verify_dot.convert(passing) == {}
    files = verify_dot.convert(failing)
    assert sorted(files) == ["N9-completion.dot", "N9-reversibility.dot", "N9-single-irreversible.dot"]
    for name, text in files.items():
        assert text.lstrip().startswith(("digraph", "graph")) and text.rstrip().endswith("}"), name
