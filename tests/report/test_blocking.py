import json

import pytest
import trimesh

from glare.errors import InputError
from glare.io import load_assembly
from glare.model import Assembly, Part
from glare.report.blocking import (
    blocking_graphs, read_blocking_graph, read_directions, score_blocking, write_blocking_graphs,
)

from .helpers_report import DATA, box_part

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
        low, high = box_part("low", (1, 1, 1), (0, 0, 0)), box_part("high", (1, 1, 1), (0, 0, 1))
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
        low, high = box_part("low", (1, 1, 1), (0, 0, 0)), box_part("high", (1, 1, 1), (0, 0, 1))
        path = tmp_path / "dirs.json"
        path.write_text(json.dumps({"up_tilted": [0.2, 0, 1]}))
        graphs = blocking_graphs(Assembly("stack", (low, high)), read_directions(path))
        assert graphs["up_tilted"].links == (("low", "high"),)
        path.write_text(json.dumps([[0, 0, 0]]))
        with pytest.raises(InputError, match="not all zero"):
            read_directions(path)

    def test_file_round_trip(self, tmp_path):
        low, high = box_part("low", (1, 1, 1), (0, 0, 0)), box_part("high", (1, 1, 1), (0, 0, 1))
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
    # Every difference from the published graphs must be a documented sliding fit.
    assert all(d["tolerance_sensitive"] for d in scores["differences"]), scores["differences"]
    assert scores["all"]["recall"] == 1.0 and scores["all"]["precision"] == 1.0
    # The button slides out of the pen body along +x: below the tessellation sag of the
    # two cylinders it "blocks", above it it does not, and the truth has no such link.
    sensitive = {(d["direction"], tuple(d["link"])) for d in scores["sensitive"]}
    assert ("POS_X", ("button_001", "body_001")) in sensitive
    assert all(not d["in_truth"] for d in scores["sensitive"])
