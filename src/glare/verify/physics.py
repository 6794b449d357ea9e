"""MuJoCo, headless: parts settling under gravity (:func:`settle`) and a robot program replayed (:func:`replay`).

Settling
--------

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

import re
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..errors import InputError, MissingDependencyError, TaskFileError
from ..model.hand import ToolKind
from ..tolerances import mm_per_unit

if TYPE_CHECKING:
    from ..model import Assembly
    from ..model.task import Task

__all__ = ["settle", "MIN_HULL_FILL", "replay", "ReplayReport", "Touch", "ReplayFrame"]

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


# ---------------------------------------------------------------------------------------------
# Replaying a robot program


@dataclass(frozen=True, slots=True)
class Touch:
    """Something the arm moves that went into a part in place deeper than the allowance.

    Attributes
    ----------
    time_s : float
        From the task's start.
    step : int
        Index of the task step.
    segment : str
        Its kind (``transfer``, ``insert`` ...).
    mover : str
        An arm link (``panda_link5``), a hand box (``hand pad_left``) or a carried part.
    part : str
        The part in place it touched.
    depth : float
        How deep, assembly units: the overlap's volume gained over what the two share at rest,
        spread over the overlap's surface (``2 V / S``).
    """

    time_s: float
    step: int
    segment: str
    mover: str
    part: str
    depth: float


@dataclass(frozen=True)
class ReplayFrame:
    """What the scene looked like at one moment, for a movie.

    Attributes
    ----------
    time_s : float
    meshes : tuple of (str, (v, 3) float, (f, 3) int)
        Every arm link, hand box and carried part, world frame, assembly units.
    poses : dict of str to (4, 4) float
        Where each part is relative to its assembled pose (identity: assembled); parts on the
        put-down table included.
    """

    time_s: float
    meshes: tuple
    poses: dict


@dataclass(frozen=True)
class ReplayReport:
    """The verdict of :func:`replay`.

    Attributes
    ----------
    ok : bool
        Every step reachable, nothing touched a part in place beyond the allowance, every
        part ended where the task says, and every grasp closed on its part.
    touches : tuple of Touch
        The first touch of each (mover, part) pair per segment.
    misplaced : tuple of (str, float)
        Parts that ended away from where the task says, and how far (assembly units).
    problems : tuple of str
        Everything else that is wrong: unreachable steps, a hand closing beside its part.
    frames : tuple of ReplayFrame
        Up to `keep_frames` moments, evenly spaced, for a movie.
    duration_s : float
    checked : int
        Moments checked.
    """

    ok: bool
    touches: tuple[Touch, ...]
    misplaced: tuple[tuple[str, float], ...]
    problems: tuple[str, ...]
    frames: tuple[ReplayFrame, ...]
    duration_s: float
    checked: int

    def summary_lines(self, units: str = "mm") -> list[str]:
        """One line per problem, touch and misplaced part."""
        lines = list(self.problems)
        lines += [f"{t.time_s:7.2f} s  step {t.step} {t.segment}: {t.mover} goes {t.depth:.2f} {units} into {t.part}"
                  for t in self.touches]
        lines += [f"{name} ends {distance:.2f} {units} from where the task puts it"
                  for name, distance in self.misplaced]
        return lines


#: Default allowance (mm): how deep a mover may go into a part in place (the rest overlap
#: subtracted) before it counts as a touch; the cell's planner shrinks the hand by as much.
REPLAY_ALLOWANCE_MM = 0.5
#: How far (mm) a part may end from where the task says: IK and sampling leave microns.
_PLACEMENT_TOL_MM = 0.1
#: The hand boxes that hold a part: a parallel gripper's pads, a cup, a screwdriver's bit.
_HOLDING = ("pad", "cup", "bit", "socket", "key")
#: Contact type bits: movers (links, hand, carried parts) collide with parts in place only.
_MOVER, _OBSTACLE = (1, 0), (0, 1)


def _urdf_for_mujoco(urdf_path) -> str:
    """The URDF with absolute mesh paths, no visual meshes and fixed links kept as bodies."""
    from ..io.urdf import package_root

    text = open(urdf_path, encoding="utf-8").read()
    text = re.sub(r"<visual>.*?</visual>", "", text, flags=re.S)
    text = text.replace("package://", str(package_root()) + "/")
    return re.sub(r"(<robot[^>]*>)", r'\1<mujoco><compiler discardvisual="true" fusestatic="false" '
                                      r'strippath="false"/></mujoco>', text, count=1)


def _quat(rotation: np.ndarray) -> list[float]:
    """MuJoCo's (w, x, y, z) of a rotation matrix."""
    import mujoco

    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(rotation, dtype=np.float64).ravel())
    return q.tolist()


