"""Every diagnostic code ggc reports, with its one-line description, and the exit statuses.

A :class:`~ggc.diagnostics.Diagnostic` carries a stable kebab-case code (``... [cycle]``). Each
code is defined here once, as a named constant whose value is the code itself, so that a call
site reads ``Diagnostic(message, CYCLE, span=...)`` and ``REGISTRY[CYCLE]`` says what it means.
``docs/diagnostics.md`` lists the registry, and a test fails when a code used anywhere in ggc is
missing from it or from the documentation.

The exit status of a failed command is decided here too, from the codes alone, so that the same
mistake ends every command with the same status: :data:`EXIT_USAGE` when a diagnostic is about
the command line (its code is registered with that status), else :data:`EXIT_INPUT`.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Final

__all__ = [
    "EXIT_OK",
    "EXIT_INPUT",
    "EXIT_FAIL",
    "EXIT_USAGE",
    "EXIT_UNDECIDED",
    "EXIT_INTERNAL",
    "EXIT_INTERRUPTED",
    "ErrorCode",
    "REGISTRY",
    "SECTIONS",
    "exit_status",
]

#: The command did what was asked (for ``ggc verify``: every property holds).
EXIT_OK: Final = 0
#: The input has a mistake; located diagnostics on stderr.
EXIT_INPUT: Final = 1
#: ``ggc verify``: a property fails. The same status as a mistake in the input: either way the
#: rule set does not assemble its target.
EXIT_FAIL: Final = 1
#: The command line is wrong (an unknown option, a bad value, a limit too small for the model).
EXIT_USAGE: Final = 2
#: ``ggc verify``: the state limit stopped exploration before a verdict.
EXIT_UNDECIDED: Final = 3
#: A bug in ggc: the crash handler says so and keeps the traceback in a file.
EXIT_INTERNAL: Final = 70
#: Interrupted by the user (Ctrl-C), as shells report SIGINT.
EXIT_INTERRUPTED: Final = 130


@dataclass(frozen=True, slots=True)
class ErrorCode:
    """One diagnostic code: what it says is wrong, where it belongs, and the exit status."""

    code: str
    description: str
    section: str
    exit_status: int = EXIT_INPUT


_REGISTRY: dict[str, ErrorCode] = {}
#: The sections of docs/diagnostics.md, in order: where in ggc's work the mistake is found.
SECTIONS: Final = ("the command line", "input files", "a .gg file", "a rules.json", "rule-set invariants",
                   "outputs", "layout", "simulation", "analysis and export")


def _code(code: str, description: str, section: str, exit_status: int = EXIT_INPUT) -> str:
    if code in _REGISTRY:
        raise ValueError(f"diagnostic code {code!r} is defined twice")
    if section not in SECTIONS:
        raise ValueError(f"diagnostic code {code!r}: unknown section {section!r}")
    _REGISTRY[code] = ErrorCode(code, description, section, exit_status)
    return code


# -- the command line -------------------------------------------------------------------------
_S = "the command line"
USAGE: Final = _code("usage", "a bad option or option value; the message says what to pass instead",
                     _S, EXIT_USAGE)
TARGET_AMBIGUOUS: Final = _code("target-ambiguous", "the file defines several targets and no --target "
                                "picks one", _S, EXIT_USAGE)
UNKNOWN_TARGET: Final = _code("unknown-target", "--target names no target of the file (the message "
                              "lists them)", _S, EXIT_USAGE)
UNKNOWN_MODULE: Final = _code("unknown-module", "--orient names a module the target does not have", _S,
                              EXIT_USAGE)
BAD_ORIENTATION: Final = _code("bad-orientation", "--orient is not MODULE=D with D one of N E S W, or is "
                               "given without --rotate", _S, EXIT_USAGE)

# -- input files -----------------------------------------------------------------------------
_S = "input files"
FILE_NOT_FOUND: Final = _code("file-not-found", "an input file does not exist (or is a directory)", _S)
FILE_UNREADABLE: Final = _code("file-unreadable", "an input file exists but cannot be read", _S)
BAD_EXPERIMENT: Final = _code("bad-experiment", "an experiment file is not TOML, or one of its fields is "
                              "missing, unknown or out of range (the message names the field)", _S)
NOT_UTF8: Final = _code("not-utf8", "the file is not UTF-8 text (a bad byte or a NUL), located at the "
                        "first bad byte", _S)

# -- a .gg file -------------------------------------------------------------------------------
_S = "a .gg file"
SYNTAX: Final = _code("syntax", "the text does not follow the grammar; the message says what was found "
                      "and what was expected", _S)
EMPTY_FILE: Final = _code("empty-file", "the file holds no target (empty, only comments, or only parts)", _S)
DUPLICATE_TARGET: Final = _code("duplicate-target", "two targets share a name (both places shown)", _S)
DUPLICATE_PART: Final = _code("duplicate-part", "two parts share a name (both places shown)", _S)
UNKNOWN_PART: Final = _code("unknown-part", "a part is used but not defined", _S)
RECURSIVE_PART: Final = _code("recursive-part", "a part contains an instance of itself", _S)
DUPLICATE_INSTANCE: Final = _code("duplicate-instance", "two instances of parts share a name", _S)
PART_ARGUMENTS: Final = _code("part-arguments", "a part is given the wrong number of arguments, or none "
                              "for a parameter without a default", _S)
UNKNOWN_PARAMETER: Final = _code("unknown-parameter", "a range bound names no parameter of the "
                                 "enclosing part", _S)
BAD_RANGE: Final = _code("bad-range", "a range's low bound is above its high bound, as in s[5..2]", _S)
PORT_ON_RANGE: Final = _code("port-on-range", "a docking port is written on a range", _S)
TOO_LARGE: Final = _code("too-large", "the target has more than two million modules", _S)
NUMBER_TOO_LARGE: Final = _code("number-too-large", "a whole number has more digits than any count or "
                                "setting can use", _S)
UNKNOWN_SETTING: Final = _code("unknown-setting", "a setting other than frr, modules and start (in a "
                               "grammar block: modules and free)", _S)
DUPLICATE_SETTING: Final = _code("duplicate-setting", "a setting is given twice", _S)
BAD_SETTING: Final = _code("bad-setting", "frr is not a positive number, modules not a whole number of at "
                           "least the target's size, or start not a leaf", _S)
SETTING_IN_PART: Final = _code("setting-in-part", "a setting is written in a part; settings belong to "
                               "targets", _S)
EMPTY_TARGET: Final = _code("empty-target", "the target has no modules", _S)
ONE_MODULE: Final = _code("one-module", "the target has a single module: nothing to assemble", _S)
SELF_LOOP: Final = _code("self-loop", "an edge joins a module to itself (a -- a)", _S)
DUPLICATE_EDGE: Final = _code("duplicate-edge", "an edge is written twice (either direction)", _S)
CYCLE: Final = _code("cycle", "an edge closes a cycle; every edge of the cycle is named", _S)
DISCONNECTED: Final = _code("disconnected", "the target falls into separate parts; each is named and "
                            "located", _S)
UNKNOWN_PORT: Final = _code("unknown-port", "a docking port other than N E S W", _S)
PORT_REUSED: Final = _code("port-reused", "a port docks two edges, or sits on a middle module of a chain", _S)
TOO_MANY_NEIGHBOURS: Final = _code("too-many-neighbours", "a module has more neighbours than its four "
                                   "ports", _S)
GRAMMAR_TARGET: Final = _code("grammar-target", "a grammar block builds a target the file does not define",
                              _S)
EMPTY_GRAMMAR: Final = _code("empty-grammar", "a grammar block holds no rule", _S)
DUPLICATE_RULE: Final = _code("duplicate-rule", "two rules of a grammar block share a name (both places "
                              "shown)", _S)
RULE_KIND: Final = _code("rule-kind", "a rule whose two sides are both unconnected (a b => c d): no rule "
                         "kind makes or keeps no edge", _S)
RULE_PORT: Final = _code("rule-port", "a rule's port is not N E S W, sits on an unconnected side, or "
                         "differs between the sides of a communication rule", _S)
UNKNOWN_LABEL: Final = _code("unknown-label", "a rule needs a label that is neither the free label nor "
                             "produced by any rule of the grammar", _S)
RULE_OPTION: Final = _code("rule-option", "a rule option is given twice, a weight is not a positive "
                           "number, or options contradict each other ('<=>' or 'reverses' with "
                           "'irreversible')", _S)
UNKNOWN_RULE: Final = _code("unknown-rule", "'reverses' names no rule of the grammar", _S)
BAD_REVERSAL: Final = _code("bad-reversal", "a rule marked 'reverses R' does not exactly undo R, R is "
                            "itself a reversal, or R is reversed twice", _S)

# -- a rules.json -----------------------------------------------------------------------------
_S = "a rules.json"
BAD_JSON: Final = _code("bad-json", "the file is not JSON", _S)
BAD_FORMAT: Final = _code("bad-format", "the file is JSON but not of the expected format (ggc-rules/1, "
                          "ggc-sim/1)", _S)
BAD_RULES: Final = _code("bad-rules", "a rules.json breaks the ggc-rules/1 format, located at the "
                         "offending value", _S)

# -- rule-set invariants (ggc.rules.check). A rule set built in Python that is not well formed is
# refused with these (a rules.json is refused by its reader, located, with bad-rules); the others
# are findings: ggc verify reports them as failures of a property, or as lint.
_S = "rule-set invariants"
TARGET_NODES: Final = _code("target-nodes", "the target's module names are not distinct", _S)
TARGET_SIZE: Final = _code("target-size", "the target has fewer than two modules", _S)
TARGET_TREE: Final = _code("target-tree", "the target's edges do not form a tree", _S)
TARGET_EDGE: Final = _code("target-edge", "a target edge names a module not in the target", _S)
TARGET_PORTS: Final = _code("target-ports", "edge_ports does not list one pair per edge", _S)
TARGET_LABELS: Final = _code("target-labels", "final_labels does not list one label per module", _S)
RULE_IDS: Final = _code("rule-ids", "two rules share an id, or an id is not a positive whole number (ids "
                        "need not be contiguous or in order)", _S)
WEIGHT: Final = _code("weight", "a rule's weight is not a positive finite number", _S)
LABELS: Final = _code("labels", "a rule's labels are not non-empty strings", _S)
REVERSE_OF: Final = _code("reverse-of", "(single-irreversible) a reversal names no rule or another "
                          "reversal, or a forward rule is reversed twice", _S)
INEXACT_REVERSAL: Final = _code("inexact-reversal", "(single-irreversible) a reversal does not exactly "
                                "undo the rule it names", _S)
IRREVERSIBLE: Final = _code("irreversible", "(single-irreversible) not exactly one rule is marked "
                            "irreversible (each one is named), or it is a reversal or is reversed; (RSGP) "
                            "it is not the last", _S)
UNPRODUCED_LABEL: Final = _code("unproduced-label", "(lint) a rule needs a label that no rule produces, "
                                "so it can never apply", _S)
CONSTRUCT_COUNT: Final = _code("construct-count", "(RSGP) not |V| - 1 construction rules", _S)
SEED: Final = _code("seed", "(RSGP) the first forward rule is not the seed-forming A A => R - S", _S)
MISSING_REVERSAL: Final = _code("missing-reversal", "(RSGP) a forward rule other than the last has no "
                                "reversal", _S)
FRESH_LABELS: Final = _code("fresh-labels", "(RSGP) a label is produced twice, consumed twice or used "
                            "before it is produced", _S)

# -- outputs ----------------------------------------------------------------------------------
_S = "outputs"
OUTPUT_UNWRITABLE: Final = _code("output-unwritable", "an output's directory is missing, it is a "
                                 "directory, or permission is denied", _S)
OUTPUT_IS_INPUT: Final = _code("output-is-input", "an output path names one of the command's input "
                               "files, which writing would replace", _S, EXIT_USAGE)
GRAPHVIZ_MISSING: Final = _code("graphviz-missing", ".svg and .png drawings need Graphviz's dot program "
                                "(.dot needs nothing)", _S)

# -- layout -----------------------------------------------------------------------------------
_S = "layout"
LAYOUT_CONFLICT: Final = _code("layout-conflict", "the port annotations contradict each other on the "
                               "grid (the smallest conflicting set is shown)", _S)
LAYOUT_IMPOSSIBLE: Final = _code("layout-impossible", "no placement on the square grid exists (with a "
                                 "counting witness when one is found)", _S)
LAYOUT_TIMEOUT: Final = _code("layout-timeout", "no layout was found within --timeout; nothing is "
                              "known either way", _S)
FIRMWARE_TOO_LARGE: Final = _code("firmware-too-large", "a rule id or a state number exceeds the 16 "
                                  "bits the module controller's messages carry", _S)
LAYOUT_TOO_LARGE: Final = _code("layout-too-large", "the target has more modules than the layout "
                                "solver takes", _S)
BAD_LAYOUT_FILE: Final = _code("bad-layout-file", "a layout file is not ggc-layout/1", _S)

# -- simulation -------------------------------------------------------------------------------
_S = "simulation"
NO_EMBEDDING: Final = _code("no-embedding", "the kinematic engine finds no embedding of the target in "
                            "the square grid", _S)
PORT_CONFLICT: Final = _code("port-conflict", "the kinematic engine cannot honour the target's port "
                             "annotations on the grid", _S)
NO_PROVENANCE: Final = _code("no-provenance", "a rule does not say which target edge it builds, which the "
                             "kinematic engine needs", _S)
UNSUPPORTED_RULE: Final = _code("unsupported-rule", "a rule joins two structures, which the kinematic "
                                "engine does not move", _S)
ARENA_TOO_SMALL: Final = _code("arena-too-small", "the kinematic engine cannot place the modules in its "
                               "arena", _S)
RUN_TOO_LARGE: Final = _code("run-too-large", "a simulation would need more memory than the machine has, "
                             "or more attempts than a run can count (the message gives both)", _S,
                             EXIT_USAGE)
SWEEP_JOURNAL: Final = _code("sweep-journal", "a sweep's journal of finished trials (OUT.partial) is in the "
                             "way without --resume, belongs to another sweep, or cannot be read", _S)
DASK_MISSING: Final = _code("dask-missing", "--dask needs the 'distributed' package (the dask extra)", _S)
DASK_UNREACHABLE: Final = _code("dask-unreachable", "no Dask scheduler answers at the --dask address", _S)
NO_C_COMPILER: Final = _code("no-c-compiler", "the kinematic engine runs the compiled module controller and "
                             "no C compiler (cc, gcc, clang) is on PATH (install one, or use the engine "
                             "kinematic-reference)", _S)
CONTROLLER_BUILD: Final = _code("controller-build", "the module controller of the kinematic engine cannot be "
                                "compiled or loaded", _S)
FIRMWARE_MISMATCH: Final = _code("firmware-mismatch", "--firmware DIR holds no firmware folder, or one "
                                 "whose tables (firmware.json) are another rule set's than the input's "
                                 "(write it again with ggc firmware FILE -o DIR)", _S)
BAD_COMPILER: Final = _code("bad-compiler", "CC names no working C compiler, which the thesis and ssa "
                            "engines' C kernel and the kinematic engine's controller and world are "
                            "built with (fix or unset CC)", _S, EXIT_USAGE)

# -- analysis and export ----------------------------------------------------------------------
_S = "analysis and export"
TOO_MANY_SPECIES: Final = _code("too-many-species", "the counter abstraction has more species than "
                                "--max-species", _S, EXIT_USAGE)
STATE_LIMIT: Final = _code("state-limit", "the reachable chain has more states than the limit allows",
                           _S, EXIT_USAGE)
SOLVER_FAILED: Final = _code("solver-failed", "the linear solver of ggc analyze failed on the chain", _S)
del _S

#: Every code, in the order of docs/diagnostics.md.
REGISTRY: Final[Mapping[str, ErrorCode]] = dict(_REGISTRY)


def exit_status(codes: Iterable[str]) -> int:
    """The exit status of a command that stopped on diagnostics with these codes:
    :data:`EXIT_USAGE` if any of them is about the command line, else :data:`EXIT_INPUT`.
    (A wrong command line makes the rest moot: fix it first.)"""
    for code in codes:
        entry = REGISTRY.get(code)
        if entry is not None and entry.exit_status == EXIT_USAGE:
            return EXIT_USAGE
    return EXIT_INPUT
