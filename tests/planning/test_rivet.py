"""A rivet pushed sideways in holes of its own radius is blocked (regression, issue 17 work).

The generator's riveted plates (``interlocked`` family, seed 1608096988), written to OBJ and
read back, gave a direction exactly across the rivet's axis along which the planner's sweep
found the rivet free: the pair is a tessellation contact (same facets on shank and hole),
judged with both parts inset by their chord error, and the silhouette of the inset shank
crosses the hole wall only at the edges of its facets, where coal missed it. The exact
booleans of glare.verify saw 50 mm³ of overlap after 1.4 mm. Vertices set deeper than both
chord errors now witness the collision.
"""

import numpy as np

from glare.generate import generate_assembly
from glare.generate.writer import write_generated
from glare.geometry.sweep import CollisionWorld
from glare.io import load_assembly

ACROSS = np.array([0.8557790399697267, 0.4793190758550255, 0.19466755833979496])


def test_a_rivet_pushed_across_its_axis_hits_both_plates(tmp_path):
    gen = generate_assembly("interlocked", 1608096988, check=False)
    folder = write_generated(gen, tmp_path, step=False)
    assembly = load_assembly(folder / "meshes")
    world = CollisionWorld(assembly)
    assert frozenset(("rivet_1", "plate_0")) in world.tessellation_contacts
    in_place = [n for n in assembly.names if n not in ("block", "rivet_1")]
    assert world.sweep("rivet_1", ACROSS / np.linalg.norm(ACROSS), in_place).blockers == ("plate_0", "plate_1")
