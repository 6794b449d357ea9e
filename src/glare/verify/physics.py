"""Rigid-body simulation of parts under gravity: the independent cross-check of the stability rule.

The planner marks, for each intermediate state of an assembly order, whether each placed part
is held (fastened, captured, or supported with its centre of mass over its support polygon).
:func:`settle` gives a second opinion from a physics engine (MuJoCo) that shares nothing with
that rule: the parts named ``moving`` start at rest at their assembled poses as free rigid bodies
among the ``fixed`` parts (welded to the world) and fall under gravity for ``seconds``. A part
the rule calls stable should move less than 1 mm in 1 s; a part it calls unstable should move.

This is a test and benchmark tool, never required by the core: it needs the optional extra
``pip install 'glare-planner[sim]'``, and mujoco is imported inside :func:`settle` only, so
``import glare.verify`` does not load it.

Convex hulls only
-----------------
MuJoCo collides mesh geoms by their convex hulls, so each part is handed to it as its hull. A
part whose volume is below ``MIN_HULL_FILL`` (0.95) of its hull's volume is refused with
:class:`~glare.errors.InputError` rather than simulated as something it is not (an L-bracket
would rest on its hull's diagonal face); so is a part whose volume exceeds its hull's (an open
or self-intersecting mesh, whose volume means nothing). Split a non-convex part into convex
pieces first. Parts should touch, not overlap, at rest: the contact solver pushes overlapping
parts apart, which reads as motion.

Units
-----
Coordinates are in ``assembly.units`` (converted with :data:`glare.tolerances.MM_PER_UNIT`);
the simulation runs in SI (metres, kg, s) and displacements come back in assembly units.
Mass and inertia come from ``density`` (kg/m³, steel by default) and the hull, which holds
at most 5 % more material than the part.

Contact model
-------------
Parts touch exactly at rest (distance 0). In mujoco (3.14 and 4.0) a contact pushes within the
geoms' summed ``margin`` and is *detected* up to ``margin + gap`` (a margin lifts a resting box by
the sum of both margins: 0.2 mm for 0.1 mm each, measured), so the margin is 0 and a gap of
0.1 mm (``_GAP_M``) makes sure faces touching at distance 0 have their contacts from the first
step. Contacts are stiff (``_SOLREF``: 4 ms time constant, critically damped, with
``_SOLIMP``): a 40×40×20 mm steel box on a plate sinks 2 µm and its vertices move at most
8 µm in 1 s, against 0.2 mm with mujoco's default contact softness. The friction cone is
elliptic, and ``noslip`` iterations stop the creep of a soft friction constraint (the same box
on a 20° incline creeps 0.08 mm in 1 s without them, 0.008 mm with). Flat faces get several
contact points (mujoco's multi-point convex collision, on by default). One box on a plate
takes about 0.12 s of wall time per simulated second at the default 0.5 ms step.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..errors import InputError, MissingDependencyError
from ..tolerances import mm_per_unit

if TYPE_CHECKING:
    from ..model import Assembly

__all__ = ["settle", "MIN_HULL_FILL"]

#: Smallest volume / convex-hull volume a part may have: MuJoCo collides meshes by their hulls.
MIN_HULL_FILL = 0.95
#: Largest volume / convex-hull volume accepted: more than the hull means an open or
#: self-intersecting mesh (a closed convex mesh is its own hull, ratio 1 to rounding).
_MAX_HULL_FILL = 1.01

#: Contact margin (m): contacts push once the surfaces are closer than this. Zero: parts touch
#: exactly at rest, and a margin would lift a resting part by the sum of both geoms' margins.
_MARGIN_M = 0.0
#: Extra detection distance (m): contacts are found this far apart but push only within the
#: margin, so two faces touching at distance 0 have their contacts from the first step.
_GAP_M = 1e-4
#: Contact (time constant s, damping ratio): stiff and critically damped; needs timestep <= time constant / 2.
_SOLREF = (0.004, 1.0)
#: Contact impedance (d0, dwidth, width m, midpoint, power): near-hard from the first 0.1 mm.
_SOLIMP = (0.95, 0.99, 1e-4, 0.5, 2.0)
#: Noslip iterations after the main solver: stop a resting part creeping on a soft friction cone.
_NOSLIP_ITERATIONS = 10
#: Standard gravity (m/s²).
_GRAVITY = 9.81


def settle(
    assembly: Assembly,
    fixed,
    moving,
    *,
    seconds: float = 1.0,
    up=(0.0, 0.0, 1.0),
    friction: float = 0.6,
    density: float = 7850.0,
    timestep: float = 0.0005,
) -> dict[str, float]:
    """Largest displacement of each moving part after falling under gravity among fixed parts.

    Parameters
    ----------
    assembly : Assembly
        Parts at their assembled poses; lengths in ``assembly.units``.
    fixed : iterable of str
        Parts welded to the world (the fixture and everything already held).
    moving : iterable of str
        Parts simulated as free rigid bodies, starting at rest. Parts named in neither list
        are left out of the simulation.
    seconds : float
        Simulated time (s).
    up : (3,) float
        Direction opposite to gravity, world frame; need not be unit length.
    friction : float
        Sliding friction coefficient of every contact.
    density : float
        Density of every part (kg/m³); sets masses and inertias.
    timestep : float
        Integration step (s); at most 0.002 s (half the contact time constant).

    Returns
    -------
    dict of str to float
        For each part in `moving`, the largest distance any of its vertices travelled from its
        assembled position at any step of the run, in ``assembly.units``.

    Raises
    ------
    UnknownPartError
        If a name in `fixed` or `moving` is not a part of `assembly`.
    InputError
        If a part is named in both lists, `moving` is empty, an argument is out of range, or
        a part's volume is below ``MIN_HULL_FILL`` of its convex hull's or above the hull's
        (an open mesh).
    MissingDependencyError
        If mujoco is not installed, or installed without its compiled modules
        (``pip install 'glare-planner[sim]'``).

    Examples
    --------
    A 40×40×20 mm box resting on a plate (needs mujoco, so not run as a doctest):

    >>> settle(box_on_plate, fixed=["plate"], moving=["box"])  # doctest: +SKIP
    {'box': 0.0081}
    """
    for label, names in (("fixed", fixed), ("moving", moving)):
        if isinstance(names, str):
            raise InputError(f"{label} must be a list of part names, got the string {names!r}; write [{names!r}]")
    fixed, moving = list(dict.fromkeys(fixed)), list(dict.fromkeys(moving))
    for name in fixed + moving:
        assembly.part(name)  # UnknownPartError with a hint
    both = sorted(set(fixed) & set(moving))
    if both:
        raise InputError(f"parts {both} are named both fixed and moving; name each part in one list")
    if not moving:
        raise InputError("no moving parts: name at least one part in `moving` to simulate")
    if not (np.isfinite(seconds) and seconds > 0):
        raise InputError(f"seconds must be a positive number, got {seconds!r}")
    if not (np.isfinite(timestep) and 0 < timestep <= _SOLREF[0] / 2):
        raise InputError(f"timestep must be in (0, {_SOLREF[0] / 2}] s for the stiff contacts, got {timestep!r}")
    if not (np.isfinite(friction) and friction >= 0):
        raise InputError(f"friction must be a number >= 0, got {friction!r}")
    if not (np.isfinite(density) and density > 0):
        raise InputError(f"density must be a positive number in kg/m³, got {density!r}")
    up = np.asarray(up, dtype=np.float64).reshape(-1)
    if up.shape != (3,) or not np.isfinite(up).all() or np.linalg.norm(up) == 0:
        raise InputError(f"up must be a nonzero (3,) vector, got {up.tolist()}")
    up = up / np.linalg.norm(up)

    metres = mm_per_unit(assembly.units) / 1000.0
    hulls = {name: _checked_hull(assembly, name) for name in fixed + moving}

    mujoco = _import_mujoco()

    spec = mujoco.MjSpec()
    spec.modelname = "settle"
    spec.option.timestep = float(timestep)
    spec.option.gravity = (-_GRAVITY * up).tolist()
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.noslip_iterations = _NOSLIP_ITERATIONS

    # MuJoCo names are indices, not part names: a part may be called "world".
    def add_mesh_geom(body, index: int, name: str, offset_m: np.ndarray) -> None:
        hull = hulls[name]
        mesh = spec.add_mesh()
        mesh.name = f"mesh{index}"
        mesh.uservert = (hull.vertices * metres - offset_m).ravel().tolist()
        mesh.userface = np.asarray(hull.faces, dtype=np.int64).ravel().tolist()
        mesh.inertia = mujoco.mjtMeshInertia.mjMESH_INERTIA_EXACT
        geom = body.add_geom()
        geom.name = f"geom{index}"
        geom.type = mujoco.mjtGeom.mjGEOM_MESH
        geom.meshname = mesh.name
        geom.density = float(density)
        geom.friction = [float(friction), 0.005, 0.0001]
        geom.condim = 3
        geom.margin = _MARGIN_M
        geom.gap = _GAP_M
        geom.solref = list(_SOLREF)
        geom.solimp = list(_SOLIMP)

    for index, name in enumerate(fixed):
        add_mesh_geom(spec.worldbody, index, name, np.zeros(3))
    origins = {}
    for index, name in enumerate(moving, start=len(fixed)):
        # The body frame starts at the part's centroid, world-aligned: vertex v (metres, world)
        # is at R (v - origin) + x at any time, with body pose (x, R).
        origin = hulls[name].vertices.mean(axis=0) * metres
        origins[name] = origin
        body = spec.worldbody.add_body()
        body.name = f"body{index}"
        body.pos = origin.tolist()
        body.add_freejoint()
        add_mesh_geom(body, index, name, origin)

    model = spec.compile()
    data = mujoco.MjData(model)  # at rest, each free body at its assembled pose (qpos0)

    # Displacement of a rigid motion is convex in the point, so its maximum over a part is at a
    # vertex of the part's convex hull: those vertices are enough.
    bodies = np.array([model.body(f"body{index}").id for index in range(len(fixed), len(fixed) + len(moving))])
    local = [hulls[name].vertices * metres - origins[name] for name in moving]
    owner = np.repeat(np.arange(len(moving)), [len(p) for p in local])  # (N,) moving part of each vertex
    first = np.searchsorted(owner, np.arange(len(moving)))  # (k,) first vertex of each part
    local = np.concatenate(local)  # (N, 3) metres, body frame
    start = local + np.array([origins[name] for name in moving])[owner]  # (N, 3) metres, world
    largest = np.zeros(len(moving))

    def measure() -> None:
        nonlocal largest
        rotation = data.xmat[bodies].reshape(-1, 3, 3)[owner]
        now = np.einsum("nij,nj->ni", rotation, local) + data.xpos[bodies][owner]
        largest = np.maximum(largest, np.maximum.reduceat(np.linalg.norm(now - start, axis=1), first))

    # mj_step computes the kinematics (xpos, xmat) of the state it starts from, then integrates:
    # after each step they hold the pose one step back, so the loop measures every pose from the
    # first step on and one mj_kinematics after it adds the last.
    for _ in range(int(np.ceil(seconds / timestep - 1e-9))):
        mujoco.mj_step(model, data)
        measure()
    mujoco.mj_kinematics(model, data)
    measure()
    return {name: float(d / metres) for name, d in zip(moving, largest)}


def _import_mujoco():
    """The mujoco module, or MissingDependencyError naming the extra to install."""
    hint = "pip install 'glare-planner[sim]'"
    try:
        import mujoco
    except ImportError as error:
        raise MissingDependencyError(f"glare.verify.physics.settle needs mujoco: {hint}") from error
    try:
        import mujoco._specs  # noqa: F401  (absent where the mujoco 4.0 meta package lacks mujoco-core)
    except ImportError as error:
        raise MissingDependencyError(
            f"mujoco {getattr(mujoco, '__version__', '?')} is installed without its compiled modules "
            f"(import mujoco._specs failed: {error}); {hint} installs the pinned mujoco-core 4.0.0"
        ) from error
    return mujoco


def _checked_hull(assembly: Assembly, name: str):
    """The convex hull of part `name` (trimesh, assembly units), refusing what it misrepresents."""
    mesh = assembly.part(name).mesh
    hull = mesh.convex_hull
    hull_volume = float(hull.volume)
    if not hull_volume > 0:
        raise InputError(f"part {name!r} is flat or degenerate (convex hull volume {hull_volume:g}); "
                         "it cannot be simulated as a rigid body")
    fill = abs(float(mesh.volume)) / hull_volume
    if fill < MIN_HULL_FILL:
        raise InputError(
            f"part {name!r} fills only {fill:.3f} of its convex hull (at least {MIN_HULL_FILL} needed): "
            "MuJoCo would collide it by its hull, which is not the part; split it into convex pieces "
            "or leave it out of the simulation"
        )
    if fill > _MAX_HULL_FILL:
        raise InputError(
            f"part {name!r} has {fill:.3f} times the volume of its convex hull: its mesh is open or "
            "intersects itself, so its volume means nothing; repair the mesh (close it) first"
        )
    return hull
