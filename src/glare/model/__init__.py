"""The data model: assemblies, relations and plans. Dataclasses only, no I/O."""

from .assembly import Assembly, Face, Part, SurfaceType
from .hand import HAND_CLASSES, Box, Grasp, Hand, HexKey, NutRunner, ParallelGripper, Screwdriver, SuctionCup, ToolKind
from .overlap import RestOverlap
from .plan import Cost, Plan, Primitive, PrimitiveType, SDof, Step, Timings, Unremoved, direction_label
from .relation import (Evidence, Region, Relation, RelationalModel, RelationSource, RelationType, keep_verdicts,
                       relation_key)

__all__ = [
    "Assembly", "Face", "Part", "SurfaceType",
    "Relation", "RelationalModel", "RelationType", "RelationSource", "Evidence", "Region",
    "relation_key", "keep_verdicts",
    "Plan", "Step", "Primitive", "PrimitiveType", "SDof", "Unremoved", "Cost", "Timings",
    "direction_label", "RestOverlap",
    "Grasp", "Hand", "ParallelGripper", "SuctionCup", "Screwdriver", "NutRunner", "HexKey", "HAND_CLASSES", "ToolKind", "Box",
]
