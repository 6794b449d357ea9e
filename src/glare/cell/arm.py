"""A real arm in the cell: its URDF, forward and inverse kinematics, and link collision.

The arm comes from ``example-robot-data`` (:mod:`glare.io.urdf`), its kinematics from
Pinocchio and its link collision from coal, the kernel's collision library; all three are
the optional extra ``pip install 'glare-planner[robot]'``, imported when an :class:`Arm` is
built, so ``import glare.cell`` does not need them.

Frames and units
----------------
Poses in and out are in the assembly's frame and units. Inside, everything runs in metres
(the URDF's unit), in the same frame: the base stands at the layout's ``arm.base``.

The cell's hand (:mod:`glare.model.hand`) replaces the hand of the URDF: it is bolted to the
URDF's flange frame with its tool frame's +z along the flange's +z, the TCP
``hand.flange_offset`` in front of the flange. A grasp's ``pose`` is the TCP; the flange the
arm must reach is that pose moved back by the flange offset along its approach
(:func:`flange_pose`).

Inverse kinematics
------------------
Damped least squares on the flange's SE(3) error (Pinocchio's ``log6``, in the flange's own
frame), joints clipped to their limits after every step (a joint held at its limit drops out
of the step's solve, so the others still close the error), from several seeds (the previous
solution along a path, the ready pose, then random configurations from a seeded generator).
A target no seed reaches is explained by a second, position-only solve from the best seed:
when even the position is out of reach, the reason says by how much (:attr:`IKResult.reason`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..errors import MissingDependencyError
from ..io.urdf import arm_description, package_root
from ..model.hand import Hand, NutRunner
from ..tolerances import mm_per_unit
from .layout import ArmPlacement

__all__ = ["Arm", "IKResult", "Obstacle", "flange_pose", "IK_POSITION_TOL_M", "IK_ANGLE_TOL_RAD"]

#: IK converged when the flange is this close to its target (m): 0.01 mm, ten times finer
#: than the 0.1 mm a task promises.
IK_POSITION_TOL_M = 1e-5
#: ... and its orientation within this angle (rad, 0.0057 degrees).
IK_ANGLE_TOL_RAD = 1e-4
#: Damping of the least-squares step (Nakamura-Hanafusa): keeps steps finite near singularities.
_DAMPING = 1e-3
#: Largest joint step per iteration (rad): the linearisation holds over it.
_MAX_STEP_RAD = 0.3
_ITERATIONS = 300
#: A target beyond reach pulls the arm straight, a singularity damped least squares creeps
#: into: the position-only solve that measures the deficit gets more iterations.
_REACH_ITERATIONS = 3000
_INSTALL = "pip install 'glare-planner[robot]'"


def _import():
    try:
        import coal
        import pinocchio
    except ImportError as exc:
        raise MissingDependencyError(
            f"the robot arm needs pinocchio and coal ({exc.name} is missing): {_INSTALL}") from exc
    return pinocchio, coal


@lru_cache(maxsize=4)
def _load_urdf(urdf: str):
    """The URDF's kinematic model and collision meshes (not its visual meshes: they are
    COLLADA files that take seconds to read), parsed once per process; callers reduce copies."""
    pin, _ = _import()
    model = pin.buildModelFromUrdf(urdf)
    collision = pin.buildGeomFromUrdf(model, urdf, pin.GeometryType.COLLISION, package_dirs=[str(package_root())])
    return model, collision


def _shrunk_prism(corners: np.ndarray, allowance: float) -> np.ndarray:
    """(6, 3) corners of a triangular prism (a triangle at two heights along z, as
    :meth:`glare.model.hand.NutRunner.corner_prisms` gives it) with every face moved in by
    `allowance`: the triangle shrunk about its incentre, the ends moved in along z."""
    tri = corners[:3, :2]
    sides = np.array([np.linalg.norm(tri[1] - tri[2]), np.linalg.norm(tri[2] - tri[0]), np.linalg.norm(tri[0] - tri[1])])
    incentre = sides @ tri / sides.sum()
    e1, e2 = tri[1] - tri[0], tri[2] - tri[0]
    inradius = abs(float(e1[0] * e2[1] - e1[1] * e2[0])) / sides.sum()
    k = max(inradius - allowance, 1e-9) / inradius
    z = corners[:, 2]
    lo, hi = float(z.min()), float(z.max())
    mid, half = (lo + hi) / 2, max((hi - lo) / 2 - allowance, 1e-9)
    out = np.empty_like(corners, dtype=np.float64)
    out[:, :2] = incentre + (corners[:, :2] - incentre) * k
    out[:, 2] = mid + np.sign(z - mid) * half
    return out


def flange_pose(tcp: np.ndarray, hand: Hand) -> np.ndarray:
    """(4, 4) float: the flange pose that puts `hand`'s TCP at `tcp` (4, 4), same units."""
    pose = np.array(tcp, dtype=np.float64)
    pose[:3, 3] -= pose[:3, 2] * hand.flange_offset
    return pose


