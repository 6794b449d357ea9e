"""Input and output: assemblies from STEP and meshes, relations and plan files.

:func:`load_assembly` picks a reader by what the path is (suffix or folder layout).
"""

from .loader import load_assembly, export_glb
from .plan_json import plan_from_dict, plan_to_dict, read_plan, write_plan
from .atomic import atomic_write_bytes, atomic_write_text
from .relations_json import read_relations, relations_from_dict, relations_to_dict, write_relations

__all__ = [
    "load_assembly", "export_glb",
    "read_relations", "write_relations", "relations_to_dict", "relations_from_dict",
    "read_plan", "write_plan", "plan_to_dict", "plan_from_dict", "atomic_write_text", "atomic_write_bytes",
]
