"""Embree scenes share one device: thousands of them (one per part of a big assembly) stay alive.

Each embreex scene made without a device makes its own; 2500 such scenes holding a box and
cast against crash the process (a segfault, seen at 1000 parts: the planner's per-part scenes
plus the stability check's). The run happens in a child process, so a crash fails the test
instead of killing the suite.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap


def test_thousands_of_scenes_cast_rays_without_crashing():
    code = textwrap.dedent("""
        import numpy as np
        import trimesh
        from glare.geometry.rays import first_entries, mesh_scene

        box = trimesh.creation.box()
        kept = []
        for k in range(2500):
            scene = mesh_scene(box.vertices, box.faces, np.zeros(3))
            hit = first_entries(scene, np.zeros(3), np.asarray(box.face_normals), np.array([[0.0, 0.0, -5.0]]),
                                np.array([0.0, 0.0, 1.0]), step=1e-6)
            assert hit.tolist() == [0]
            kept.append(scene)
        print("ok", len(kept))
    """)
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, f"exit {run.returncode}: {run.stderr[-500:]}"
    assert run.stdout.split() == ["ok", "2500"]
