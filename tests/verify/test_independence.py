"""glare.verify shares no code with the planner: it imports model/, io/, errors, tolerances only,
and glare.parallel (a pool of worker processes that runs what it is given: no geometry, no
planning)."""

import ast
import subprocess
import sys
from pathlib import Path

import glare.verify

FORBIDDEN = ("glare.planning", "glare.geometry", "glare.relations")
ALLOWED = {"glare.model", "glare.io", "glare.errors", "glare.tolerances", "glare.parallel"}
PACKAGE = Path(glare.verify.__file__).parent


def test_importing_verify_loads_no_planner_module():
    code = ("import sys, glare.verify; "
            f"print(sorted(m for m in sys.modules if m.startswith({FORBIDDEN!r})))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_running_validate_loads_no_planner_module():
    # Lazy imports inside functions would not show at import time; run a validation too.
    code = ("import sys, glare.verify; from glare import examples; from glare.model import Plan, Step; "
            "a = examples.load('peg_in_hole'); "
            "p = Plan('p', '', tuple(a.names), False, (Step(0, 'peg', 0, 'free', (0, 0, 1), 40.0),)); "
            "r = glare.verify.validate(a, p, rays='all'); assert r.checked == 1; "
            f"print(sorted(m for m in sys.modules if m.startswith({FORBIDDEN!r})))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def _glare_imports(source: str) -> set[str]:
    """Absolute names of the glare modules a module of glare.verify imports (relative resolved)."""
    package = ["glare", "verify"]
    found = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.startswith("glare")}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                name = ".".join(base + ([node.module] if node.module else []))
            else:
                name = node.module or ""
            if name.startswith("glare"):
                found.add(name)
    return found


def test_every_import_in_verify_is_model_io_errors_tolerances_or_verify_itself():
    files = sorted(PACKAGE.glob("*.py"))
    assert len(files) >= 4
    for path in files:
        for name in _glare_imports(path.read_text()):
            top = ".".join(name.split(".")[:2])
            assert top in ALLOWED or top == "glare.verify", f"{path.name} imports {name}"


def test_the_scan_sees_relative_imports():
    # The resolver above must not let `from ..planning import x` through unnoticed.
    source = "from ..planning.space import relative_space\nfrom . import rays\nimport glare.geometry\n"
    assert _glare_imports(source) == {"glare.planning.space", "glare.verify", "glare.geometry"}
