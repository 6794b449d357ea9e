"""The assembly families: each draws its parameters and fills a :class:`~glare.generate.builder.Builder`.

A family is ``fn(builder, target)``: `target` is the part count to aim for; the family
gets as close as its design allows, and :func:`glare.generate.generate_assembly` keeps
drawing until the count lies in the requested range.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from .bolted import bolted
from .shaft import shaft
from .pegboard import pegboard
from .box import box
from .puzzle import puzzle
from .cranfield import cranfield
from .interlocked import interlocked
from .scale import scale
from .flange import flange
from .gravity import gravity

__all__ = ["Family", "FAMILIES"]


@dataclass(frozen=True)
class Family:
    """A family, the part counts it can make, and its share in ``--family all``."""

    name: str
    build: Callable
    parts: tuple[int, int]
    weight: int = 2
    description: str = ""


FAMILIES: dict[str, Family] = {f.name: f for f in (
    Family("bolted", bolted, (3, 60), 2, "bolted plates and covers: bolts, nuts, washers, dowel pins"),
    Family("flange", flange, (10, 52), 2, "flange coupling: hubs, shafts, bolt circle with nuts and washers"),
    Family("shaft", shaft, (15, 50), 2, "shaft with bearings, spacers, rings and end caps in a housing"),
    Family("pegboard", pegboard, (2, 50), 2, "peg-in-hole board: round, square, hex and oblong pegs"),
    Family("puzzle", puzzle, (2, 8), 2, "layered dovetail puzzle: every layer slides out along its own direction"),
    Family("cranfield", cranfield, (10, 17), 1, "Cranfield-benchmark-like: uprights, dowels, shaft, pendulum, pegs"),
    Family("interlocked", interlocked, (2, 9), 1, "riveted plates or chain links: no translation separates them"),
    Family("scale", scale, (50, 1000), 1, "base plate with a grid of modules: covers, stacks, pegs, pillow blocks"),
    Family("box", box, (3, 16), 2, "box with lid and parts in angled slots, or cabinet with drawers on rails"),
    Family("gravity", gravity, (4, 23), 1, "modules and gravity traps, +z up: bolted bearing cartridge, riveted "
                                           "bracket, chain on a plate, beam on two posts"),
)}
