"""The gravity family: +z up, groups that are one unit, stable_before, the cantilever trap."""

from dataclasses import replace

import networkx as nx
import numpy as np
import pytest
import shapely
import trimesh

from glare.generate import FAMILIES, Builder, check_generated, generate_assembly, truth_plan, truth_to_dict
from glare.generate.builder import z_rotation
from glare.generate.families.gravity import DESIGNS, gravity
from glare.geometry.sweep import CollisionWorld
from glare.verify import validate

SEEDS = (0, 1)
#: Target part count per design: enough for its optional parts (the cantilever's ledge).
TARGET = {"cartridge": 10, "riveted": 9, "chain": 4, "cantilever": 7}
#: A part that only this design makes.
MARK = {"cartridge": "cartridge", "riveted": "rivet_0", "chain": "link_0", "cantilever": "beam"}
UP = np.array([0.0, 0.0, 1.0])


def _build(designs, seed, target):
    b = Builder("gravity", seed, np.random.default_rng(seed))
    gravity(b, target, designs=designs)
    return b.build(f"gravity-{'-'.join(designs)}-{seed}")


@pytest.fixture(scope="module")
def built():
    """(design, seed) -> Generated, one design alone on its base; plus one of two designs."""
    out = {(d, s): _build((d,), s, TARGET[d]) for d in DESIGNS for s in SEEDS}
    out[("riveted+cantilever", 0)] = _build(("riveted", "cantilever"), 0, 16)
    return out


def _design(gen, direction) -> np.ndarray:
    """A design-frame direction in the world."""
    return gen.rotation @ np.asarray(direction, dtype=np.float64)


def _assembly_position(gen) -> dict:
    """Part -> index of the step that places it in the reversed true sequence."""
    return {p: k for k, s in enumerate(reversed(gen.sequence)) for p in s.parts}


def test_every_design_is_drawn_and_some_draws_combine_two():
    lo, hi = FAMILIES["gravity"].parts
    seen = set()
    for seed in range(40):
        rng = np.random.default_rng([seed, 0])
        b = Builder("gravity", seed, rng)
        gravity(b, int(rng.integers(lo, hi + 1)))  # the design alone, no tessellation
        names = {n for n in DESIGNS if MARK[n] in b}
        seen.add(frozenset(names))
        assert 1 <= len(names) <= 2
    assert set().union(*seen) == set(DESIGNS)
    assert any(len(s) == 2 for s in seen)


def test_a_generated_assembly_passes_its_checks_and_validates():
    gen = generate_assembly("gravity", 5, parts_max=12)
    assert gen.validation == "valid"
    assert gen.family == "gravity" and gen.translational and not gen.remaining


@pytest.mark.parametrize("design", DESIGNS)
def test_up_stays_up(built, design):
    gen = built[(design, 0)]
    assert np.allclose(gen.up, UP)
    assert np.allclose(gen.rotation[:, 2], UP) and np.allclose(gen.rotation[2], UP)
    # turned about z all the same: nothing downstream may assume axis-aligned x and y
    assert not np.allclose(np.abs(gen.rotation), np.eye(3), atol=1e-3)
    truth = truth_to_dict(gen)
    assert truth["up"] == [0.0, 0.0, 1.0]
    assert truth["stable_before"] == [list(p) for p in gen.stable_before]


def test_other_families_write_no_gravity_keys():
    gen = generate_assembly("bolted", 11, parts_max=4, check=False)
    truth = truth_to_dict(gen)
    assert gen.up is None and not (set(truth) & {"up", "groups", "modules", "stable_before"})
    assert all("parts" not in step for step in truth["sequence"])


def test_a_rotation_that_tilts_up_is_refused():
    b = Builder("gravity", 0, np.random.default_rng(0))
    gravity(b, 4, designs=("chain",))
    tilt = np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]])
    with pytest.raises(ValueError, match="keeps \\+z up"):
        b.build("tilted", rotation=tilt)
    turned = b.build("turned", rotation=z_rotation(np.random.default_rng(1)))
    assert np.allclose(turned.up, UP)


