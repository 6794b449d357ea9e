"""Fixtures of the annotator tests: the peg-and-plate assembly and a relations file for it."""

from __future__ import annotations

import json

import pytest

from glare.io.relations_json import relations_to_dict
from glare.model import Assembly

from .helpers import make_assembly, make_relations


@pytest.fixture(scope="session")
def assembly() -> Assembly:
    return make_assembly()


@pytest.fixture
def relations_file(tmp_path, assembly):
    path = tmp_path / "peg_plate.relations.json"
    path.write_text(json.dumps(relations_to_dict(make_relations(assembly)), indent=1))
    return path
