"""The file suffixes each reader takes, importable without the readers themselves.

Picking a reader only needs these; importing :mod:`glare.io.step` to learn them would load
OpenCascade for every mesh folder.
"""

__all__ = ["STEP_SUFFIXES", "MESH_SUFFIXES", "SCENE_SUFFIXES", "GALLERY_FILE"]

#: Suffixes of STEP files (:mod:`glare.io.step`).
STEP_SUFFIXES = (".step", ".stp")
#: Suffixes of per-part mesh files in a folder (:mod:`glare.io.meshes`).
MESH_SUFFIXES = (".obj", ".stl", ".ply")
#: Suffixes of single files read as a whole assembly (:mod:`glare.io.meshes`).
SCENE_SUFFIXES = (".glb", ".gltf", ".obj", ".stl", ".ply")
#: The file that makes a folder a Fusion 360 Gallery assembly (:mod:`glare.io.gallery`).
GALLERY_FILE = "assembly.json"
