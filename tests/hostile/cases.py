"""The hostile-input cases, generated: every subcommand (and the pre-commit hook) against every
class of bad or extreme input. Nothing here is a list of known bugs: the cases are derived from
the command-line parser itself (every option that takes a value gets every hostile value) and
from classes of bad input files, bad paths and bad outputs, so that a new option or subcommand
is covered the day it is added.

Each case is a command line, the files it needs, and the class it belongs to; what a case must
end in is the same for all (see :mod:`tests.hostile.runner`).
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

from ggc.commands.main import build_parser

ROOT = Path(__file__).resolve().parent.parent.parent
GRAMMARS = ROOT / "grammars"
#: The base input: a small grammar, so that every accepted case is quick.
BASE_GG = GRAMMARS / "snake5.gg"
BIG = "9" * 5000

#: A placeholder in a case's argv for the (written) input file, and for its working folder.
INPUT = "{input}"
HERE = "{here}"


@dataclass(frozen=True, slots=True)
class Case:
    """One hostile command line. ``files`` are written into the case's working folder before it
    runs (name → bytes; a value of None makes a FIFO there); ``argv`` may name them."""

    klass: str
    name: str
    argv: tuple[str, ...]
    files: tuple[tuple[str, bytes | None], ...] = field(default=())
    hook: bool = False  #: run ``python -m ggc.commands.hook`` instead of ``ggc``

    @property
    def ident(self) -> str:
        return f"{self.klass}: {self.name}"


#: A cheap, successful command line for each subcommand on the base input; cases vary one thing.
def _bases(gg: str) -> dict[str, list[str]]:
    return {
        "compile": ["compile", gg, "-o", "out.json", "-q"],
        "draw": ["draw", gg, "-o", "out.dot"],
        "verify": ["verify", gg],
        "simulate": ["simulate", gg, "--trials", "2", "-o", "sim.json", "-q"],
        "sweep": ["sweep", gg, "--frr", "6", "--trials", "1", "--out", "sweep.csv"],
        "experiment": ["experiment", "fig5.2", "--trials", "1", "--out-dir", "."],
        "export": ["export", gg, "--bngl"],
        "layout": ["layout", gg, "-q"],
        "firmware": ["firmware", gg, "-o", "fw", "-q"],
        "analyze": ["analyze", gg, "--curve-points", "11"],
        "plot": ["plot", f"{HERE}/res.json", "--out", "p.png"],
        "run": ["run", f"{HERE}/exp.toml", "--out-dir", "."],
    }


#: An experiment file for ``ggc run``'s base command line (it reads the case's in.gg).
EXPERIMENT = b"""[experiment]
name = "hostile"
kind = "run"

[input]
file = "in.gg"

[simulation]
engine = "thesis"
modules = 5
trials = 2
seed = 1

[output]
results = "r.json"
"""


def _results_json() -> bytes:
    """A ggc-sim/1 results file of the base grammar, for ``ggc plot``'s base command line."""
    import io
    import tempfile
    from contextlib import redirect_stderr, redirect_stdout

    from ggc.commands.main import main

    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / "res.json"
        with redirect_stdout(io.StringIO()), redirect_stderr(io.StringIO()):
            assert main(["simulate", str(BASE_GG), "--trials", "2", "-o", str(out), "-q"]) == 0
        return out.read_bytes()


#: Values every option that takes one is given. Each is either a valid value or a mistake the
#: command must refuse clearly; none may crash, hang or allocate without bound.
HOSTILE_VALUES: dict[str, str] = {
    "negative": "-1",
    "zero": "0",
    "10^9": "1000000000",
    "10^300": "1e300",
    "nan": "nan",
    "inf": "inf",
    "5,000 digits": BIG,
    "not a number": "abc",
    "empty": "",
    "non-ASCII": "\u00e9\u2603",
}


def _subparsers() -> dict[str, argparse.ArgumentParser]:
    for action in build_parser()._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    raise AssertionError("ggc's parser has no subcommands")


def _options(parser: argparse.ArgumentParser) -> Iterator[tuple[str, argparse.Action]]:
    for action in parser._actions:
        if action.option_strings and action.nargs != 0 and not isinstance(
                action, (argparse._HelpAction, argparse._VersionAction)):
            yield max(action.option_strings, key=len), action


