"""Gaps that the tolerances alone would misjudge: a washer in a plane gap, ISO 273 clearance fits."""

import pytest
import trimesh

from glare.errors import InputError
from glare.model import Assembly, Part
from glare.relations import extract_relations
from glare.tolerances import TOLERANCES, Tolerances, clearance_hole


def _part(name, mesh, z=0.0, x=0.0):
    mesh = mesh.copy()
    mesh.apply_translation((x, 0.0, z))
    return Part(name, mesh.vertices, mesh.faces)


def _pairs(model, kind):
    return sorted(tuple(sorted(r.parts)) for r in model.relations if r.type.value == kind)


class TestThirdPartInTheGap:
    # Plate z 0..10; head 8 x 8 x 5 lifted 0.4 above it: within the pair's ISO 2768 m deviation
    # (0.3 for the plate's 57 mm diagonal + 0.2 for the head's 12 mm), so alone it touches.
    GAP = 0.4

    def _assembly(self, *extra):
        plate = _part("plate", trimesh.creation.box((40, 40, 10)), z=5.0)
        head = _part("head", trimesh.creation.box((8, 8, 5)), z=10.0 + self.GAP + 2.5)
        return Assembly("gap", (plate, head, *extra))

    def test_without_third_part_the_tolerance_gap_is_a_contact(self):
        model = extract_relations(self._assembly())
        (contact,) = model.relations
        assert contact.type.value == "congruent" and contact.clearance == pytest.approx(self.GAP, abs=1e-9)

    def test_washer_in_the_gap_separates_head_and_plate(self):
        washer = _part("washer", trimesh.creation.annulus(r_min=2.2, r_max=4.5, height=self.GAP, sections=32),
                       z=10.0 + self.GAP / 2.0)
        model = extract_relations(self._assembly(washer))
        assert _pairs(model, "congruent") == [("head", "washer"), ("plate", "washer")]

    def test_part_beside_the_overlap_does_not_separate(self):
        # The same 0.4 mm slab of material, on the plate but clear of the head's footprint.
        beside = _part("shim", trimesh.creation.box((6, 6, self.GAP)), z=10.0 + self.GAP / 2.0, x=12.0)
        model = extract_relations(self._assembly(beside))
        assert _pairs(model, "congruent") == [("head", "plate"), ("plate", "shim")]


class TestClearanceFits:
    @pytest.mark.parametrize("radius, gap, series, concentric", [
        (6.0, 0.75, "medium", True),    # M12 in its ISO 273 medium hole (13.5)
        (6.0, 1.0, "medium", False),    # shaft_bearings' loose shaft: 1 mm is beyond medium + deviation
        (6.0, 1.0, "coarse", True),     # ... but within the coarse series (14.5)
        (2.5, 0.6, "medium", True),     # small fits keep the fit_clearance floor of 0.5
        (2.5, 0.75, "medium", False),
    ])
    def test_radial_gap_accepted_scales_with_diameter(self, radius, gap, series, concentric):
        shaft = _part("shaft", trimesh.creation.cylinder(radius=radius, height=30, sections=64))
        block = _part("block", trimesh.creation.annulus(r_min=radius + gap, r_max=radius + 10, height=10,
                                                        sections=64))
        model = extract_relations(Assembly("fit", (shaft, block)),
                                  tolerances=Tolerances(clearance_series=series))
        found = [r for r in model.relations if r.type.value == "concentric"]
        assert bool(found) is concentric
        if found:
            assert found[0].parts == ("shaft", "block") and found[0].clearance == pytest.approx(gap, abs=1e-6)


class TestIso273:
    def test_table_values(self):
        assert [clearance_hole(12.0, s) for s in ("fine", "medium", "coarse")] == [13.0, 13.5, 14.5]
        assert clearance_hole(3.0) == 3.4 and clearance_hole(8.0, "coarse") == 10.0

    def test_between_and_beyond_the_table(self):
        assert clearance_hole(11.0) == pytest.approx(12.25)  # between M10 (1.0) and M12 (1.5)
        assert clearance_hole(128.0) == pytest.approx(134.0)  # M64's 6 mm
        assert clearance_hole(0.5) == pytest.approx(0.6)

    def test_radial_clearance_has_the_fit_clearance_floor(self):
        assert TOLERANCES.radial_clearance(5.0) == 0.5
        assert TOLERANCES.radial_clearance(12.0) == 0.75
        assert Tolerances(fit_clearance=0.0).radial_clearance(5.0) == pytest.approx(0.25)

    def test_bad_input(self):
        with pytest.raises(InputError, match="ISO 273 series"):
            clearance_hole(5.0, "loose")
        with pytest.raises(InputError, match="ISO 273 series"):
            Tolerances(clearance_series="tight")
        with pytest.raises(InputError, match="diameter"):
            clearance_hole(-1.0)