@dataclass(frozen=True, slots=True)
class IKResult:
    """One IK solve.

    Attributes
    ----------
    q : (n,) float or None
        The joint configuration (rad), within the limits; None when no seed converged.
    position_error : float
        Distance from the flange to its target at the best configuration found, assembly units.
    angle_error_rad : float
        Rotation left between them, rad.
    reach_deficit : float
        How far the target's position lies beyond the arm's reach (a position-only solve's
        residual), assembly units; 0 when the position alone is reachable.
    """

    q: np.ndarray | None
    position_error: float
    angle_error_rad: float
    reach_deficit: float = 0.0

    @property
    def ok(self) -> bool:
        return self.q is not None

    def reason(self, units: str) -> str:
        """Why IK failed, in words: ``out of reach by 312 mm`` or ``orientation off by 12 deg``."""
        if self.ok:
            return ""
        if self.reach_deficit >= 0.5:
            return f"out of reach by {self.reach_deficit:.0f} {units}"
        return (f"no joint solution within the limits (the closest is {self.position_error:.2g} {units} and "
                f"{np.degrees(self.angle_error_rad):.2g} deg off)")


@dataclass(frozen=True)
class Obstacle:
    """Something the arm must not touch: a part in place, the fixture, the put-down table.

    Attributes
    ----------
    name : str
    geometry : coal.CollisionGeometry
        In metres, placed by `transform`.
    transform : coal.Transform3s
    """

    name: str
    geometry: object
    transform: object
    bounds: np.ndarray  # (2, 3) float, metres: the axis-aligned box around it, for a quick reject


