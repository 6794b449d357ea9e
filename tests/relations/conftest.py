"""Shared fixtures: built-in examples and their extracted relations, computed once."""

import pytest

from glare import examples
from glare.relations import extract_relations

from .helpers import declared_threads


@pytest.fixture(scope="session")
def extracted():
    """name -> (assembly, RelationalModel) with the example's true threaded parts declared."""
    cache = {}

    def get(name):
        if name not in cache:
            assembly = examples.load(name)
            cache[name] = (assembly, extract_relations(assembly, threaded=declared_threads(name)))
        return cache[name]

    return get