def replay(assembly: Assembly, task: Task, *, allowance: float | None = None, keep_frames: int = 60,
           stride: int = 1) -> ReplayReport:
    """Replay a robot program in MuJoCo, headless, and judge it.

    The arm follows the task's joint trajectories (kinematically: the joints are set, not
    driven); while the gripper is closed the step's parts are welded to the flange with the
    transform they had when it closed. At every sample MuJoCo's collision detection finds the
    contacts between what moves (the arm's links, the hand's boxes, the carried parts) and the
    parts in place; MuJoCo collides meshes by their convex hulls, so each contact deeper than
    the allowance is then measured exactly on the meshes with manifold3d (the overlap's volume
    gained over what the pair shares at rest, over its surface) and only that decides. Parts
    on the put-down table are not obstacles.

    At a ``refixture`` step the parts in place are moved by its motion where they stand (the
    step must name exactly the parts in place, with nothing in the hand) and the replay goes
    on; in an assembly task the parts in place at the start stand where the task's turns bring
    them back to their assembled pose. Each part let go must lie where the task puts it (in
    an assembly, where the later turns bring it to its assembled pose), and every part in place
    at the end of an assembly at its assembled pose.

    Parameters
    ----------
    assembly : Assembly
        The assembly the task was made for.
    task : Task
        From :func:`glare.io.task_json.read_task`.
    allowance : float or None
        Deepest touch allowed (assembly units); None for 0.5 mm.
    keep_frames : int
        Moments kept in the report for a movie.
    stride : int
        Check every `stride`-th trajectory sample (1: all of them).

    Returns
    -------
    ReplayReport

    Raises
    ------
    TaskFileError
        If the task names parts the assembly lacks, another arm's joints, or a tool it has no
        hand for.
    MissingDependencyError
        Without mujoco (extra ``[sim]``) or the arm models (extra ``[robot]``).
    """
    from ..io.urdf import arm_description
    from .solids import _manifold, solid

    mujoco = _import_mujoco()
    for s in task.steps:
        for name in s.parts:
            if name not in assembly:
                raise TaskFileError(f"task step {s.index} moves {name!r}, which {assembly.name!r} does not have")
    description, urdf = arm_description(task.arm)
    if tuple(task.joint_names) != description.joints:
        raise TaskFileError(f"task joints {list(task.joint_names)} are not the {task.arm}'s {list(description.joints)}")
    tools = {g.tool for s in task.steps for g in s.segments}
    hands = {}
    for tool in tools:
        try:
            hands[tool] = task.hand(tool)
        except KeyError as exc:
            raise TaskFileError(f"task file: {exc.args[0]}") from None
    mm = mm_per_unit(assembly.units)
    metres = mm / 1000.0
    allowance = REPLAY_ALLOWANCE_MM / mm if allowance is None else float(allowance)
    base = np.asarray(task.base, dtype=np.float64)  # base frame in the world, units
    to_base = np.linalg.inv(base)

    spec = mujoco.MjSpec.from_string(_urdf_for_mujoco(urdf))
    spec.modelname = "replay"
    names = list(assembly.names)
    for index, name in enumerate(names):
        part = assembly.part(name)
        body = spec.worldbody.add_body(name=f"part{index}", mocap=True)
        mesh = spec.add_mesh(name=f"mesh{index}")
        local = (part.vertices @ to_base[:3, :3].T + to_base[:3, 3]) * metres
        mesh.uservert = local.ravel().tolist()
        mesh.userface = np.asarray(part.triangles, dtype=np.int64).ravel().tolist()
        mesh.inertia = mujoco.mjtMeshInertia.mjMESH_INERTIA_SHELL
        body.add_geom(name=f"part{index}", type=mujoco.mjtGeom.mjGEOM_MESH, meshname=mesh.name)
    # A socket's or key's pieces depend on its size: one set per size the task uses, the
    # socket's walls with the four prisms between its box tube and the hexagon.
    sizes = {tool: [0.0] for tool in hands}
    for tool, hand in hands.items():
        if hand.kind in (ToolKind.SOCKET, ToolKind.HEX_KEY):
            sizes[tool] = sorted({round(float(g.width), 9) for s in task.steps for g in s.segments if g.tool == tool})
    pieces = {}  # (tool, size index, piece) -> (body index, centre (3,) in the tool frame)
    for tool, hand in hands.items():
        for v, width in enumerate(sizes[tool]):
            shapes = [(b.name, b.center, b.half_extents, None) for b in hand.boxes(hand.open_width(width))]
            if hand.kind is ToolKind.SOCKET:
                shapes += [(name, np.zeros(3), None, corners) for name, corners in hand.corner_prisms(width)]
            for name, centre, half, corners in shapes:
                k = len(pieces)
                body = spec.worldbody.add_body(name=f"hand_{k}", mocap=True, pos=[0.0, 0.0, -100.0])
                if corners is None:
                    body.add_geom(name=f"hand_{k}", type=mujoco.mjtGeom.mjGEOM_BOX,
                                  size=(np.asarray(half) * metres).tolist())
                else:
                    mesh = spec.add_mesh(name=f"handmesh{k}")
                    mesh.uservert = (np.asarray(corners) * metres).ravel().tolist()
                    mesh.userface = [0, 2, 1, 3, 4, 5, 0, 1, 4, 0, 4, 3, 1, 2, 5, 1, 5, 4, 2, 0, 3, 2, 3, 5]
                    mesh.inertia = mujoco.mjtMeshInertia.mjMESH_INERTIA_SHELL
                    body.add_geom(name=f"hand_{k}", type=mujoco.mjtGeom.mjGEOM_MESH, meshname=mesh.name)
                pieces[(tool, v, name)] = (k, np.asarray(centre, dtype=np.float64))
    try:
        model = spec.compile()
    except ValueError as exc:
        raise InputError(f"MuJoCo cannot build the scene of {assembly.name!r}: {exc}") from None
    data = mujoco.MjData(model)

    body_name = [model.body(i).name for i in range(model.nbody)]
    geom_body = [body_name[b] for b in model.geom_bodyid]
    links = set(description.links)
    role = {}  # geom id -> ("link", name) | ("part", name) | ("hand", (tool, box))
    for g in range(model.ngeom):
        b = geom_body[g]
        if b in links:
            role[g] = ("link", b)
        elif b.startswith("part"):
            role[g] = ("part", names[int(b[4:])])
        elif b.startswith("hand_"):
            tool, v, piece = next(key for key, (k, _) in pieces.items() if k == int(b[5:]))
            role[g] = ("hand", (tool, piece, v))
        # Everything else (the URDF's own hand and fingers) never collides: the task's hand replaces it.
        model.geom_contype[g], model.geom_conaffinity[g] = 0, 0
    part_geom = {v[1]: g for g, v in role.items() if v[0] == "part"}
    part_mocap = {name: model.body_mocapid[model.geom_bodyid[part_geom[name]]] for name in names}
    hand_mocap = {key: model.body_mocapid[model.body(f"hand_{k}").id] for key, (k, _) in pieces.items()}
    hand_geom = {(v[1][0], v[1][2], v[1][1]): g for g, v in role.items() if v[0] == "hand"}
    qadr = [model.jnt_qposadr[model.joint(j).id] for j in description.joints]
    flange = model.body(description.flange).id

    def set_bits(g: int, bits) -> None:
        model.geom_contype[g], model.geom_conaffinity[g] = bits

    for g, (kind, _) in role.items():
        set_bits(g, _MOVER if kind == "link" else (0, 0))

    solids = {name: solid(assembly.part(name)) for name in names}
    rest: dict[frozenset, float] = {}

    # Where parts are and what is in place, at the start.
    moves = [s for s in task.steps if not s.refixture]
    moved_by_task = {p for s in moves if s.segments for p in s.parts}
    feeder = {p: np.asarray(s.feeder, dtype=np.float64) for s in moves for p in s.parts}  # (4, 4) each
    poses = {name: np.eye(4) for name in names}  # relative to the assembled pose, world units

    def turns_after(name: str, position: int) -> np.ndarray:
        """(4, 4): the task's refixtures after step `position` (of task.steps) that turn
        `name`, composed: in an assembly task they bring it to its assembled pose."""
        out = np.eye(4)
        for s in task.steps[position + 1:]:
            if s.refixture and name in s.parts:
                out = np.asarray(s.motion, dtype=np.float64) @ out
        return out

    if task.order.value == "assembly":
        # A part whose step the arm cannot do stays on the table: neither in place nor in the way.
        on_table = moved_by_task | {p for s in moves if not s.reachable for p in s.parts}
        placed = {n for n in names if n not in on_table}
        for n in on_table:
            poses[n] = feeder[n].copy()
        for n in placed:  # the fixture's parts, where the refixtures turn them back to assembled
            poses[n] = np.linalg.inv(turns_after(n, -1))
    else:
        placed = set(names)
    for n in placed:
        set_bits(part_geom[n], _OBSTACLE)

    def world_of_geom(g: int) -> np.ndarray:
        pose = np.eye(4)
        pose[:3, :3] = data.geom_xmat[g].reshape(3, 3)
        pose[:3, 3] = data.geom_xpos[g] / metres
        return base @ pose

    def flange_world() -> np.ndarray:
        pose = np.eye(4)
        pose[:3, :3] = data.xmat[flange].reshape(3, 3)
        pose[:3, 3] = data.xpos[flange] / metres
        return base @ pose

    def place_mocap(mocap: int, world_pose: np.ndarray) -> None:
        local = to_base @ world_pose
        data.mocap_pos[mocap] = local[:3, 3] * metres
        data.mocap_quat[mocap] = _quat(local[:3, :3])

    def place_part(name: str) -> None:
        # The part's mesh is written in the base frame: its body moves by the pose conjugated into it.
        place_mocap(part_mocap[name], poses[name] @ base)

    for n in placed:
        place_part(n)

    def exact_depth(g: int, part: str, carried_pose) -> float | None:
        """Exact depth of mover geom `g` into `part`, or None when it cannot be measured."""
        import manifold3d

        kind, name = role[g]
        q = solids[part]
        if q.manifold is None:
            return None
        # The part in place where it stands (turned by a refixture, or as assembled).
        obstacle = q.manifold if np.allclose(poses[part], np.eye(4)) else q.manifold.transform(poses[part][:3, :4])
        if kind == "part":
            m = solids[name]
            if m.manifold is None:
                return None
            key = frozenset((name, part))
            if key not in rest:
                rest[key] = max(0.0, (m.manifold ^ q.manifold).volume())
            moved = m.manifold.transform(carried_pose[:3, :4])
            share = rest[key]
        else:
            pose = world_of_geom(g)
            if kind == "hand" and model.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX:
                half = model.geom_size[g] / metres
                moved = manifold3d.Manifold.cube(2 * half, center=True).transform(pose[:3, :4])
            else:
                mesh = model.geom_dataid[g]
                start, count = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
                f0, fn = model.mesh_faceadr[mesh], model.mesh_facenum[mesh]
                vertices = model.mesh_vert[start:start + count] / metres
                faces = model.mesh_face[f0:f0 + fn]
                made, status = _manifold(vertices, faces)
                if status:  # an open link mesh: its hull's contact depth stands
                    return None
                moved = made.transform(pose[:3, :4])
            share = 0.0
        overlap = moved ^ obstacle
        gain = overlap.volume() - share
        if gain <= 0:
            return 0.0
        return 2.0 * gain / max(overlap.surface_area(), 1e-12)

    touches, seen, problems, misplaced = [], set(), [], []
    problems += [f"step {s.index} ({s.part}) unreachable: {s.reason}" for s in task.steps if not s.reachable]
    frames_all = []
    clock, checked = 0.0, 0
    total = sum(s.duration for s in task.steps)
    next_frames = list(np.linspace(0.0, total, keep_frames)) if total > 0 and keep_frames > 1 else []
    carried: dict[str, np.ndarray] = {}  # part -> its pose in the flange frame
    mounted = None

    def expected(name: str, position: int) -> np.ndarray:
        """Where the task puts `name` as it lets go of it at step `position`: on the table in a
        disassembly; in an assembly, where the later refixtures bring it to its assembled pose."""
        return feeder[name] if task.order.value == "disassembly" else np.linalg.inv(turns_after(name, position))

    for position, step in enumerate(task.steps):
        if step.refixture:
            # The parts in place turned as one body; nothing else moves (the arm waits).
            if carried:
                problems.append(f"step {step.index}: the parts are turned while the hand holds {sorted(carried)}")
            named = set(step.parts)
            if named != placed:
                missing, extra = sorted(placed - named), sorted(named - placed)
                problems.append(f"step {step.index}: the refixture turns {extra or 'no part'} not in place "
                                f"and leaves {missing or 'no part'} in place unturned")
            motion = np.asarray(step.motion, dtype=np.float64)
            for name in sorted(named & placed):
                poses[name] = motion @ poses[name]
                place_part(name)
            clock += step.seconds
            mujoco.mj_kinematics(model, data)
            while next_frames and next_frames[0] <= clock + 1e-9:
                next_frames.pop(0)
                frames_all.append(_frame(model, data, role, mounted, base, metres, poses, clock))
            continue
        for segment in step.segments:
            closed = segment.gripper.value == "closed"
            hand = hands[segment.tool]
            width = segment.width
            variant = (segment.tool, sizes[segment.tool].index(round(float(width), 9))
                       if hand.kind in (ToolKind.SOCKET, ToolKind.HEX_KEY) else 0)
            if mounted != variant:
                for key, mocap in hand_mocap.items():
                    data.mocap_pos[mocap] = [0.0, 0.0, -100.0]
                    set_bits(hand_geom[key], _MOVER if key[:2] == variant else (0, 0))
                mounted = variant
            samples = list(range(0, len(segment.t), max(1, stride)))
            if samples[-1] != len(segment.t) - 1:
                samples.append(len(segment.t) - 1)
            for i in samples:
                data.qpos[qadr] = segment.q[i]
                mujoco.mj_kinematics(model, data)
                f = flange_world()
                if closed and not carried:
                    tcp = f.copy()
                    tcp[:3, 3] += f[:3, 2] * hand.flange_offset
                    # What holds the part (the pads, the cup's lip, the bit) must touch it.
                    holding = [b.corners(tcp) for b in hand.boxes(width) if b.name.startswith(_HOLDING)]
                    for name in step.parts:
                        vertices = assembly.part(name).vertices @ poses[name][:3, :3].T + poses[name][:3, 3]
                        lo, hi = vertices.min(axis=0), vertices.max(axis=0)
                        gap = max(float(np.linalg.norm(np.maximum(lo - c.max(axis=0), 0) +
                                                       np.maximum(c.min(axis=0) - hi, 0))) for c in holding)
                        if gap > allowance:
                            problems.append(f"step {step.index}: the hand closes {gap:.1f} {assembly.units} "
                                            f"beside {name}")
                        carried[name] = np.linalg.inv(f) @ poses[name]
                        placed.discard(name)
                        set_bits(part_geom[name], _MOVER)
                if not closed and carried:
                    for name in list(carried):
                        poses[name] = f @ carried[name]
                        # Compare where its box corners are with where the task puts them.
                        off = _box_offset(solids[name], poses[name], expected(name, position))
                        if off > _PLACEMENT_TOL_MM / mm:
                            misplaced.append((name, off))
                        if task.order.value == "assembly":
                            placed.add(name)
                            set_bits(part_geom[name], _OBSTACLE)
                        else:
                            set_bits(part_geom[name], (0, 0))
                        del carried[name]
                for name, local in carried.items():
                    poses[name] = f @ local
                    place_part(name)
                tcp = f.copy()
                tcp[:3, 3] += f[:3, 2] * hand.flange_offset
                for key, mocap in hand_mocap.items():
                    if key[:2] == mounted:
                        pose = tcp.copy()
                        pose[:3, 3] = tcp[:3, :3] @ pieces[key][1] + tcp[:3, 3]
                        place_mocap(mocap, pose)
                mujoco.mj_kinematics(model, data)
                mujoco.mj_collision(model, data)
                checked += 1
                now_s = clock + float(segment.t[i])
                for c in data.contact[:data.ncon]:
                    if -c.dist <= allowance * metres:
                        continue
                    g1, g2 = int(c.geom1), int(c.geom2)
                    mover, obstacle = (g1, g2) if role[g2][0] == "part" and role[g2][1] in placed else (g2, g1)
                    part = role[obstacle][1]
                    label = role[mover][1] if role[mover][0] != "hand" else f"hand {role[mover][1][1]}"
                    key = (step.index, segment.kind.value, label, part)
                    if key in seen:
                        continue
                    depth = exact_depth(mover, part, poses.get(role[mover][1]) if role[mover][0] == "part" else None)
                    if depth is None:
                        depth = -float(c.dist) / metres
                    if depth > allowance:
                        seen.add(key)
                        touches.append(Touch(now_s, step.index, segment.kind.value, label, part, depth))
                while next_frames and next_frames[0] <= now_s + 1e-9:
                    next_frames.pop(0)
                    frames_all.append(_frame(model, data, role, mounted, base, metres, poses, now_s))
            clock += segment.duration
    if next_frames:  # the last moment, which rounding in the clock may have left out
        frames_all.append(_frame(model, data, role, mounted, base, metres, poses, clock))
    for name in names:
        if name in carried:
            problems.append(f"{name} is still in the hand at the end")
    if task.order.value == "assembly":
        # Every part in place ends at its assembled pose: after the turns back, too.
        for name in sorted(placed):
            off = _box_offset(solids[name], poses[name], np.eye(4))
            if off > _PLACEMENT_TOL_MM / mm and name not in {m for m, _ in misplaced}:
                misplaced.append((name, off))
    ok = not (touches or misplaced or problems)
    return ReplayReport(ok, tuple(touches), tuple(misplaced), tuple(problems), tuple(frames_all), clock, checked)


