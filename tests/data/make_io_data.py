"""Regenerate the small STEP files the io tests read: ``python tests/data/make_io_data.py``.

* ``block_with_hole.step``: ``block`` 40 x 30 x 10 centred at the origin with a through hole
  r 3 along z at (5, 0) and a through hole r 2 along y at x = -10; ``pin`` r 2.5, z -5..5, in
  the z hole (0.5 mm radial clearance).
* ``instanced.step``: ``base`` 40 x 20 x 5 (z 0..5) and one ``peg`` shape (r 2, z 0..10 in its
  own frame) placed twice, at (-10, 0, 5) and (10, 0, 5).
* ``nested.step``: assembly ``root`` holding sub-assembly ``sub`` placed with a 90 degree turn
  about z and a shift of (100, 0, 0); ``sub`` holds ``cube`` (2 mm, centred) at (10, 0, 0). The
  cube's world centre is (100, 10, 0).
* ``no_solids.step``: a single planar face, no solid.
"""

from pathlib import Path

from build123d import Align, Box, Cylinder, Face, Location, Pos, Rectangle, Rot
from OCP.STEPCAFControl import STEPCAFControl_Writer
from OCP.STEPControl import STEPControl_StepModelType
from OCP.TCollection import TCollection_ExtendedString
from OCP.TDataStd import TDataStd_Name
from OCP.TDocStd import TDocStd_Document
from OCP.TopLoc import TopLoc_Location
from OCP.XCAFDoc import XCAFDoc_DocumentTool

from glare.io.step import write_step

HERE = Path(__file__).parent


def _nested(path: Path) -> None:
    doc = TDocStd_Document(TCollection_ExtendedString("XCAF"))
    tool = XCAFDoc_DocumentTool.ShapeTool_s(doc.Main())
    root, sub = tool.NewShape(), tool.NewShape()
    # build123d keeps a box's offset in its shape's location; the label holds the bare shape
    # and the offset goes into the placement.
    box = Box(2, 2, 2).solid().wrapped
    cube = tool.AddShape(box.Located(TopLoc_Location()), False, False)
    placed_cube = tool.AddComponent(sub, cube, Location((10, 0, 0)).wrapped * box.Location())
    placed_sub = tool.AddComponent(root, sub, (Location((100, 0, 0)) * Location((0, 0, 0), (0, 0, 1), 90)).wrapped)
    for label, name in ((root, "root"), (sub, "sub"), (cube, "cube"), (placed_cube, "cube"), (placed_sub, "sub")):
        TDataStd_Name.Set_s(label, TCollection_ExtendedString(name))
    tool.UpdateAssemblies()
    writer = STEPCAFControl_Writer()
    writer.SetNameMode(True)
    writer.Transfer(doc, STEPControl_StepModelType.STEPControl_AsIs)
    writer.Write(str(path))


def main() -> None:
    block = Box(40, 30, 10) - Pos(5, 0, 0) * Cylinder(3, 10) - Pos(-10, 0, 0) * (Rot(90, 0, 0) * Cylinder(2, 30))
    pin = Pos(5, 0, 0) * Cylinder(2.5, 10)
    write_step([("block", block.solid().wrapped), ("pin", pin.solid().wrapped)], HERE / "block_with_hole.step")
    base = Box(40, 20, 5, align=(Align.CENTER, Align.CENTER, Align.MIN)).solid()
    peg = Cylinder(2, 10, align=(Align.CENTER, Align.CENTER, Align.MIN)).solid()
    write_step(
        [("base", base.wrapped), ("peg", peg.moved(Location((-10, 0, 5))).wrapped),
         ("peg", peg.moved(Location((10, 0, 5))).wrapped)],
        HERE / "instanced.step",
    )
    _nested(HERE / "nested.step")
    write_step([("sheet", Face(Rectangle(10, 10).wire()).wrapped)], HERE / "no_solids.step")


if __name__ == "__main__":
    main()
