"""glare works without torch; glare.learning says how to install it."""

import subprocess
import sys

_BLOCK_TORCH = """
import importlib.abc, sys
class Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name == "torch" or name.startswith("torch."):
            raise ModuleNotFoundError("No module named 'torch'", name="torch")
        return None
sys.meta_path.insert(0, Block())
import importlib.util
importlib.util.find_spec = lambda name, *a, **k: None if name == "torch" else _find(name, *a, **k)
"""


def _run(code: str) -> subprocess.CompletedProcess:
    prelude = "import importlib.util as _u\n_find = _u.find_spec\n" + _BLOCK_TORCH
    return subprocess.run([sys.executable, "-c", prelude + code], capture_output=True, text=True, timeout=120)


def test_without_torch_core_and_cli_load_and_learning_names_the_extra():
    out = _run(
        "import sys, glare, glare.cli\n"
        "print('TORCH', 'torch' in sys.modules)\n"
        "from glare.errors import MissingDependencyError\n"
        "try:\n    import glare.learning\nexcept MissingDependencyError as e:\n    print('MISSING', e)\n"
    )
    assert "TORCH False" in out.stdout, out.stderr
    assert "MISSING" in out.stdout, out.stderr
    assert "glare-planner[learn]" in out.stdout and "torch==2.13.0" in out.stdout