@pytest.mark.parametrize("designs", [("gears",), ("chain", "chain"), ()])
def test_bad_design_names_are_refused(designs):
    with pytest.raises(ValueError, match="designs must be"):
        gravity(Builder("gravity", 0, np.random.default_rng(0)), 8, designs=designs)


@pytest.mark.parametrize("design", DESIGNS)
@pytest.mark.parametrize("seed", SEEDS)
def test_stable_before_holds_in_the_reversed_sequence(built, design, seed):
    gen = built[(design, seed)]
    placed = _assembly_position(gen)
    assert gen.stable_before
    for a, b in gen.stable_before:
        assert placed[a] < placed[b], (a, b)
    # the check can fail: read as an assembly order, the disassembly puts what rests on a part first
    unreversed = {p: k for k, s in enumerate(gen.sequence) for p in s.parts}
    assert not any(unreversed[a] < unreversed[b] for a, b in gen.stable_before)
    # every part standing on the base has the pair, and the base is placed first
    on_base = {r.other("base") for r in gen.relations.of_part("base")
               if r.type.value == "congruent" and abs(r.direction @ UP) > 0.999}
    assert on_base and {b for a, b in gen.stable_before if a == "base"} == on_base - set(gen.relations.threaded)
    assert gen.sequence[-1].part == "base"


@pytest.mark.parametrize("design", DESIGNS)
def test_geometry_alone_orders_no_stable_before_pair(built, design):
    """Each pair is gravity's: the support leaves downwards from under the part it carries."""
    gen = built[(design, 0)]
    world = CollisionWorld(gen.assembly())
    for a, b in gen.stable_before:
        assert world.sweep(a, -UP, [b]).free, (a, b)
        # the check can fail: the part resting on a cannot go down through it
        assert world.sweep(b, -UP, [a]).blockers == (a,), (a, b)


def test_the_self_check_rejects_a_broken_order_or_group(built):
    gen = built[("cantilever", 0)]
    assert check_generated(gen, validate=False).ok
    flipped = check_generated(replace(gen, stable_before=(("beam", "post_0"),)), validate=False)
    assert flipped.unstable_pairs == [("beam", "post_0")] and not flipped.ok
    # the beam lifts off its posts: the three are no group
    loose = check_generated(replace(gen, groups=(("beam", "post_0", "post_1"),)), validate=False)
    assert any(p == "beam" for p, _ in loose.loose_groups) and not loose.ok


def _top_face(vertices: np.ndarray) -> shapely.Polygon:
    """xy outline of a box-like part's top face (world frame, +z up)."""
    top = vertices[vertices[:, 2] > vertices[:, 2].max() - 1e-6]
    return shapely.MultiPoint(top[:, :2]).convex_hull


def _centre_of_mass(gen, part) -> np.ndarray:
    vertices, triangles = gen.meshes[part]
    mesh = trimesh.Trimesh(vertices, triangles, process=False)
    assert mesh.is_volume
    return np.asarray(mesh.center_mass)


@pytest.mark.parametrize("seed", SEEDS)
def test_the_beam_tips_on_either_post_alone(built, seed):
    gen = built[("cantilever", seed)]
    com = shapely.Point(_centre_of_mass(gen, "beam")[:2])
    tops = [_top_face(gen.meshes[p][0]) for p in ("post_0", "post_1")]
    for top in tops:
        assert top.area > 0 and not top.contains(com) and top.distance(com) > 1.0
    assert shapely.union_all(tops).convex_hull.contains(com)
    # both posts hold it: the pairs are there, and the beam rests on both top faces
    assert {("post_0", "beam"), ("post_1", "beam")} <= set(gen.stable_before)
    beam_bottom = gen.meshes["beam"][0][:, 2].min()
    assert all(gen.meshes[p][0][:, 2].max() == pytest.approx(beam_bottom, abs=1e-6) for p in ("post_0", "post_1"))


