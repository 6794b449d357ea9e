"""Every bad input gives its InputError subclass, naming the file, and exit code 2 on the CLI."""

import json
import shutil
from pathlib import Path

import pytest

from glare import examples
from glare.cli import main
from glare.errors import (
    ConfigError,
    CorruptCadError,
    DuplicatePartError,
    EmptyAssemblyError,
    InputError,
    InvalidMeshError,
    MissingPathError,
    UnknownPartError,
    UnsupportedFormatError,
)
from glare.io import load_assembly

DATA = Path(__file__).parents[1] / "data"

CUBE_OBJ = """v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1
f 1 4 3\nf 1 3 2\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8
"""


def _missing(tmp):
    return tmp / "nothere.step"


def _unknown_extension(tmp):
    path = tmp / "part.xyz"
    path.write_text("1 2 3\n")
    return path


def _corrupt_step(tmp):
    path = tmp / "corrupt.step"
    path.write_text("ISO-10303-21;\nHEADER;\nthis is not STEP\n")
    return path


def _truncated_step(tmp):
    path = tmp / "truncated.stp"
    data = examples.path("pen").read_bytes()
    path.write_bytes(data[: len(data) // 2])
    return path


def _truncated_and_closed_step(tmp):
    # cut at a line and closed again, so it parses, but its references dangle
    path = tmp / "closed.step"
    lines = examples.path("pen").read_text().splitlines()
    path.write_text("\n".join(lines[: len(lines) * 6 // 10] + ["ENDSEC;", "END-ISO-10303-21;"]) + "\n")
    return path


def _no_solids(tmp):
    return DATA / "no_solids.step"


def _empty_folder(tmp):
    path = tmp / "empty"
    path.mkdir()
    (path / "notes.txt").write_text("no meshes here")
    return path


def _nan_mesh(tmp):
    path = tmp / "nan.obj"
    path.write_text(CUBE_OBJ.replace("v 1 1 1", "v nan 1 1"))
    return path


def _no_triangles(tmp):
    path = tmp / "points.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\n")
    return path


def _duplicate_names(tmp):
    path = tmp / "dups"
    path.mkdir()
    (path / "a.obj").write_text(CUBE_OBJ)
    (path / "a.stl").write_bytes(load_assembly(_write(tmp / "cube.obj", CUBE_OBJ)).parts[0].mesh.export(file_type="stl"))
    return path


def _asap_missing_part(tmp):
    path = tmp / "asap"
    shutil.copytree(examples.path("beam"), path)
    config = json.loads((path / "config.json").read_text())
    config["7"] = {"final_state": [0, 0, 0, 0, 0, 0]}
    (path / "config.json").write_text(json.dumps(config))
    return path


def _asap_bad_state(tmp):
    path = tmp / "asap_bad"
    shutil.copytree(examples.path("beam"), path)
    config = json.loads((path / "config.json").read_text())
    config["0"]["final_state"] = [1, 2, 3]
    (path / "config.json").write_text(json.dumps(config))
    return path


def _corrupt_glb(tmp):
    path = tmp / "broken.glb"
    path.write_bytes(b"glTF\x02\x00\x00\x00garbage")
    return path


def _write(path, text):
    path.write_text(text)
    return path


CASES = [
    (_missing, MissingPathError, "nothere.step"),
    (_unknown_extension, UnsupportedFormatError, "part.xyz"),
    (_corrupt_step, CorruptCadError, "corrupt.step"),
    (_truncated_step, CorruptCadError, "truncated.stp"),
    (_truncated_and_closed_step, CorruptCadError, "closed.step"),
    (_no_solids, EmptyAssemblyError, "no_solids.step"),
    (_empty_folder, EmptyAssemblyError, "empty"),
    (_nan_mesh, InvalidMeshError, "nan.obj"),
    (_no_triangles, InvalidMeshError, "points.obj"),
    (_duplicate_names, DuplicatePartError, "a.obj"),
    (_asap_missing_part, UnknownPartError, "config.json"),
    (_asap_bad_state, ConfigError, "final_state"),
    (_corrupt_glb, CorruptCadError, "broken.glb"),
]


@pytest.mark.parametrize("make, error, needle", CASES, ids=[c[0].__name__.strip("_") for c in CASES])
def test_bad_input_raises_its_error(tmp_path, make, error, needle):
    path = make(tmp_path)
    with pytest.raises(error) as info:
        load_assembly(path)
    message = str(info.value)
    assert isinstance(info.value, InputError)
    assert needle in message
    assert "\n" not in message.strip()
    assert "Traceback" not in message


@pytest.mark.parametrize("make", [_missing, _truncated_step, _nan_mesh, _asap_missing_part])
def test_cli_exits_2_with_the_message(tmp_path, capsys, make):
    path = make(tmp_path)
    assert main(["info", str(path)]) == 2
    err = capsys.readouterr().err
    assert "error:" in err and path.name in err.replace("\n", "") and "Traceback" not in err
