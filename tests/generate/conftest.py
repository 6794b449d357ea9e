"""One small generated assembly per family, shared by the tests (generation costs seconds)."""

import pytest

from glare.generate import FAMILIES, generate_assembly

#: Part range per family for the samples: the smallest each family makes, to stay fast.
SMALL = {"bolted": (3, 12), "shaft": (15, 18), "flange": (10, 14), "pegboard": (2, 8), "box": (3, 8),
         "puzzle": (3, 4), "cranfield": (10, 12), "interlocked": (2, 6), "scale": (50, 55),
         "gravity": (4, 9)}
SEED = 11


@pytest.fixture(scope="session")
def samples():
    """family -> Generated, unchecked (the tests run the checks themselves)."""
    assert set(SMALL) == set(FAMILIES), "give every family a small sample range"
    return {name: generate_assembly(name, SEED, parts_min=lo, parts_max=hi, check=False)
            for name, (lo, hi) in SMALL.items()}
