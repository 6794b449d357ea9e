import numpy as np
import pytest
from PIL import Image

from glare.errors import InputError, UnknownPartError
from glare.model import Assembly, Unremoved
from glare.report.pictures import render_step, short_names
from glare.report.plan_report import write_plan_report
from glare.report.render import BACKGROUND, fit_camera, render

from .helpers_report import box_part, lift_plan, red_mask


def _projected_box(camera, part):
    xy, _ = camera.project(part.vertices)
    return xy.min(axis=0), xy.max(axis=0)


class TestRender:
    def test_not_blank_and_every_part_visible(self, row):
        image = render(row, width=160, height=120)
        assert image.shape == (120, 160, 3) and image.dtype == np.uint8
        drawn = (image != BACKGROUND).any(axis=2)
        assert 0.05 < drawn.mean() < 0.9
        # Distinct part colours: at least three clearly different non-background colours.
        colours = {tuple(c // 32) for c in image[drawn]}
        assert len(colours) >= 3

    @pytest.mark.parametrize("name", ["left", "middle", "right"])
    def test_highlight_lies_in_the_parts_projection(self, row, name):
        camera = fit_camera(row.bounds, 200, 150)
        image = render(row, camera=camera, highlight=name, supersample=1)
        red = red_mask(image)
        assert red.sum() > 50
        lo, hi = _projected_box(camera, row.part(name))
        ys, xs = np.nonzero(red)
        assert xs.min() >= lo[0] - 1 and xs.max() <= hi[0] + 1
        assert ys.min() >= lo[1] - 1 and ys.max() <= hi[1] + 1
        # Hardly any of it falls in another cube's projection (the boxes touch only at corners).
        for other in set(row.names) - {name}:
            olo, ohi = _projected_box(camera, row.part(other))
            inside = (xs > olo[0] + 2) & (xs < ohi[0] - 2) & (ys > olo[1] + 2) & (ys < ohi[1] - 2)
            assert inside.mean() < 0.2

    def test_hidden_part_leaves_background(self, row):
        camera = fit_camera(row.bounds, 200, 150)
        image = render(row, camera=camera, hidden=["right"], supersample=1)
        lo, hi = _projected_box(camera, row.part("right"))
        centre = ((lo + hi) / 2).astype(int)
        assert tuple(image[centre[1], centre[0]]) == BACKGROUND

    def test_occluded_highlight_shows_through(self):
        shell = box_part("shell", (4, 4, 4), (0, 0, 0))
        core = box_part("core", (1, 1, 1), (0, 0, 0))
        assembly = Assembly("nested", (shell, core))
        camera = fit_camera(assembly.bounds, 160, 160)
        assert red_mask(render(assembly, camera=camera, highlight="core", xray=False)).sum() == 0
        red = red_mask(render(assembly, camera=camera, highlight="core", supersample=1))
        lo, hi = _projected_box(camera, core)
        ys, xs = np.nonzero(red)
        assert red.sum() > 20
        assert lo[0] - 1 <= xs.mean() <= hi[0] + 1 and lo[1] - 1 <= ys.mean() <= hi[1] + 1

    def test_offsets_move_the_part(self, row):
        camera = fit_camera(row.bounds + np.array([[0, 0, 0], [0, 0, 6]]), 200, 150)
        still = red_mask(render(row, camera=camera, highlight="middle", supersample=1))
        lifted = red_mask(render(row, camera=camera, highlight="middle", supersample=1,
                                 offsets={"middle": (0, 0, 4.0)}))
        # Image y grows downwards, and +z is up in the default view.
        assert np.nonzero(lifted)[0].mean() < np.nonzero(still)[0].mean() - 20

    def test_bad_arguments(self, row):
        with pytest.raises(UnknownPartError, match="no part 'nope'"):
            render(row, highlight="nope")
        with pytest.raises(InputError, match="8x8"):
            render(row, width=4, height=4)
        with pytest.raises(InputError, match="shape"):
            render(row, colors=np.zeros((2, 3)))

    def test_input_not_modified(self, row):
        before = [p.vertices.copy() for p in row.parts]
        render(row, offsets={"left": (1, 1, 1)}, width=64, height=48)
        assert all(np.array_equal(b, p.vertices) for b, p in zip(before, row.parts))


def test_step_image_highlights_the_removed_part(row):
    plan = lift_plan(row, ["right", "middle", "left"])
    camera = fit_camera(row.bounds, 240, 180)
    image = render_step(row, plan, 1, camera=camera)
    lo, hi = _projected_box(camera, row.part("middle"))
    ys, xs = np.nonzero(red_mask(image))
    # The part and its arrow (drawn upwards from the part's centre) are the red pixels.
    assert lo[0] - 2 <= np.median(xs) <= hi[0] + 2
    assert ys.min() < lo[1]  # the arrow reaches above the part


def test_short_names_strip_the_common_prefix():
    assert short_names(["truck_s1", "truck_s10"]) == ["s1", "s10"]
    assert short_names(["a_1", "a_2"]) == ["a_1", "a_2"]


class TestPlanReport:
    def test_files_and_html(self, row, tmp_path):
        plan = lift_plan(row, ["right", "middle", "left"])
        index = write_plan_report(row, plan, tmp_path, width=200, height=150)
        names = {p.name for p in tmp_path.iterdir()}
        assert {"assembled.png", "exploded.png", "disassembly.gif", "index.html",
                "step_001.png", "step_002.png", "step_003.png"} <= names
        gif = Image.open(tmp_path / "disassembly.gif")
        assert gif.n_frames >= 3 * 3 + 2
        text = index.read_text()
        assert text.count("data:image/png;base64,") >= 5 and "data:image/gif;base64," in text
        assert "pull +z 2.0; put" in text and "Failure report" not in text

    def test_failure_report(self, row, tmp_path):
        plan = lift_plan(row, ["right"], success=False,
                         unremoved=[Unremoved("middle", "blocked", blocked_by={"+z": ["left"]}),
                                    Unremoved("left", "blocked", blocked_by={"-x": ["middle"]})])
        text = write_plan_report(row, plan, tmp_path, width=160, height=120, gif=False).read_text()
        assert "Failure report" in text and "+z: left" in text
        assert (tmp_path / "unremoved.png").is_file()
        assert red_mask(np.asarray(Image.open(tmp_path / "unremoved.png").convert("RGB"))).sum() > 100

    def test_plan_for_another_assembly(self, row, tmp_path):
        plan = lift_plan(row, ["right"])
        other = Assembly("other", (box_part("solo", (1, 1, 1), (0, 0, 0)),))
        with pytest.raises(InputError, match="lacks: right"):
            write_plan_report(other, plan, tmp_path)
