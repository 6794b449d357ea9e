"""End to end: every built-in example and the small shared assemblies get a plan the
validator accepts. The big shared ones (pump, truck, clutch: 20-30 s each) run with
``GLARE_E2E_SHARED=1`` and in ``bench/plan_folder.py``."""

import os
from pathlib import Path

import pytest

from glare import examples
from glare.errors import InputError
from glare.io import load_assembly
from glare.model import RelationalModel
from glare.planning import plan, validate

SHARED = Path(__file__).resolve().parents[3] / "shared" / "data"
SMALL = ["freecad-aplan/001_bourjault_pen_simple/meshes", "freecad-aplan/002_bourjault_pen_complex/meshes",
         "asap/beam_assembly"]
BIG = ["freecad-aplan/003_multiplate_clutch/meshes", "freecad-aplan/006_diaphragm_pump/meshes",
       "freecad-aplan/008_toy_truck/meshes"]


def _truth(name):
    try:
        return examples.truth(name)
    except InputError:
        return RelationalModel()


@pytest.mark.e2e
@pytest.mark.parametrize("name", examples.names())
def test_every_example_gets_a_valid_plan(name):
    assembly = examples.load(name)
    result = plan(assembly, _truth(name))
    report = validate(assembly, result)
    assert report.valid, report.failures
    assert result.success == (name != "interlocked")


def _shared(paths):
    return [pytest.param(p, id=p.split("/")[1]) for p in paths]


@pytest.mark.e2e
@pytest.mark.skipif(not SHARED.is_dir(), reason="../shared/data is not here (a user's clone)")
@pytest.mark.parametrize("path", _shared(SMALL) + [
    pytest.param(p, id=p.split("/")[1], marks=pytest.mark.skipif(not os.environ.get("GLARE_E2E_SHARED"),
                                                                  reason="set GLARE_E2E_SHARED=1 (slow)"))
    for p in BIG])
def test_shared_assemblies_come_apart_by_translation(path):
    assembly = load_assembly(SHARED / path)
    result = plan(assembly, RelationalModel())
    report = validate(assembly, result)
    assert report.valid, report.failures
    assert result.success, [u.part for u in result.unremoved]
