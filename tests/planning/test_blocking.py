"""Directional blocking graphs judged by the kernel's sweep, and their scores against FreeCAD-APLAN."""

import json
from pathlib import Path

import pytest
import trimesh

from glare.errors import InputError
from glare.io import load_assembly
from glare.model import Assembly, Part
from glare.planning.blocking import (
    blocking_graphs, read_blocking_graph, read_directions, score_blocking, write_blocking_graphs,
)

from .conftest import box

DATA = Path(__file__).parents[1] / "report" / "data"

PENS = ["001_bourjault_pen_simple", "002_bourjault_pen_complex"]


def _peg_in_hole(clearance: float) -> Assembly:
    """A 2 mm peg through a 10 mm block with a bore of radius 1 + clearance, along z."""
    block = trimesh.creation.box((10, 10, 4))
    bore = trimesh.creation.cylinder(radius=1.0 + clearance, height=6, sections=64)
    plate = block.difference(bore)
    peg = trimesh.creation.cylinder(radius=1.0, height=8, sections=64)
    return Assembly("peg", (Part("plate", plate.vertices, plate.faces), Part("peg", peg.vertices, peg.faces)))


class TestBlockingGraphs:
    def test_stack(self):
        low, high = box("low", (-0.5, -0.5, -0.5), (0.5, 0.5, 0.5)), box("high", (-0.5, -0.5, 0.5), (0.5, 0.5, 1.5))
        graphs = blocking_graphs(Assembly("stack", (low, high)))
        assert graphs["POS_Z"].links == (("low", "high"),)
        assert graphs["NEG_Z"].links == (("high", "low"),)
        # Face contact and sideways sliding do not block.
        assert graphs["POS_X"].links == graphs["NEG_Y"].links == ()

    @pytest.mark.parametrize("clearance", [0.0, 0.05])
    def test_sliding_fit_is_free_along_its_axis_only(self, clearance):
        graphs = blocking_graphs(_peg_in_hole(clearance))
        assert graphs["POS_Z"].links == graphs["NEG_Z"].links == ()
        assert set(graphs["POS_X"].links) == {("peg", "plate"), ("plate", "peg")}

    def test_custom_directions_and_bad_ones(self, tmp_path):
        low, high = box("low", (-0.5, -0.5, -0.5), (0.5, 0.5, 0.5)), box("high", (-0.5, -0.5, 0.5), (0.5, 0.5, 1.5))
        path = tmp_path / "dirs.json"
        path.write_text(json.dumps({"up_tilted": [0.2, 0, 1]}))
        graphs = blocking_graphs(Assembly("stack", (low, high)), read_directions(path))
        assert graphs["up_tilted"].links == (("low", "high"),)
        path.write_text(json.dumps([[0, 0, 0]]))
        with pytest.raises(InputError, match="not all zero"):
            read_directions(path)

    def test_file_round_trip(self, tmp_path):
        low, high = box("low", (-0.5, -0.5, -0.5), (0.5, 0.5, 0.5)), box("high", (-0.5, -0.5, 0.5), (0.5, 0.5, 1.5))
        graphs = blocking_graphs(Assembly("stack", (low, high)))
        write_blocking_graphs(graphs, tmp_path)
        assert sorted(p.name for p in tmp_path.iterdir())[0] == "GeomConstraints_NEG_X.json"
        data = json.loads((tmp_path / "GeomConstraints_POS_Z.json").read_text())
        assert data["nodes"] == [{"name": "low"}, {"name": "high"}]
        assert read_blocking_graph(tmp_path / "GeomConstraints_POS_Z.json") == {("low", "high")}


@pytest.mark.parametrize("pen", PENS)
def test_pens_match_freecad_aplan_ground_truth(pen):
    folder = DATA / "freecad-aplan" / pen
    assembly = load_assembly(folder / "meshes")
    scores = score_blocking(blocking_graphs(assembly), folder / "ground_truth", assembly)
    assert set(scores["directions"]) == {"POS_X", "POS_Y", "POS_Z"}
    assert scores["all"]["recall"] == 1.0 and scores["all"]["precision"] == 1.0
    # No verdict depends on the contact tolerance, from a thousandth to ten times the default:
    # the button sliding out of the pen body along +x, whose two facetted cylinders overlap
    # by their sag, is free at every tolerance (the sweep allows the chord error), and the
    # head that butts against the cartridge blocks it at every tolerance.
    assert scores["sensitive"] == [] and scores["differences"] == []
