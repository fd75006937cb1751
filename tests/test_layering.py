"""The physics core never imports rclpy, rerun or mcap (../shared/STYLE.md §1)."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CORE = ROOT / "ros_ws/src/vtwin"

BLOCKER = r"""
import sys, importlib.abc, pkgutil
BLOCKED = ("rclpy", "rerun", "mcap", "mcap_ros2", "rosbags")
class Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in BLOCKED:
            raise ImportError(f"core imported {name}")
sys.meta_path.insert(0, Block())
sys.path.insert(0, %r)
import vtwin
for m in pkgutil.walk_packages(vtwin.__path__, "vtwin."):
    __import__(m.name)
print("ok", len(list(pkgutil.walk_packages(vtwin.__path__, "vtwin."))))
"""


def test_core_imports_without_ros_or_viewer():
    res = subprocess.run([sys.executable, "-c", BLOCKER % str(CORE)], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    n = int(res.stdout.split()[1])
    assert n >= 10, f"only {n} core modules found: the walk did not see the package"


def test_blocker_really_blocks():
    """The check above must be able to fail: importing rclpy under the blocker raises."""
    code = BLOCKER.replace("import vtwin", "import rclpy") % str(CORE)
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert res.returncode != 0 and "core imported rclpy" in res.stderr


# ----------------------------------------------------------------------------- layers (issue 15)
# Every import counts, function-local ones included (they are how a cycle hides: nothing fails at run
# time).  Packages, bottom to top: the core, the simulator/recorder/viewer adapters, the monitor node,
# the command line.  Core modules, bottom to top (docs/architecture.md); a module may import its own
# layer and the layers below, never one above.
import ast  # noqa: E402
import functools  # noqa: E402
import re  # noqa: E402

PACKAGES = ("vtwin", "vtwin_recording", "vessel_sim", "motion_monitor", "vtwin_viewer", "vtwin_bringup")
# the core's layers are its subpackages, bottom to top; at the top of the package only its __init__ (base)
# and the command line (above every layer)
CORE_LAYERS = ("base", "signals", "hydro", "dynamics", "ops", "diagnosis", "pages", "cli")
TOP_LEVEL = {"vtwin": "base", "vtwin.cli": "cli"}


def _modules(pkg: str) -> dict:
    base = ROOT / "ros_ws/src" / pkg
    out = {}
    for f in sorted((base / pkg).rglob("*.py")):
        parts = f.relative_to(base).with_suffix("").parts
        out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = f
    return out


@functools.lru_cache(maxsize=1)
def _tree_edges() -> dict:
    return _import_edges()


def import_edges() -> dict:
    """{module: {imported project module: first line}} over every import statement of the six packages (parsed
    once per test session: the tree does not change while the tests run; a copy, so a test may not alter it)."""
    return {m: dict(t) for m, t in _tree_edges().items()}


def _import_edges() -> dict:
    mods = {}
    for p in PACKAGES:
        mods.update(_modules(p))
    edges = {}
    for m, f in mods.items():
        is_pkg = f.name == "__init__.py"
        for n in ast.walk(ast.parse(f.read_text())):
            if isinstance(n, ast.ImportFrom):
                if n.level:
                    base = m.split(".")[: len(m.split(".")) - n.level + int(is_pkg)]
                    target = ".".join(base + ([n.module] if n.module else []))
                else:
                    target = n.module or ""
                names = [f"{target}.{a.name}" for a in n.names] + [target]
            elif isinstance(n, ast.Import):
                names = [a.name for a in n.names]
            else:
                continue
            for t in names:
                while t and t not in mods:
                    t = t.rpartition(".")[0]
                if t and t != m:
                    edges.setdefault(m, {}).setdefault(t, n.lineno)
    return edges


def core_layer_of(module: str) -> str | None:
    """The layer of a core module: its subpackage (vtwin.<layer>.<module>), or TOP_LEVEL's entry."""
    if module in TOP_LEVEL:
        return TOP_LEVEL[module]
    parts = module.split(".")
    return parts[1] if len(parts) >= 2 and parts[0] == "vtwin" and parts[1] in CORE_LAYERS[:-1] else None


def _core_layer() -> dict:
    return {m: CORE_LAYERS.index(core_layer_of(m)) for m in _modules("vtwin") if core_layer_of(m)}