def _box_offset(solid, pose: np.ndarray, want: np.ndarray) -> float:
    """How far the corners of `solid`'s box, moved by `pose` (4, 4), lie from where `want` (4, 4)
    puts them, at most (assembly units)."""
    corners = np.array([solid.lo, solid.hi])
    box = np.array([[x, y, z] for x in corners[:, 0] for y in corners[:, 1] for z in corners[:, 2]])
    now = box @ pose[:3, :3].T + pose[:3, 3]
    return float(np.linalg.norm(now - (box @ want[:3, :3].T + want[:3, 3]), axis=1).max())


def _frame(model, data, role, mounted, base, metres, poses, now_s) -> ReplayFrame:
    """The scene's moving meshes at this moment, world frame, assembly units."""
    meshes = []
    for g, (kind, name) in role.items():
        if kind == "link" or (kind == "hand" and (name[0], name[2]) == mounted and model.geom_dataid[g] >= 0):
            mesh = model.geom_dataid[g]
            start, count = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
            f0, fn = model.mesh_faceadr[mesh], model.mesh_facenum[mesh]
            local = model.mesh_vert[start:start + count].astype(np.float64)
            faces = model.mesh_face[f0:f0 + fn].astype(np.int64)
            label = f"hand {name[1]}" if kind == "hand" else name
        elif kind == "hand" and (name[0], name[2]) == mounted:
            half = model.geom_size[g]
            signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=np.float64)
            local = signs * half
            faces = np.array([[0, 1, 2], [1, 3, 2], [4, 6, 5], [5, 6, 7], [0, 4, 1], [1, 4, 5],
                              [2, 3, 6], [3, 7, 6], [0, 2, 4], [2, 6, 4], [1, 5, 3], [3, 5, 7]])
            label = f"hand {name[1]}"
        else:
            continue
        world = local @ data.geom_xmat[g].reshape(3, 3).T + data.geom_xpos[g]
        world = (world / metres) @ base[:3, :3].T + base[:3, 3]
        meshes.append((label, world, faces))
    return ReplayFrame(now_s, tuple(meshes), {n: p.copy() for n, p in poses.items()})
