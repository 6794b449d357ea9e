"""Relations between parts: Assembly -> RelationalModel.

- :func:`extract_relations`: geometric extraction from B-rep faces or mesh patches,
  tolerance-aware (ISO 2768 f, m, c, v).
- :func:`segment_patches`: planar and cylindrical patches on a bare mesh, as faces.
- :func:`compare`: precision and recall of predicted relations against true ones.
"""

from .extract import extract_relations, with_patches
from .mesh_patches import segment_patches
from .metrics import compare, relation_error
from .threads import detect_threaded

__all__ = ["extract_relations", "with_patches", "segment_patches", "compare", "relation_error", "detect_threaded"]