class Arm:
    """A URDF arm standing in an assembly's cell.

    Parameters
    ----------
    placement : ArmPlacement
        Model, base pose and limits, in the assembly's frame and units
        (:meth:`glare.cell.layout.CellLayout.placed`).
    units : str
        The assembly's length unit.

    Attributes
    ----------
    joint_names : tuple of str
    lower, upper : (n,) float
        Joint limits, rad.
    max_velocity, max_acceleration : (n,) float
        rad/s and rad/s²: the placement's, else the URDF's and the manufacturer's.
    home : (n,) float
    shoulder : (3,) float
        Where the second joint turns (the shoulder), assembly frame and units: reach is
        measured from there.
    scale : float
        Metres per assembly unit.

    Raises
    ------
    MissingDependencyError
        Without the ``[robot]`` extra.
    """

    def __init__(self, placement: ArmPlacement, units: str = "mm"):
        pin, coal = _import()
        self._pin, self._coal = pin, coal
        self.placement, self.units = placement, units
        self.scale = mm_per_unit(units) / 1000.0
        description, urdf = arm_description(placement.model)
        self.description = description
        full, collision = _load_urdf(str(urdf))
        arm_ids = {full.getJointId(name) for name in description.joints}
        locked = [j for j in range(1, full.njoints) if j not in arm_ids]
        model, collision = pin.buildReducedModel(full, collision, locked, pin.neutral(full))
        base = np.array(placement.base_pose, dtype=np.float64)
        base[:3, 3] *= self.scale
        # The base pose goes into the root joint's placement so every frame comes out in the cell's frame.
        for j in range(1, model.njoints):
            if model.parents[j] == 0:
                model.jointPlacements[j] = pin.SE3(base[:3, :3], base[:3, 3]) * model.jointPlacements[j]
        for f in model.frames:
            if f.parentJoint == 0:
                f.placement = pin.SE3(base[:3, :3], base[:3, 3]) * f.placement
        for g in collision.geometryObjects:
            if g.parentJoint == 0:
                g.placement = pin.SE3(base[:3, :3], base[:3, 3]) * g.placement
        self.model, self.data = model, model.createData()
        self._links = [(g.name.rsplit("_", 1)[0], i, g) for i, g in enumerate(collision.geometryObjects)
                       if g.name.rsplit("_", 1)[0] in description.links]
        self._root_link = description.links[0]
        # Bounding-sphere radius of each link mesh about its frame's origin (m), for a quick reject.
        self._radii = [self._radius(g.geometry) for _, _, g in self._links]
        self.collision_model = collision
        self.collision_data = collision.createData()
        self._flange = model.getFrameId(description.flange)
        self.joint_names = tuple(model.names[j] for j in range(1, model.njoints))
        self.lower = np.array(model.lowerPositionLimit, dtype=np.float64)
        self.upper = np.array(model.upperPositionLimit, dtype=np.float64)
        n = model.nq
        self.max_velocity = np.array(placement.max_velocity or model.velocityLimit, dtype=np.float64)
        self.max_acceleration = np.array(placement.max_acceleration or description.max_acceleration, dtype=np.float64)
        self.home = np.clip(np.array(placement.home or description.home, dtype=np.float64), self.lower, self.upper)
        pin.forwardKinematics(model, self.data, self.home)
        #: (3,) float: the second joint's origin (the shoulder), assembly frame and units
        self.shoulder = np.array(self.data.oMi[min(2, model.njoints - 1)].translation) / self.scale
        if not (len(self.max_velocity) == len(self.max_acceleration) == len(self.home) == n):
            raise AssertionError("arm limits do not match the URDF's joints")

    @property
    def dof(self) -> int:
        return self.model.nq

    # ---- kinematics ----

    def _flange_se3(self, q: np.ndarray):
        pin = self._pin
        pin.forwardKinematics(self.model, self.data, q)
        return pin.updateFramePlacement(self.model, self.data, self._flange)

    def fk(self, q) -> np.ndarray:
        """(4, 4) float: the flange pose at `q` (n,), assembly frame and units."""
        m = self._flange_se3(np.asarray(q, dtype=np.float64))
        pose = np.eye(4)
        pose[:3, :3] = m.rotation
        pose[:3, 3] = m.translation / self.scale
        return pose

    def _solve(self, target, q0: np.ndarray, position_only: bool) -> tuple[np.ndarray, float, float]:
        pin = self._pin
        q = q0.copy()
        for _ in range(_REACH_ITERATIONS if position_only else _ITERATIONS):
            current = self._flange_se3(q)
            error = pin.log6(current.actInv(target)).vector
            if position_only:
                # Position error in the world frame: move the flange's origin only.
                err_w = target.translation - current.translation
                if np.linalg.norm(err_w) < IK_POSITION_TOL_M:
                    break
                jac = pin.computeFrameJacobian(self.model, self.data, q, self._flange,
                                               pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
                err = err_w
            else:
                if np.linalg.norm(error[:3]) < IK_POSITION_TOL_M and np.linalg.norm(error[3:]) < IK_ANGLE_TOL_RAD:
                    break
                jac = pin.computeFrameJacobian(self.model, self.data, q, self._flange, pin.ReferenceFrame.LOCAL)
                err = error
            step = jac.T @ np.linalg.solve(jac @ jac.T + _DAMPING * np.eye(len(err)), err)
            # A joint at its limit that the step pushes further stays there: solve again with
            # the others only, or the clipped step stalls short of a target they can reach.
            pinned = ((q <= self.lower) & (step < 0)) | ((q >= self.upper) & (step > 0))
            if pinned.any() and not pinned.all():
                free = jac[:, ~pinned]
                step = np.zeros_like(step)
                step[~pinned] = free.T @ np.linalg.solve(free @ free.T + _DAMPING * np.eye(len(err)), err)
            largest = np.abs(step).max()
            if largest > _MAX_STEP_RAD:
                step *= _MAX_STEP_RAD / largest
            q = np.clip(pin.integrate(self.model, q, step), self.lower, self.upper)
        current = self._flange_se3(q)
        error = pin.log6(current.actInv(target)).vector
        return q, float(np.linalg.norm(target.translation - current.translation)), float(np.linalg.norm(error[3:]))

    def ik(self, flange, seeds: Sequence[np.ndarray] = (), *, n_random: int = 16, seed: int = 0,
           measure: bool = True) -> IKResult:
        """Joint configuration that puts the flange at `flange` (4, 4), assembly frame and units.

        Parameters
        ----------
        flange : (4, 4) float
        seeds : sequence of (n,) float
            Tried first, in order (the previous solution along a path keeps it continuous).
        n_random : int
            Random seeds tried after `seeds` and the ready pose.
        seed : int
            Seed of the random seeds' generator.
        measure : bool
            On failure, measure how far the target lies beyond reach (``reach_deficit``, a
            long position-only solve); False leaves it 0 where only success matters.
        """
        pin = self._pin
        flange = np.asarray(flange, dtype=np.float64)
        target = pin.SE3(flange[:3, :3], flange[:3, 3] * self.scale)
        rng = np.random.default_rng(seed)
        starts = [np.asarray(s, dtype=np.float64) for s in seeds] + [self.home]
        starts += [rng.uniform(self.lower, self.upper) for _ in range(n_random)]
        best = None
        for q0 in starts:
            q, pos, ang = self._solve(target, np.clip(q0, self.lower, self.upper), position_only=False)
            if pos < 2 * IK_POSITION_TOL_M and ang < 2 * IK_ANGLE_TOL_RAD:
                return IKResult(q, pos / self.scale, ang)
            if best is None or pos + 0.1 * ang < best[1] + 0.1 * best[2]:
                best = (q, pos, ang)
        q, pos, ang = best
        if not measure:
            return IKResult(None, pos / self.scale, ang)
        q_pos, deficit, _ = self._solve(target, q, position_only=True)
        deficit = deficit if deficit > 1e-4 else 0.0
        return IKResult(None, pos / self.scale, ang, deficit / self.scale)

    # ---- collision ----

    def obstacle_mesh(self, name: str, vertices: np.ndarray, triangles: np.ndarray) -> Obstacle:
        """An :class:`Obstacle` from a mesh in the assembly's frame and units."""
        coal = self._coal
        bvh = coal.BVHModelOBBRSS()
        bvh.beginModel(len(triangles), len(vertices))
        bvh.addVertices(np.asarray(vertices, dtype=np.float64) * self.scale)
        bvh.addTriangles(np.asarray(triangles, dtype=np.int64))
        bvh.endModel()
        v = np.asarray(vertices, dtype=np.float64) * self.scale
        return Obstacle(name, bvh, coal.Transform3s(), np.array([v.min(axis=0), v.max(axis=0)]))

    def obstacle_box(self, name: str, center, size) -> Obstacle:
        """An axis-aligned box :class:`Obstacle`; `center` (3,), `size` (3,) in assembly units."""
        coal = self._coal
        half, c = np.asarray(size, dtype=np.float64) * self.scale / 2, np.asarray(center, dtype=np.float64) * self.scale
        return Obstacle(name, coal.Box(*(2 * half)), coal.Transform3s(np.eye(3), c), np.array([c - half, c + half]))

    def hand_obstacles(self, hand: Hand, width: float, tcp, allowance: float) -> list[Obstacle]:
        """The hand's boxes with its jaws at `width`, its TCP at `tcp` (4, 4), each shrunk by
        `allowance` (as :meth:`attached_hand` shrinks them), as :class:`Obstacle` s; assembly
        frame and units in, metres inside."""
        coal = self._coal
        tcp = np.asarray(tcp, dtype=np.float64)
        out = []
        for box in hand.boxes(width):
            half = np.maximum(np.asarray(box.half_extents) - allowance, 1e-6) * self.scale
            centre = (tcp[:3, :3] @ np.asarray(box.center) + tcp[:3, 3]) * self.scale
            corners = box.corners(tcp) * self.scale
            out.append(Obstacle(f"hand {box.name}", coal.Box(*(2 * half)), coal.Transform3s(tcp[:3, :3], centre),
                                np.array([corners.min(axis=0), corners.max(axis=0)])))
        return out

    def distance(self, moved: Obstacle, offset, other: Obstacle) -> float:
        """Distance between `moved` translated by `offset` (3,) and `other`, assembly units:
        exact for meshes and boxes apart (coal's distance query), 0 or less where they meet."""
        coal = self._coal
        t = moved.transform
        shifted = coal.Transform3s(t.getRotation(), t.getTranslation() + np.asarray(offset, dtype=np.float64) * self.scale)
        result = coal.DistanceResult()
        gap = coal.distance(moved.geometry, shifted, other.geometry, other.transform, coal.DistanceRequest(), result)
        return float(gap) / self.scale

    def link_poses(self, q) -> list[tuple[str, np.ndarray]]:
        """``(link, (4, 4) pose)`` of every collision mesh at `q`, assembly frame and units."""
        self._place(np.asarray(q, dtype=np.float64))
        out = []
        for (link, _, g), placement in zip(self._links, self._placements(), strict=True):
            pose = np.eye(4)
            pose[:3, :3], pose[:3, 3] = placement.rotation, placement.translation / self.scale
            out.append((link, pose))
        return out

    def link_meshes(self) -> list[tuple[str, np.ndarray, np.ndarray]]:
        """``(link, vertices (v, 3), triangles (t, 3))`` of every collision mesh in its own frame,
        assembly units (to draw the arm)."""
        out = []
        for link, _, g in self._links:
            geom = g.geometry
            vertices = np.array([geom.vertices(i) for i in range(geom.num_vertices)]) / self.scale
            tris = geom.tri_indices
            triangles = np.array([[tris(i)[k] for k in range(3)] for i in range(geom.num_tris)], dtype=np.int64)
            out.append((link, vertices, triangles))
        return out

    @staticmethod
    def _radius(geometry) -> float:
        if hasattr(geometry, "num_vertices"):
            v = np.array([geometry.vertices(i) for i in range(geometry.num_vertices)])
            return float(np.linalg.norm(v, axis=1).max())
        return float(np.linalg.norm(geometry.halfSide))

    def _place(self, q: np.ndarray) -> None:
        pin = self._pin
        pin.forwardKinematics(self.model, self.data, q)
        pin.updateGeometryPlacements(self.model, self.data, self.collision_model, self.collision_data)

    def _placements(self):
        return [self.collision_data.oMg[i] for _, i, _ in self._links]

    def collisions(self, q, obstacles: Sequence[Obstacle], *, attached: Sequence[tuple[str, object, np.ndarray]] = (),
                   first: bool = True, skip_root: Sequence[str] = ()) -> list[tuple[str, str]]:
        """Which arm links (and what the flange carries) touch which obstacles at `q`.

        Parameters
        ----------
        q : (n,) float
        obstacles : sequence of Obstacle
        attached : sequence of (name, coal geometry, (4, 4) pose in the flange frame, centre (3,), radius)
            What rides on the flange, metres, with a bounding sphere in the geometry's frame:
            the hand's boxes, a carried part (:meth:`attached_hand`, :meth:`attached_mesh`).
        first : bool
            Stop at the first contact.
        skip_root : sequence of str
            Obstacles the base link stands on or beside (the floor tables), never checked against it.

        Returns
        -------
        list of (str, str)
            ``(link or attached name, obstacle name)``; empty when the arm is clear.
        """
        pin, coal = self._pin, self._coal
        q = np.asarray(q, dtype=np.float64)
        self._place(q)
        placements = self._placements()
        pieces = [(link, g.geometry, coal.Transform3s(p.rotation, p.translation), p.translation, r)
                  for (link, _, g), p, r in zip(self._links, placements, self._radii, strict=True)]
        if attached:
            flange = pin.updateFramePlacement(self.model, self.data, self._flange)
            for name, geometry, local, center, radius in attached:
                world = flange * pin.SE3(local[:3, :3], local[:3, 3])
                pieces.append((name, geometry, coal.Transform3s(world.rotation, world.translation),
                               world.act(np.asarray(center, dtype=np.float64)), radius))
        if not obstacles:
            return []
        centers = np.array([p[3] for p in pieces])
        radii = np.array([p[4] for p in pieces])
        lo = np.array([o.bounds[0] for o in obstacles])
        hi = np.array([o.bounds[1] for o in obstacles])
        # Bounding sphere against axis-aligned box, every pair at once; coal only for the near ones.
        gap = np.maximum(lo[None] - centers[:, None], 0) + np.maximum(centers[:, None] - hi[None], 0)
        near = np.einsum("poi,poi->po", gap, gap) <= radii[:, None] ** 2
        hits = []
        request = coal.CollisionRequest()
        for i, j in zip(*np.nonzero(near), strict=True):
            name, geometry, transform = pieces[i][:3]
            obstacle = obstacles[j]
            if name == self._root_link and obstacle.name in skip_root:
                continue
            result = coal.CollisionResult()
            if coal.collide(geometry, transform, obstacle.geometry, obstacle.transform, request, result):
                hits.append((name, obstacle.name))
                if first:
                    return hits
        return hits

    def attached_hand(self, hand: Hand, width: float, allowance: float) -> list[tuple[str, object, np.ndarray]]:
        """The hand's boxes as `attached` pieces for :meth:`collisions`, each shrunk by `allowance`
        (assembly units) so that a pad resting on a part is not a collision."""
        coal = self._coal
        out = []
        for box in hand.boxes(width):
            half = np.maximum(np.asarray(box.half_extents) - allowance, 1e-6) * self.scale
            local = np.eye(4)
            local[:3, 3] = (np.asarray(box.center) + [0.0, 0.0, hand.flange_offset]) * self.scale
            out.append((f"hand {box.name}", coal.Box(*(2 * half)), local, np.zeros(3), float(np.linalg.norm(half))))
        if isinstance(hand, NutRunner):
            # The socket's walls are its boxes and the four prisms between the box tube's hole
            # and the hexagon: a socket over a nut on a crowded flange meets a neighbour there.
            for name, corners in hand.corner_prisms(width):
                points = (_shrunk_prism(corners, allowance) + [0.0, 0.0, hand.flange_offset]) * self.scale
                centre = points.mean(axis=0)
                vertices = coal.StdVec_Vec3s()
                vertices.extend(np.ascontiguousarray(points - centre))
                local = np.eye(4)
                local[:3, 3] = centre
                out.append((f"hand {name}", coal.Convex.convexHull(vertices, False, None), local, np.zeros(3),
                            float(np.linalg.norm(points - centre, axis=1).max())))
        return out

    def attached_mesh(self, name: str, vertices: np.ndarray, triangles: np.ndarray, flange_at_grasp) -> tuple:
        """A carried part as an `attached` piece: its mesh (assembly frame and units, as it was
        when the hand closed on it) and the flange pose (4, 4) at that moment."""
        obstacle = self.obstacle_mesh(name, vertices, triangles)
        inverse = np.linalg.inv(np.asarray(flange_at_grasp, dtype=np.float64))
        local = inverse.copy()
        local[:3, 3] *= self.scale
        center = (obstacle.bounds[0] + obstacle.bounds[1]) / 2
        radius = float(np.linalg.norm(obstacle.bounds[1] - obstacle.bounds[0]) / 2)
        # The sphere's centre in the geometry's own frame (world coordinates at the grasp).
        return (name, obstacle.geometry, local, center, radius)
