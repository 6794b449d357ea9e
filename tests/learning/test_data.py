"""Sampling, relation-volume labels, ISO 2768 augmentation and the on-disk dataset."""

import numpy as np
import pytest

pytest.importorskip("torch")

from glare.errors import InputError, MissingPathError
from glare.learning.dataset import PairDataset, build_dataset
from glare.learning.labels import relation_labels
from glare.learning.ops import ball_query, farthest_point_sample
from glare.learning.pairs import augmentation_offsets, sample_pair
from glare.learning.sampling import SampleConfig, sample_part
from glare.tolerances import tolerance

CONFIG = SampleConfig(n_points=512, n_centres=(128, 32, 8), k=(16, 16, 8))


class TestLabels:
    def test_congruent_volume_labels_the_contact_and_nothing_else(self, stacked_boxes):
        assembly, truth = stacked_boxes
        pair = sample_pair(assembly, ["top"], ["base"], CONFIG, np.random.default_rng(0), truth.relations)
        p = pair.points
        in_square = (np.abs(p[:, 2] - 5.0) < 0.05) & np.all((p[:, :2] > 2.05) & (p[:, :2] < 7.95), axis=1)
        far = np.abs(p[:, 2] - 5.0) > 0.5
        assert in_square.sum() > 50
        assert np.all(pair.labels[in_square] == 1)
        assert np.all(pair.labels[far] == 0)
        # Both parts carry the contact: the base's top face and the block's bottom.
        assert set(np.unique(pair.side[pair.labels == 1])) == {0, 1}

    def test_axial_band_labels_hole_wall_and_pin_only(self, pin_in_plate):
        assembly, truth = pin_in_plate
        pair = sample_pair(assembly, ["pin"], ["plate"], CONFIG, np.random.default_rng(1), truth.relations)
        p = pair.points
        radius = np.hypot(p[:, 0], p[:, 1])
        wall = (np.abs(radius - 2.0) < 0.05) & (p[:, 2] > 0.3) & (p[:, 2] < 4.7)
        assert wall.sum() > 30
        assert np.all(pair.labels[wall] == 2)
        assert np.all(pair.labels[p[:, 2] > 6.0] == 0)             # pin above the plate
        assert np.all(pair.labels[radius > 3.0] == 0)              # plate faces away from the hole

    def test_relation_without_region_is_labelled_from_facing_surfaces(self, stacked_boxes):
        assembly, truth = stacked_boxes
        bare = truth.relations[0].__class__("congruent", ("top", "base"), origin=(5, 5, 5), direction=(0, 0, 1))
        pair = sample_pair(assembly, ["top"], ["base"], CONFIG, np.random.default_rng(0), truth.relations)
        labels = relation_labels(pair.points, pair.normals, pair.part_names, pair.face_ids, [bare], 0.15,
                                 {n: assembly.part(n) for n in ("top", "base")})
        # The volume also takes side-wall points just above the contact; facing surfaces
        # are what both methods must agree on.
        facing = np.abs(pair.normals[:, 2]) > 0.9
        assert (labels[facing] == pair.labels[facing]).mean() > 0.98
        assert labels[facing].sum() > 50

    def test_no_relations_gives_all_none(self, stacked_boxes):
        assembly, _ = stacked_boxes
        pair = sample_pair(assembly, ["top"], ["base"], CONFIG, np.random.default_rng(0), ())
        assert not pair.labels.any()


class TestSampling:
    def test_points_lie_on_part_and_are_normalised(self, pin_in_plate):
        assembly, truth = pin_in_plate
        pair = sample_pair(assembly, ["pin"], ["plate"], CONFIG, np.random.default_rng(0))
        assert pair.xyz.shape == (512, 3) and pair.features().shape == (512, 7)
        assert pair.features(cross=True).shape == (512, 9)
        assert np.isclose(np.abs(pair.xyz).max(), 1.0, atol=1e-5)
        assert (pair.side == 0).sum() == 256
        assert np.allclose(np.linalg.norm(pair.normals, axis=1), 1.0, atol=1e-3)

    def test_edge_sampling_puts_points_on_the_hole_rim(self, pin_in_plate):
        assembly, _ = pin_in_plate
        plate = assembly.part("plate")
        rng = np.random.default_rng(0)
        plain = sample_part(plate, 2000, rng, edge_fraction=0.0)
        edged = sample_part(plate, 2000, rng, edge_fraction=0.3)
        def rim(s):
            r = np.hypot(s.points[:, 0], s.points[:, 1])
            return ((np.abs(r - 2.0) < 0.05) & ((s.points[:, 2] < 0.01) | (s.points[:, 2] > 4.99))).sum()
        assert rim(edged) > 5 * max(rim(plain), 1)

    def test_indices_are_valid_and_balls_hold_their_centre(self):
        xyz = np.random.default_rng(0).uniform(-1, 1, (300, 3))
        centres = farthest_point_sample(xyz, 50)
        assert len(set(centres.tolist())) == 50
        groups = ball_query(xyz, xyz[centres], 0.3, 8)
        assert groups.shape == (50, 8)
        assert np.all(np.any(groups == centres[:, None], axis=1))
        assert np.all(np.linalg.norm(xyz[groups] - xyz[centres][:, None], axis=2) <= 0.3 + 1e-12)

    @pytest.mark.parametrize("kwargs, match", [({"n_points": 33}, "even"), ({"n_centres": (600, 10, 4)}, "centres"),
                                               ({"thickness": 0.0}, "thickness")])
    def test_bad_config(self, kwargs, match):
        with pytest.raises(InputError, match=match):
            SampleConfig(**kwargs)


