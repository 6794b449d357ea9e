import numpy as np
import pytest

from glare.errors import DuplicatePartError, EmptyAssemblyError, InputError, InvalidMeshError, UnknownPartError
from glare.model import Assembly, Face, Part, Plan, Relation, RelationalModel, SDof, Step, SurfaceType
from glare.model.plan import direction_label


def _tetra(name="p", offset=(0, 0, 0)):
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float) + offset
    t = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    return Part(name, v, t)


class TestPart:
    def test_arrays_are_read_only(self):
        p = _tetra()
        with pytest.raises(ValueError):
            p.vertices[0, 0] = 5.0
        assert p.face_ids.tolist() == [-1] * 4

    def test_input_not_modified(self):
        v = np.zeros((3, 3))
        v[1, 0] = v[2, 1] = 1
        Part("p", v, [[0, 1, 2]])
        v[0, 0] = 7  # the part holds its own copy
        assert v[0, 0] == 7

    def test_nan_rejected(self):
        v = np.array([[0, 0, 0], [1, 0, np.nan], [0, 1, 0]])
        with pytest.raises(InvalidMeshError, match=r"NaN.*\[1\]"):
            Part("bad", v, [[0, 1, 2]])

    def test_no_triangles(self):
        with pytest.raises(InvalidMeshError, match="no triangles"):
            Part("bad", np.zeros((3, 3)), np.zeros((0, 3), int))

    def test_bad_index(self):
        with pytest.raises(InvalidMeshError, match="outside"):
            Part("bad", np.zeros((3, 3)), [[0, 1, 3]])

    def test_transform_moves_faces(self):
        face = Face(0, SurfaceType.CYLINDER, 1.0, (0, 4), origin=[1, 0, 0], direction=[0, 0, 1], radius=2, is_hole=True)
        p = Part("p", _tetra().vertices, _tetra().triangles, [0] * 4, (face,))
        rot = np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1.0]])
        m = np.eye(4)
        m[:3, :3] = rot
        m[:3, 3] = [0, 0, 5]
        q = p.transformed(m)
        assert np.allclose(q.faces[0].origin, [0, 1, 5])
        assert np.allclose(q.faces[0].direction, [0, 0, 1])
        assert np.allclose(q.vertices[1], [0, 1, 5])
        assert q.faces[0].radius == 2 and q.faces[0].is_hole


class TestAssembly:
    def test_empty(self):
        with pytest.raises(EmptyAssemblyError):
            Assembly("x", ())

    def test_duplicate(self):
        with pytest.raises(DuplicatePartError, match="'a'"):
            Assembly("x", (_tetra("a"), _tetra("a")))

    def test_unknown_part_suggests(self):
        asm = Assembly("x", (_tetra("bolt"), _tetra("bolt#2")))
        with pytest.raises(UnknownPartError, match="did you mean bolt"):
            asm.part("Bolt")

    def test_bounds(self):
        asm = Assembly("x", (_tetra("a"), _tetra("b", (2, 0, 0))))
        assert np.allclose(asm.bounds, [[0, 0, 0], [3, 1, 1]])


class TestRelation:
    def test_direction_normalised(self):
        r = Relation("congruent", ("a", "b"), [0, 0, 0], [0, 0, 2])
        assert np.allclose(r.direction, [0, 0, 1])
        assert np.allclose(r.direction_for("b"), [0, 0, -1])
        assert np.allclose(r.swapped().direction, [0, 0, -1]) and r.swapped().parts == ("b", "a")

    @pytest.mark.parametrize(
        "kwargs, match",
        [({"type": "glued"}, "unknown relation type"), ({"parts": ("a", "a")}, "two different parts"),
         ({"direction": [0, 0, 0]}, "zero vector"), ({"direction": [0, np.nan, 1]}, "finite"),
         ({"confidence": 1.5}, r"\[0, 1\]"), ({"source": "oracle"}, "unknown relation source")],
    )
    def test_rejects(self, kwargs, match):
        args = {"type": "concentric", "parts": ("a", "b"), "origin": [0, 0, 0], "direction": [0, 0, 1]} | kwargs
        with pytest.raises(InputError, match=match):
            Relation(**args)

    def test_model_queries(self):
        r1 = Relation("congruent", ("a", "b"), [0, 0, 0], [0, 0, 1])
        r2 = Relation("screwed", ("c", "b"), [0, 0, 0], [0, 0, 1])
        m = RelationalModel((r1, r2), threaded={"c"})
        assert m.between("b", "c") == [r2] and len(m.of_part("b")) == 2
        assert m.counts() == {"congruent": 1, "concentric": 0, "screwed": 1}
        assert len(m.without_parts(["c"])) == 1


class TestPlan:
    def test_sdof_cost_order(self):
        order = sorted(SDof, key=lambda s: s.cost)
        assert [s.value for s in order] == ["free", "agpp", "fits", "rot", "lin", "fix"]

    def test_assembly_order_and_reorder(self):
        steps = [Step(i, n, 0, "fits", [0, 0, 1], 1.0) for i, n in enumerate("abc")]
        plan = Plan("x", "", ("a", "b", "c"), True, steps)
        assert plan.assembly_order == ["c", "b", "a"]
        re = plan.reordered(["c", "a", "b"])
        assert [s.part for s in re.steps] == ["c", "a", "b"] and [s.index for s in re.steps] == [0, 1, 2]
        with pytest.raises(ValueError):
            plan.reordered(["a", "b"])

    def test_direction_label(self):
        assert direction_label([1, 0, 0]) == "+x"
        assert direction_label([0, 0.6, 0.8]).startswith("(")