def layer_violations(edges: dict) -> list:
    bad = []
    for a, tgts in edges.items():
        for b, line in tgts.items():
            pa, pb = PACKAGES.index(a.split(".")[0]), PACKAGES.index(b.split(".")[0])
            if pb > pa:
                bad.append(f"{a}:{line} imports {b}: package {PACKAGES[pb]} is above {PACKAGES[pa]}")
            elif pa == pb == 0:
                la, lb = core_layer_of(a), core_layer_of(b)
                if la is None or lb is None:
                    bad.append(f"{a}:{line} imports {b}: {a if la is None else b} is in no layer")
                elif CORE_LAYERS.index(lb) > CORE_LAYERS.index(la):
                    bad.append(f"{a}:{line} imports {b}: layer {lb} is above {la}")
    return bad


def test_every_core_module_has_a_layer():
    """Every module of the core sits in a layer subpackage; at the top only __init__ and cli."""
    core = set(_modules("vtwin"))
    assert core - set(_core_layer()) == set(), sorted(core - set(_core_layer()))
    assert {m.split(".")[1] for m in core if m.count(".") >= 1} - {"cli"} == set(CORE_LAYERS[:-1])


def test_no_module_imports_from_a_layer_above_it():
    assert layer_violations(import_edges()) == []


def test_the_import_graph_has_no_cycle():
    edges = import_edges()
    state, stack, cycles = {}, [], []

    def visit(m):
        state[m] = 1
        stack.append(m)
        for t in edges.get(m, {}):
            if state.get(t) == 1:
                cycles.append(stack[stack.index(t):] + [t])
            elif t not in state:
                visit(t)
        stack.pop()
        state[m] = 2
    for m in sorted(edges):
        if m not in state:
            visit(m)
    assert cycles == []


def test_the_layer_check_sees_function_local_imports():
    # the check must be able to fail: the upward, function-local import this issue found
    # (limits -> validation_ops) and a core module importing an adapter
    edges = {"vtwin.ops.limits": {"vtwin.pages.validation_ops": 128},
             "vtwin.cli": {"vtwin_recording.twin_recording": 366},
             "vtwin.hydro.mesh": {"vtwin.stray": 3}}
    bad = layer_violations(edges)
    assert len(bad) == 3 and "layer pages is above ops" in bad[0] and "package vtwin_recording" in bad[1], bad
    assert "vtwin.stray is in no layer" in bad[2]
    # and import_edges reads the function-local imports of the tree (vtwin.cli's are all inside functions)
    assert "vtwin.dynamics.seakeeping" in import_edges()["vtwin.cli"]


def test_package_xml_dependencies_are_the_imports_and_acyclic():

    edges = import_edges()
    for pkg in PACKAGES[1:]:
        xml = (ROOT / "ros_ws/src" / pkg / "package.xml").read_text()
        declared = set(re.findall(r"<exec_depend>(\w+)</exec_depend>", xml)) & set(PACKAGES)
        used = {b.split(".")[0] for a, t in edges.items() if a.split(".")[0] == pkg for b in t} - {pkg}
        assert used <= declared, (pkg, "imports undeclared", sorted(used - declared))
        assert all(PACKAGES.index(d) < PACKAGES.index(pkg) for d in declared), (pkg, declared)


def test_docs_architecture_lists_every_core_module_in_its_layer():
    text = (ROOT / "docs/architecture.md").read_text()
    sections = text.split("\n### ")[1:]
    mods = _modules("vtwin")
    for i, layer in enumerate(CORE_LAYERS):
        sec = next((s for s in sections if s.startswith(f"{i}. {layer}:")), None)
        assert sec is not None, f"docs/architecture.md has no section '### {i}. {layer}: ...'"
        listed = set(re.findall(r"^\| `([\w.]+)` \|", sec.split("\n## ")[0], flags=re.M))
        here = {m for m in mods if core_layer_of(m) == layer}
        assert listed == here, (layer, sorted(here - listed), sorted(listed - here))


def test_no_private_name_is_imported_across_modules():
    """A name starting with _ is its module's own: no module of the six packages imports one from another
    (issue 15; the tests may)."""
    bad = []
    for pkg in PACKAGES:
        for m, f in _modules(pkg).items():
            for n in ast.walk(ast.parse(f.read_text())):
                if isinstance(n, ast.ImportFrom) and n.module and n.module.split(".")[0] in PACKAGES:
                    bad += [f"{m}:{n.lineno} {n.module}.{a.name}" for a in n.names
                            if a.name.startswith("_") and not a.name.startswith("__")]
    assert bad == []
