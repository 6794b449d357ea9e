"""Real data from ``../shared/data`` (skipped in a user's clone, which has none)."""

import re
from pathlib import Path

import numpy as np
import pytest

from glare.cli import console, main
from glare.io import load_assembly


@pytest.fixture(scope="module")
def shared_data():
    root = Path(__file__).resolve().parents[2]
    for candidate in (root.parent / "shared" / "data", root / "shared" / "data"):
        if candidate.is_dir():
            return candidate
    pytest.skip("../shared/data is not present")


@pytest.fixture(scope="module")
def truck(shared_data):
    folder = shared_data / "freecad-aplan" / "008_toy_truck"
    if not folder.is_dir():
        pytest.skip("the toy truck is not in shared/data")
    return folder


def _listed_names(capsys, path) -> list[str]:
    width = console.width
    console.width = 200  # so no part name is cut
    try:
        assert main(["info", str(path)]) == 0
    finally:
        console.width = width
    out = capsys.readouterr().out
    return [m.group(1) for m in re.finditer(r"^│ (\S+)\s+│\s+\d+ │", out, flags=re.M) if m.group(1) != "total"]


def test_info_lists_the_same_57_parts_for_step_and_meshes(capsys, truck):
    from_step = _listed_names(capsys, truck / "asm_cement_mixer_truck.stp")
    from_meshes = _listed_names(capsys, truck / "meshes")
    assert len(from_step) == 57
    assert sorted(from_step) == sorted(from_meshes)


def test_truck_step_parts_sit_where_the_meshes_are(truck):
    step = load_assembly(truck / "asm_cement_mixer_truck.stp")
    meshes = load_assembly(truck / "meshes")
    for part in step:
        np.testing.assert_allclose(part.bounds, meshes.part(part.name).bounds, atol=0.05)
    closed = sum(p.mesh.is_watertight for p in step)
    assert closed >= 55  # the two parts with inner shells (voids) are not 2-manifold