def _with_option(base: list[str], option: str, value: str) -> list[str]:
    """``base`` with ``option`` set to ``value`` (replacing the base's own value)."""
    argv = list(base)
    if option in argv:
        i = argv.index(option)
        return [*argv[:i + 1], value, *argv[i + 2:]]
    short = {"--out": "-o", "--output": "-o"}.get(option)
    if short is not None and short in argv:
        i = argv.index(short)
        return [*argv[:i], option, value, *argv[i + 2:]]
    return [*argv, option, value]


def option_values() -> Iterator[Case]:
    """Every option of every subcommand that takes a value, with every hostile value."""
    bases = _bases(INPUT)
    for option, _action in _options(build_parser()):  # ggc's own options, before the subcommand
        for what, value in HOSTILE_VALUES.items():
            yield Case("option values", f"ggc {option} {what}", (option, value, *bases["simulate"]),
                       files=(("in.gg", BASE_GG.read_bytes()),))
    for command, parser in _subparsers().items():
        for option, action in _options(parser):
            values = dict(HOSTILE_VALUES)
            if action.choices is not None:
                values["not a choice"] = "bogus"
            for what, value in values.items():
                yield Case("option values", f"{command} {option} {what}",
                           tuple(_with_option(bases[command], option, value)),
                           files=(("in.gg", BASE_GG.read_bytes()),))


def _rules_json() -> dict[str, object]:
    """A valid rules.json of the base grammar, compiled once."""
    import io
    import tempfile
    from contextlib import redirect_stderr, redirect_stdout

    from ggc.commands.main import main

    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / "r.json"
        with redirect_stdout(io.StringIO()), redirect_stderr(io.StringIO()):
            assert main(["compile", str(BASE_GG), "-o", str(out), "-q"]) == 0
        return dict(json.loads(out.read_text(encoding="utf-8")))


def _edited(doc: dict[str, object], edit: Callable[[dict], None]) -> bytes:
    copy = json.loads(json.dumps(doc))
    edit(copy)
    return json.dumps(copy).encode()


def _set(path: tuple[object, ...], value: object) -> Callable[[dict], None]:
    def edit(doc: dict) -> None:
        node = doc
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = value
    return edit


def _del(path: tuple[object, ...]) -> Callable[[dict], None]:
    def edit(doc: dict) -> None:
        node = doc
        for key in path[:-1]:
            node = node[key]
        del node[path[-1]]
    return edit


