"""Write one generated assembly: STEP, per-part OBJ meshes, relations and truth.

Layout of ``<root>/<name>/``::

    <name>.step        one named solid per part (XCAF assembly, names = part names)
    meshes/<part>.obj  world-frame triangle mesh of each part (a folder glare can load)
    relations.json     true relations, glare.relations/1, threaded parts marked
    truth.json         true sequence, glare.truth/1 (see glare.generate.truth)
"""

from __future__ import annotations

import io
import json
from pathlib import Path

import numpy as np

from ..io.atomic import atomic_write_text
from ..io.relations_json import write_relations
from .builder import Generated
from .csg import to_occ
from .truth import truth_to_dict

__all__ = ["write_generated", "write_step", "write_obj", "index_row", "INDEX_FIELDS"]

INDEX_FIELDS = ("name", "family", "parts", "congruent", "concentric", "screwed", "translational", "seed")


def write_obj(vertices: np.ndarray, triangles: np.ndarray, path) -> None:
    """Plain OBJ (``v`` and 1-based ``f`` lines), coordinates to 1e-6 mm."""
    buffer = io.StringIO()
    buffer.write(f"# glare generated part {Path(path).stem}\n")
    np.savetxt(buffer, vertices, fmt="v %.6f %.6f %.6f")
    np.savetxt(buffer, triangles + 1, fmt="f %d %d %d")
    Path(path).write_text(buffer.getvalue(), encoding="ascii")


def write_step(gen: Generated, path) -> None:
    """STEP AP214 with an assembly of one named solid per part, world placement baked in."""
    from OCP.IFSelect import IFSelect_ReturnStatus
    from OCP.Message import Message, Message_Gravity
    from OCP.STEPCAFControl import STEPCAFControl_Writer
    from OCP.STEPControl import STEPControl_StepModelType
    from OCP.TCollection import TCollection_ExtendedString
    from OCP.TDataStd import TDataStd_Name
    from OCP.TDocStd import TDocStd_Document
    from OCP.TopAbs import TopAbs_SOLID
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopLoc import TopLoc_Location
    from OCP.XCAFApp import XCAFApp_Application
    from OCP.XCAFDoc import XCAFDoc_DocumentTool

    for printer in Message.DefaultMessenger_s().Printers():
        printer.SetTraceLevel(Message_Gravity.Message_Fail)
    doc = TDocStd_Document(TCollection_ExtendedString("XmlOcaf"))
    app = XCAFApp_Application.GetApplication_s()
    app.NewDocument(TCollection_ExtendedString("MDTV-XCAF"), doc)
    XCAFDoc_DocumentTool.SetLengthUnit_s(doc, 0.001)
    tool = XCAFDoc_DocumentTool.ShapeTool_s(doc.Main())
    tool.SetAutoNaming_s(False)
    root = tool.NewShape()
    TDataStd_Name.Set_s(root, TCollection_ExtendedString(gen.name))
    for part in gen.parts:
        shape = to_occ(part.shape)
        explorer = TopExp_Explorer(shape, TopAbs_SOLID)
        solids = []
        while explorer.More():
            solids.append(explorer.Current())
            explorer.Next()
        if len(solids) != 1:
            raise RuntimeError(f"generator bug: part {part.name} evaluates to {len(solids)} solids")
        label = tool.AddShape(solids[0], False)
        TDataStd_Name.Set_s(label, TCollection_ExtendedString(part.name))
        component = tool.AddComponent(root, label, TopLoc_Location())
        TDataStd_Name.Set_s(component, TCollection_ExtendedString(part.name))
    tool.UpdateAssemblies()
    writer = STEPCAFControl_Writer()
    writer.SetNameMode(True)
    writer.Transfer(doc, STEPControl_StepModelType.STEPControl_AsIs)
    tmp = Path(path).with_suffix(".step.tmp")
    if writer.Write(str(tmp)) != IFSelect_ReturnStatus.IFSelect_RetDone:
        raise RuntimeError(f"OCCT could not write {tmp}")
    tmp.replace(path)


def index_row(gen: Generated) -> dict:
    counts = gen.relations.counts()
    return {"name": gen.name, "family": gen.family, "parts": len(gen.parts), **counts,
            "translational": str(gen.translational).lower(), "seed": gen.seed}


def write_generated(gen: Generated, root, *, step: bool = True) -> Path:
    """Write `gen` under ``root/<name>/`` (layout in the module docstring); returns that folder."""
    folder = Path(root) / gen.name
    meshes = folder / "meshes"
    meshes.mkdir(parents=True, exist_ok=True)
    for part in gen.parts:
        write_obj(*gen.meshes[part.name], meshes / f"{part.name}.obj")
    if step:
        write_step(gen, folder / f"{gen.name}.step")
    write_relations(gen.relations, folder / "relations.json")
    atomic_write_text(folder / "truth.json", json.dumps(truth_to_dict(gen), indent=1) + "\n")
    return folder