@pytest.mark.parametrize("seed", SEEDS)
def test_a_post_slides_out_from_under_the_beam(built, seed):
    """The trap: geometry lets a post go first; only gravity says no."""
    gen = built[("cantilever", seed)]
    world = CollisionWorld(gen.assembly())
    for post in ("post_0", "post_1"):
        sideways = [world.sweep(post, _design(gen, d), gen.names).free for d in ((0, 1, 0), (0, -1, 0))]
        assert any(sideways), post
    # and the beam itself is free upwards at once
    assert world.sweep("beam", UP, gen.names).free


def test_the_shelf_overhangs_its_ledge_until_the_strut_is_in(built):
    gen = next(g for g in built.values() if "shelf" in g.names)
    com = shapely.Point(_centre_of_mass(gen, "shelf")[:2])
    patches = {}
    for r in gen.relations.of_part("shelf"):
        assert r.region.polygon is not None
        patches.setdefault(r.other("shelf"), []).append(shapely.Polygon(r.region.polygon[:, :2]))
    assert set(patches) == {"pillar", "strut"}
    supports = {k: shapely.union_all(v) for k, v in patches.items()}
    for patch in supports.values():
        assert not patch.contains(com) and patch.distance(com) > 1.0
    assert shapely.union_all(list(supports.values())).convex_hull.contains(com)
    assert {("pillar", "shelf"), ("strut", "shelf")} <= set(gen.stable_before)


@pytest.mark.parametrize("design", ["riveted", "chain"])
@pytest.mark.parametrize("seed", SEEDS)
def test_groups_are_connected_and_interlocked(built, design, seed):
    gen = built[(design, seed)]
    (group,) = gen.groups
    members = set(group)
    graph = nx.Graph()
    graph.add_nodes_from(group)
    graph.add_edges_from(r.parts for r in gen.relations if set(r.parts) <= members)
    assert nx.is_connected(graph)
    world = CollisionWorld(gen.assembly())
    axes = [_design(gen, sign * e) for e in np.eye(3) for sign in (1, -1)]
    for part in group:
        others = [p for p in group if p != part]
        for d in axes:
            assert world.sweep(part, d, others).blockers, (part, d.round(3))
    # the whole group leaves in one step, grasped by its first member
    (step,) = [s for s in gen.sequence if len(s.parts) > 1]
    assert set(step.parts) == members and step.part == group[0]


def test_a_module_is_fastened_not_grouped(built):
    gen = built[("cartridge", 0)]
    assert gen.modules == (("cartridge", "bearing", "shaft"),) and gen.groups == ()
    screws = {r.parts[0] for r in gen.relations if r.type.value == "screwed"}
    assert screws and screws <= gen.relations.threaded and not screws & set(gen.modules[0])
    # the screws join the cartridge to the frame
    assert all({r.other(s) for r in gen.relations.of_part(s) if r.type.value == "screwed"} == {"frame"} for s in screws)


@pytest.mark.parametrize("key", sorted(TARGET) + ["riveted+cantilever"])
def test_true_plan_validates(built, key):
    gen = built[(key, 0)]
    plan = truth_plan(gen)
    groups = [s for s in plan.steps if s.is_group]
    assert len(groups) == len(gen.groups)
    assert sorted(p for s in plan.steps for p in s.parts) == sorted(gen.names) and plan.success
    report = validate(gen.assembly(), plan)
    assert report.valid, report.failures[:3]
    if groups:
        # the check can fail: the group's members pulled out one by one collide with each other
        k = plan.steps.index(groups[0])
        singles = tuple(replace(groups[0], part=m, parts=(m,)) for m in groups[0].parts)
        steps = plan.steps[:k] + singles + plan.steps[k + 1:]
        split = replace(plan, steps=tuple(replace(s, index=i) for i, s in enumerate(steps)))
        failures = validate(gen.assembly(), split).failures
        assert any(f.reason == "collision" for f in failures)
