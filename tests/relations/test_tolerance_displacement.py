"""The paper's augmentation: each part of a related pair moved by its ISO 2768 bound,
plus and minus, along the relation direction; the relation must still be found."""

import numpy as np
import pytest

from glare.model import RelationType
from glare.relations import extract_relations
from glare.tolerances import TOLERANCES, tolerance

# One relation of each kind and of each shape of contact, from the examples.
CASES = [
    ("bolted_plate", RelationType.CONGRUENT, ("base", "plate")),
    ("bolted_plate", RelationType.CONGRUENT, ("plate", "screw")),
    ("bolted_plate", RelationType.CONCENTRIC, ("plate", "screw")),
    ("bolted_plate", RelationType.SCREWED, ("base", "screw")),
    ("shaft_bearings", RelationType.CONCENTRIC, ("bearing", "shaft")),
    ("angled_slot", RelationType.CONGRUENT, ("block", "slider")),
    ("pen", RelationType.CONCENTRIC, ("cartridge_001", "ink_001")),
]


def _found(model, relation) -> bool:
    for r in model.between(*relation.parts):
        if r.type is relation.type and abs(float(r.direction @ relation.direction)) > 0.999:
            return True
    return False


@pytest.mark.parametrize("cls", ["f", "m", "c", "v"])
@pytest.mark.parametrize("name,kind,pair", CASES)
def test_relation_survives_class_bound_displacement(extracted, name, kind, pair, cls):
    assembly, _ = extracted(name)
    tolerances = TOLERANCES.with_class(cls)
    pair_assembly = assembly.subset(pair)
    threaded = sorted(extracted(name)[1].threaded & set(pair))
    base = extract_relations(pair_assembly, tolerances=tolerances, threaded=threaded)
    relations = [r for r in base if r.type is kind]
    assert relations, f"{kind.value} {pair} not found undisplaced with class {cls}"
    for relation in relations:
        for moved in pair:
            bound = tolerance(pair_assembly.part(moved).diagonal, cls)
            for sign in (1.0, -1.0):
                shifted = pair_assembly.replace_part(
                    pair_assembly.part(moved).translated(sign * bound * relation.direction))
                model = extract_relations(shifted, tolerances=tolerances, threaded=threaded)
                assert _found(model, relation), (cls, moved, sign, bound)


@pytest.mark.parametrize("cls", ["f", "v"])
def test_displacement_far_beyond_the_bound_loses_the_contact(extracted, cls):
    assembly, _ = extracted("bolted_plate")
    pair = assembly.subset(("base", "plate"))
    tolerances = TOLERANCES.with_class(cls)
    reach = sum(tolerance(p.diagonal, cls) for p in pair.parts)
    lifted = pair.replace_part(pair.part("plate").translated(np.array([0.0, 0.0, 1.5 * reach])))
    assert not extract_relations(lifted, tolerances=tolerances).between("base", "plate")
