"""GLARE-py: CAD-based relation learning and geometric-symbolic planning for robotic assembly.

>>> import glare
>>> assembly = glare.examples.load("bolted_plate")      # doctest: +SKIP
>>> relations = glare.extract_relations(assembly)        # doctest: +SKIP
>>> plan = glare.plan(assembly, relations)               # doctest: +SKIP
>>> glare.validate(assembly, plan).valid                 # doctest: +SKIP
True
>>> glare.run("example:bolted_plate").valid             # doctest: +SKIP
True

Every public name is imported on first use (module ``__getattr__``), so ``import glare``
and ``glare --help`` do not pay for OpenCascade, trimesh or torch.
"""

import importlib as _importlib
import logging as _logging

_logging.getLogger("glare").addHandler(_logging.NullHandler())

__version__ = "0.1.0"

#: Public name -> the module that defines it. A name equal to a submodule (``errors``,
#: ``examples``) is that module.
_LAZY = {
    "errors": "glare.errors",
    "examples": "glare.examples",
    "GlareError": "glare.errors",
    "InputError": "glare.errors",
    "load_assembly": "glare.io",
    "read_plan": "glare.io",
    "read_relations": "glare.io",
    "write_plan": "glare.io",
    "write_relations": "glare.io",
    "TOLERANCES": "glare.tolerances",
    "Tolerances": "glare.tolerances",
    "tolerance": "glare.tolerances",
    "extract_relations": "glare.relations",
    "plan": "glare.planning",
    "optimize": "glare.optimization",
    "validate": "glare.verify",
    "run": "glare.pipeline",
    "RunOptions": "glare.pipeline",
    "Result": "glare.pipeline",
}

__all__ = list(_LAZY)


def __getattr__(name):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'glare' has no attribute {name!r}")
    loaded = _importlib.import_module(module)
    value = loaded if module == f"glare.{name}" else getattr(loaded, name)
    # Bound once, so later lookups skip __getattr__.
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
