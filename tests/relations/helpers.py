"""Small helpers shared by the relation tests."""

from glare import examples
from glare.errors import InputError


def declared_threads(name):
    """The threaded parts the example's truth declares (none without recorded truth)."""
    try:
        return sorted(examples.truth(name).threaded)
    except InputError:
        return []


def pair_types(model):
    """Multiset of (type, unordered pair) of a model's relations, as a sorted list."""
    return sorted((r.type.value, tuple(sorted(r.parts))) for r in model.relations)
