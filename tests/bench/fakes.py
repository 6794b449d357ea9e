"""A stand-in planner and validator for the harness tests (loaded by file path in the children).

The planner lifts parts off top-down along +z. Assemblies named ``crash*`` kill their
process with SIGSEGV, ``hang*`` sleep past any test timeout, ``boom*`` raise a plain
exception, ``hog*`` allocate past the memory limit: the ways a real planner fails.
"""

import os
import signal
import time
from dataclasses import dataclass

from glare.model import Plan, Primitive, Step

__all__ = ["plan", "validate"]


def plan(assembly, relations=None, *, seed=0):
    if assembly.name.startswith("crash"):
        os.kill(os.getpid(), signal.SIGSEGV)
    if assembly.name.startswith("hang"):
        time.sleep(120)
    if assembly.name.startswith("hog"):
        import numpy as np

        np.ones(4 * 1024**3 // 8)  # 4 GiB, past the test's 2 GiB limit
    if assembly.name.startswith("boom"):
        raise RuntimeError("planner bug")
    order = sorted(assembly.parts, key=lambda p: -p.bounds[1, 2])
    steps = tuple(
        Step(index=i, part=p.name, level=i, sdof="fits", direction=(0, 0, 1), distance=assembly.diagonal,
             primitives=(Primitive("pull", (0, 0, 1), assembly.diagonal), Primitive("put")))
        for i, p in enumerate(order)
    )
    return Plan(assembly.name, assembly.source, tuple(assembly.names), True, steps, seed=seed)


@dataclass
class _Report:
    valid: bool


def validate(assembly, plan):
    return _Report(valid=len(plan.steps) == len(assembly))