def bad_gg() -> dict[str, bytes]:
    """.gg files with one mistake each, and extreme ones."""
    good = BASE_GG.read_bytes()
    cycle = "target t {\n" + "".join(f"  m{i % 500} -- m{(i * 7 + 1) % 500}\n" for i in range(20_000)) + "}\n"
    return {
        "empty": b"",
        "only a comment": b"# nothing here\n",
        "NUL bytes": b"target t {\0 a -- b }\n",
        "invalid UTF-8": b"target t { \xff\xfe -- b }\n",
        "byte-order mark": b"\xef\xbb\xbf" + good,
        "truncated": good[: len(good) // 2],
        "syntax error": b"target t { a -- }\n",
        "self-loop": b"target t { a -- a }\n",
        "cycle": b"target t { a -- b\n b -- c\n c -- a }\n",
        "two parents": b"target t { a -- b\n c -- b\n a -- c }\n",
        "duplicate target": b"target t { a -- b }\ntarget t { c -- d }\n",
        "unknown setting": b"target t { colour = 3\n a -- b }\n",
        "5,000-digit setting": f"target t {{ frr = {BIG}\n a -- b }}\n".encode(),
        "frr 1e308": b"target t { frr = 1e308\n a -- b }\n",
        "negative frr": b"target t { frr = -6\n a -- b }\n",
        "30-digit range": ("target t { s[1..%s] }\n" % ("9" * 30)).encode(),
        "range of 10^7": b"target t { s[1..10000000] }\n",
        "parts nested 2,000 deep": ("target t { " + "a -- (" * 2000 + "b" + ")" * 2000 + " }\n").encode(),
        "one line of 1 MB": b"target t { a -- b } #" + b"x" * 1_000_000 + b"\n",
        "20,000 edges full of cycles": cycle.encode(),
        "binary garbage": bytes(range(256)) * 64,
        "a JSON file named .gg": json.dumps({"format": "ggc-rules/1"}).encode(),
    }


def bad_json(doc: dict[str, object]) -> dict[str, bytes]:
    """rules.json files with one mistake each, and extreme ones."""
    text = json.dumps(doc).encode()
    rules = doc["rules"]
    assert isinstance(rules, list)
    return {
        "empty": b"",
        "null": b"null",
        "a list": b"[]",
        "truncated": text[: len(text) // 2],
        "trailing garbage": text + b" }",
        "NaN literal": text.replace(b'"frr": 6', b'"frr": NaN', 1),
        "nested 100,000 deep": b"[" * 100_000 + b"]" * 100_000,
        "5,000-digit number": text.replace(b'"frr": 6', f'"frr": {BIG}'.encode(), 1),
        "wrong format": _edited(doc, _set(("format",), "ggc-rules/9")),
        "no rules": _edited(doc, _set(("rules",), [])),
        "rules not a list": _edited(doc, _set(("rules",), {"a": 1})),
        "a rule removed": _edited(doc, _del(("rules", 3))),
        "ids out of order": _edited(doc, lambda d: d["rules"].reverse()),
        "duplicate id": _edited(doc, _set(("rules", 1, "id"), rules[0]["id"])),  # type: ignore[index]
        "id 2^40": _edited(doc, _set(("rules", 0, "id"), 2**40)),
        "weight 1e308": _edited(doc, _set(("rules", 0, "weight"), 1e308)),
        "weight negative": _edited(doc, _set(("rules", 0, "weight"), -1)),
        "weight a string": _edited(doc, _set(("rules", 0, "weight"), "six")),
        "frr 10^30": _edited(doc, _set(("frr",), 10**30)),
        "target edge a list": _edited(doc, lambda d: d["target"]["edges"].__setitem__(0, [["x"], "y"])),
        "target edge an object": _edited(doc, lambda d: d["target"]["edges"].__setitem__(0, {"x": 1})),
        "target with a cycle": _edited(doc, lambda d: d["target"]["edges"].append(
            [d["target"]["edges"][-1][1], d["target"]["edges"][0][0]])),
        "target missing an edge": _edited(doc, lambda d: (d["target"]["edges"].pop(),
                                                          d["target"].pop("edge_ports", None))),
        "unknown label in a rule": _edited(doc, _set(("rules", 0, "lhs", 0), "zzz")),
        "label 10,000 characters": _edited(doc, _set(("rules", 0, "lhs", 0), "x" * 10_000)),
        "binary garbage": bytes(range(256)) * 64,
    }


def _experiment_with(table: str, line: str) -> bytes:
    """The base experiment file with ``line`` added to ``[table]`` (a new table if it has none)."""
    text = EXPERIMENT.decode()
    head = f"[{table}]\n"
    if head in text:
        return text.replace(head, head + line + "\n", 1).encode()
    return (text + "\n" + head + line + "\n").encode()


def bad_experiments() -> dict[str, bytes]:
    """Experiment files for ``ggc run`` with one mistake each, and extreme ones: wrong types,
    unknown keys, a missing or unreadable input, huge grids and counts, bad output paths."""
    text = EXPERIMENT.decode()
    sweep = text.replace('kind = "run"', 'kind = "sweep"')
    return {
        "empty": b"",
        "not TOML": b"[experiment\nkind = run\n",
        "NUL bytes": EXPERIMENT.replace(b"hostile", b"host\0ile"),
        "binary garbage": bytes(range(256)) * 64,
        "kind unknown": text.replace('kind = "run"', 'kind = "marathon"').encode(),
        "kind a number": text.replace('kind = "run"', "kind = 1").encode(),
        "trials a string": text.replace("trials = 2", 'trials = "two"').encode(),
        "seed a float": text.replace("seed = 1", "seed = 1.5").encode(),
        "seed 2^70": text.replace("seed = 1", f"seed = {2**70}").encode(),
        "seed negative": text.replace("seed = 1", "seed = -1").encode(),
        "trials 10^9": text.replace("trials = 2", "trials = 1000000000").encode(),
        "modules 10^9": text.replace("modules = 5", "modules = 1000000000").encode(),
        "max_time 1e300": _experiment_with("simulation", "max_time = 1e300"),
        "max_time nan": _experiment_with("simulation", "max_time = nan"),
        "max_time inf": _experiment_with("simulation", "max_time = inf"),
        "sample_cap 10^12": _experiment_with("simulation", "sample_cap = 1000000000000"),
        "engine unknown": text.replace('engine = "thesis"', 'engine = "warp"').encode(),
        "asa msi a string": _experiment_with("asa", 'msi = "often"'),
        "asa mpp 2": _experiment_with("asa", "mpp = 2.0"),
        "misspelt field": _experiment_with("simulation", "trails = 3"),
        "unknown table": _experiment_with("colour", "red = 1"),
        "kinematic field unknown": text.replace('engine = "thesis"', 'engine = "kinematic"').encode()
        + b"\n[kinematic]\ncolour = 3\n",
        "kinematic table for thesis": _experiment_with("kinematic", "arena = 10.0"),
        "kinematic arena negative": text.replace('engine = "thesis"', 'engine = "kinematic"').encode()
        + b"\n[kinematic]\narena = -1.0\n",
        "no input table": text.replace('[input]\nfile = "in.gg"\n', "").encode(),
        "input missing": text.replace('file = "in.gg"', 'file = "missing.gg"').encode(),
        "input a folder": text.replace('file = "in.gg"', 'file = "."').encode(),
        "input /dev/zero": text.replace('file = "in.gg"', 'file = "/dev/zero"').encode(),
        "input empty path": text.replace('file = "in.gg"', 'file = ""').encode(),
        "input a number": text.replace('file = "in.gg"', "file = 5").encode(),
        "no output table": text.replace('[output]\nresults = "r.json"\n', "").encode(),
        "results in a missing folder": text.replace('results = "r.json"', 'results = "no/such/r.json"').encode(),
        "results /dev/full": text.replace('results = "r.json"', 'results = "/dev/full"').encode(),
        "results the input": text.replace('results = "r.json"', 'results = "in.gg"').encode(),
        "results empty": text.replace('results = "r.json"', 'results = ""').encode(),
        "results inside /proc": text.replace('results = "r.json"', 'results = "/proc/ggc-out"').encode(),
        "plot .bmp": _experiment_with("output", 'plot = "p.bmp"'),
        "dpi 10^9": _experiment_with("output", 'plot = "p.png"\ndpi = 1000000000'),
        "bins 10^9": _experiment_with("output", 'plot = "p.png"\nfigure = "histogram"\nbins = 1000000000'),
        "figure unknown": _experiment_with("output", 'figure = "pie"'),
        "sweep without a grid": sweep.encode(),
        "grid not lists": sweep.encode() + b"\n[grid]\nfrr = 6\n",
        "grid empty list": sweep.encode() + b"\n[grid]\nfrr = []\n",
        "grid of 10^9 points": sweep.encode() + (
            f"\n[grid]\nfrr = {list(range(1, 1001))}\nmsi = {list(range(1, 1001))}\n"
            f"mpp = {[i / 1000 for i in range(1, 1001)]}\n").encode(),
        "grid of 10^5 values": sweep.encode() + f"\n[grid]\nfrr = {list(range(1, 100_001))}\n".encode(),
        "grid frr 1e308": sweep.encode() + b"\n[grid]\nfrr = [1e308]\n",
        "grid unknown key": sweep.encode() + b"\n[grid]\ncolour = [1]\n",
    }


def experiment_files() -> Iterator[Case]:
    """``ggc run`` with every bad experiment file (it reads the case's in.gg, the base grammar)."""
    base = _bases(INPUT)["run"]
    for what, data in bad_experiments().items():
        yield Case("bad experiment files", f"run {what}", tuple(base),
                   files=(("exp.toml", data), ("in.gg", BASE_GG.read_bytes())))


def _input_commands() -> dict[str, list[str]]:
    return {k: v for k, v in _bases(INPUT).items() if INPUT in v}


def input_files() -> Iterator[Case]:
    """Every subcommand that reads a grammar or a rule set, with every bad file."""
    doc = _rules_json()
    for command, base in _input_commands().items():
        for what, data in bad_gg().items():
            yield Case("bad .gg files", f"{command} {what}", tuple(base), files=(("in.gg", data),))
        for what, data in bad_json(doc).items():
            yield Case("bad rules.json files", f"{command} {what}", tuple(base),
                       files=(("in.json", data),))
    for what, data in bad_gg().items():
        yield Case("bad .gg files", f"hook {what}", (INPUT,), files=(("in.gg", data),), hook=True)


def special_paths() -> Iterator[Case]:
    """Inputs that are not regular files: missing, a folder, devices, a FIFO."""
    paths: dict[str, tuple[str, tuple[tuple[str, bytes | None], ...]]] = {
        "missing file": (f"{HERE}/missing.gg", ()),
        "a folder": (HERE, ()),
        "/dev/null": ("/dev/null", ()),
        "/dev/zero": ("/dev/zero", ()),
        "a FIFO": (f"{HERE}/pipe.gg", (("pipe.gg", None),)),
        "no extension": (f"{HERE}/in", (("in", BASE_GG.read_bytes()),)),
        "unknown extension": (f"{HERE}/in.txt", (("in.txt", BASE_GG.read_bytes()),)),
    }
    for command, base in _input_commands().items():
        for what, (path, files) in paths.items():
            yield Case("special input paths", f"{command} {what}",
                       tuple(path if a == INPUT else a for a in base), files=files)
    for what, (path, files) in paths.items():
        yield Case("special input paths", f"hook {what}", (path,), files=files, hook=True)


def output_paths() -> Iterator[Case]:
    """Every option that names an output, pointed at places that cannot take it."""
    targets = {
        "missing folder": f"{HERE}/no/such/dir/out",
        "an existing folder": HERE,
        "a path ending in /": f"{HERE}/new/",
        "/dev/full": "/dev/full",
        "under a regular file": f"{HERE}/in.gg/out",
        "the input itself": INPUT,
        "inside /proc": "/proc/ggc-out",
    }
    bases = _bases(INPUT)
    outputs = {"-o", "--out", "--output", "--out-dir", "--plot", "--trace-dot", "--animate", "--junit",
               "--json", "--draw", "--dot"}
    for command, parser in _subparsers().items():
        for option, action in _options(parser):
            if not set(action.option_strings) & outputs:
                continue
            for what, value in targets.items():
                yield Case("output paths", f"{command} {option} {what}",
                           tuple(_with_option(bases[command], option, value)),
                           files=(("in.gg", BASE_GG.read_bytes()),))


def command_lines() -> Iterator[Case]:
    """Malformed command lines: unknown subcommands and options, missing arguments, repeats."""
    lines = {
        "nothing": [],
        "unknown subcommand": ["frobnicate"],
        "only an option": ["--frr", "6"],
    }
    for what, argv in lines.items():
        yield Case("command lines", what, tuple(argv))
    for command, base in _bases(INPUT).items():
        yield Case("command lines", f"{command} with no arguments", (command,))
        yield Case("command lines", f"{command} unknown option", (*base, "--no-such-option"),
                   files=(("in.gg", BASE_GG.read_bytes()),))
        yield Case("command lines", f"{command} two inputs", (*base, INPUT),
                   files=(("in.gg", BASE_GG.read_bytes()),))
    yield Case("command lines", "hook unknown option", ("--no-such-option",), hook=True)


#: Subcommands whose cost is linear in the size of the target, given a large valid target.
LARGE_COMMANDS = ("compile", "draw")


def large_inputs() -> Iterator[Case]:
    """Valid but large targets for the subcommands whose work grows linearly with the target:
    they must finish within the time bound."""
    chain = "target t {\n" + "".join(f"  m{i} -- m{i + 1}\n" for i in range(20_000)) + "}\n"
    comb = "target t {\n" + "".join(f"  s{i} -- s{i + 1}\n  s{i} -- l{i}\n" for i in range(10_000)) + "}\n"
    ranged = "target t { s[1..100000] }\n"
    bases = _bases(INPUT)
    for command in LARGE_COMMANDS:
        for what, text in (("20,000-edge chain", chain), ("comb of 20,000 edges", comb),
                           ("100,000-module range", ranged)):
            yield Case("large inputs", f"{command} {what}", tuple(bases[command]),
                       files=(("in.gg", text.encode()),))


def all_cases() -> list[Case]:
    """Every case, in a fixed order; identities are unique."""
    cases = [*option_values(), *input_files(), *special_paths(), *output_paths(), *command_lines(),
             *large_inputs(), *experiment_files()]
    # An input named in.gg carries the base grammar unless the case writes its own; rules.json
    # cases read in.json.
    support = {"res.json": _results_json(), "exp.toml": EXPERIMENT, "in.gg": BASE_GG.read_bytes()}
    fixed = []
    for case in cases:
        # What a base command line reads besides the input: written unless the case brings its own.
        extra = tuple((name, data) for name, data in support.items()
                      if name != "in.gg" and any(name in a for a in case.argv)
                      and name not in dict(case.files))
        if extra and "in.gg" not in dict(case.files) and "exp.toml" in dict(extra):
            extra += (("in.gg", support["in.gg"]),)
        case = Case(case.klass, case.name, case.argv, case.files + extra, case.hook)
        names = dict(case.files)
        inp = "in.json" if "in.json" in names else "in.gg"
        argv = tuple(a.replace(INPUT, f"{HERE}/{inp}") for a in case.argv)
        fixed.append(Case(case.klass, case.name, argv, case.files, case.hook))
    idents = [c.ident for c in fixed]
    assert len(idents) == len(set(idents)), "duplicate hostile case names"
    return fixed
