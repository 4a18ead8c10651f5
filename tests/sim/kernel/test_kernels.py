"""The kernel sub-package: the C kernel builds, the state and the C struct agree, the generator
gives its reference values, and the modules import one way only. (The two kernels against each
other: test_parity.py.)"""

from __future__ import annotations

import ast
import re
from pathlib import Path

from ggc.sim.kernel import RC_BUFFER, KernelState, load
from ggc.sim.kernel.native import kernel_source
from ggc.sim.kernel.rng import next_double, next_u64, seed_rng
from ggc.sim.kernel.state import FIELDS, GROUP, RC_CHECK, RC_STOP
from ggc.sim.model import build_model
from tests.sim.helpers import grammar

KERNEL_DIR = Path(kernel_source()).parent
_C_TYPES = {"int64_t": "i64", "double": "f64", "int32_t": "i32"}


def test_the_c_kernel_is_built_here() -> None:
    # gcc is on every machine of this project's kind; the speed goals depend on it.
    assert load() is not None


def _c_struct_fields() -> list[tuple[str, str]]:
    src = kernel_source().read_text()
    body = src[src.index("typedef struct {") + len("typedef struct {"): src.index("} State;")]
    body = re.sub(r"/\*.*?\*/", "", body, flags=re.S)
    out = []
    for decl in filter(None, (d.strip() for d in body.split(";"))):
        ctype, names = decl.split(None, 1)
        for name in (x.strip() for x in names.split(",")):
            if ctype == "uint64_t" and name == "rng[4]":
                out.append(("rng", "rng"))
            elif name.startswith("*"):
                out.append((name[1:], "*" + _C_TYPES[ctype]))
            else:
                out.append((name, _C_TYPES[ctype]))
    return out


def test_the_state_fields_are_the_c_struct_field_for_field() -> None:
    assert list(FIELDS) == _c_struct_fields()


def test_return_codes_and_group_size_are_those_of_the_c_source() -> None:
    src = kernel_source().read_text()
    defines = dict(re.findall(r"^#define (\w+) (\d+)$", src, flags=re.M))
    assert (RC_STOP, RC_CHECK, RC_BUFFER, GROUP) == tuple(
        int(defines[k]) for k in ("RC_STOP", "RC_CHECK", "RC_BUFFER", "GROUP"))


def test_rng_matches_reference_values() -> None:
    # splitmix64(0) first output, the published reference value.
    assert seed_rng(0)[0] == 0xE220A8397B1DCDAF
    r = [1, 2, 3, 4]
    assert next_u64(r) == 11520  # xoshiro256** reference: rotl(2*5, 7) * 9
    assert r == [7, 0, 262146, 211106232532992]  # the state after one step, by hand
    assert 0.0 <= next_double(seed_rng(5)) < 1.0


def test_the_state_draws_from_its_own_generator() -> None:
    st = KernelState(build_model(grammar("snake5")), 4, 9)
    r = seed_rng(9)
    assert [st.next_double() for _ in range(5)] == [next_double(r) for _ in range(5)]
    assert st.rng == r


def _ggc_imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("ggc"):
            out.add(node.module)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name.startswith("ggc"))
    return out


def test_the_kernel_modules_import_one_way() -> None:
    # rng <- state <- pykernel, native; none of them knows the engines, ASA or results. (native
    # raises the user's error for a bad CC, hence ggc's diagnostics.)
    allowed = {
        "rng": set(),
        "state": {"ggc.sim.kernel.rng", "ggc.sim.model"},
        "pykernel": {"ggc.sim.kernel.rng", "ggc.sim.kernel.state"},
        "native": {"ggc.sim.kernel.state", "ggc.diagnostics", "ggc.errorcodes"},
        "__init__": {"ggc.sim.kernel.native", "ggc.sim.kernel.state"},
    }
    found = {p.stem: _ggc_imports(p) for p in KERNEL_DIR.glob("*.py")}
    assert set(found) == set(allowed)
    for name, imports in found.items():
        assert imports <= allowed[name], (name, imports - allowed[name])