class TestAugmentation:
    def test_sixteen_shifts_by_the_iso_bounds_along_the_relation(self, pin_in_plate):
        assembly, truth = pin_in_plate
        offsets = augmentation_offsets(assembly, truth.relations, "pin", "plate", np.random.default_rng(0))
        assert len(offsets) == 16
        seen = set()
        for side, cls, offset in offsets:
            part = assembly.part(("pin", "plate")[side])
            assert np.linalg.norm(offset) == pytest.approx(tolerance(part.diagonal, cls))
            assert abs(offset @ truth.relations[0].direction) == pytest.approx(np.linalg.norm(offset))
            seen.add((side, cls, np.sign(offset @ truth.relations[0].direction)))
        assert len(seen) == 16                     # every class, part and sign once

    def test_variants_move_one_side_on_disk(self, pin_in_plate, tmp_path):
        assembly, truth = pin_in_plate
        info = build_dataset([(assembly, truth)], tmp_path, config=CONFIG, fractions=(1.0, 0.0, 0.0),
                             neighbours=False, negatives=0)
        assert info["splits"]["train"]["samples"] == 17
        data = PairDataset(tmp_path, "train")
        batch = data.batch(np.arange(17))
        base = batch["features"][0]
        pair_scale = None
        for i in range(1, 17):
            side = data.sample_side[i]
            moved = data.side[0] == side
            shift = batch["features"][i][:, :3] - base[:, :3]
            assert np.allclose(shift[~moved], 0.0)
            assert np.allclose(shift[moved], shift[moved][0], atol=1e-6)
            cls = "nfmcv"[data.tolerance_group[i]]
            part = assembly.part(("pin", "plate")[side])
            ratio = np.linalg.norm(shift[moved][0]) / tolerance(part.diagonal, cls)
            pair_scale = ratio if pair_scale is None else pair_scale
            assert ratio == pytest.approx(pair_scale, rel=1e-4)   # one normalisation for all
        assert np.array_equal(batch["labels"][0], batch["labels"][5])


class TestDataset:
    def test_split_is_by_assembly(self, stacked_boxes, pin_in_plate, tmp_path):
        items = [stacked_boxes, pin_in_plate]
        info = build_dataset(items, tmp_path, config=CONFIG, fractions=(0.5, 0.5, 0.0), augment=False)
        train, val = info["splits"]["train"]["assemblies"], info["splits"]["val"]["assemblies"]
        assert sorted(train + val) == ["pin", "stack"] and not set(train) & set(val)
        data = PairDataset(tmp_path, "val")
        assert {m.split("|")[0] for m in data.meta} == set(val)

    def test_missing_dataset(self, tmp_path):
        with pytest.raises(MissingPathError, match="glare dataset"):
            PairDataset(tmp_path / "nope")


def test_a_relation_with_faces_but_no_region_labels_its_faces_near_the_plane():
    import numpy as np

    from glare.model import Relation

    points = np.array([[0, 0, 0.0], [0, 0, 0.01], [0, 0, 5.0], [1, 0, 0.0]])
    parts = np.array(["a", "a", "a", "b"])
    face_ids = np.array([3, 3, 3, 7])
    relation = Relation("congruent", ("a", "b"), [0, 0, 0], [0, 0, 1], faces=((3,), (7,)))
    labels = relation_labels(points, np.tile([0, 0, 1.0], (4, 1)), parts, face_ids, [relation], thickness=0.1)
    assert labels.tolist() == [1, 1, 0, 1]
