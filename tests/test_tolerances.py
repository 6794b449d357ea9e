import math

import pytest

from glare.errors import InputError
from glare.tolerances import ISO2768_TABLE, TOLERANCES, Tolerances, tolerance


class TestTolerance:
    @pytest.mark.parametrize(
        "length, cls, expected",
        [(1.0, "f", 0.05), (5.0, "m", 0.1), (10.0, "m", 0.2), (50.0, "m", 0.3), (200.0, "c", 1.2),
         (500.0, "v", 4.0), (1500.0, "f", 0.5), (3000.0, "m", 2.0), (30.0, "m", 0.2), (30.01, "m", 0.3)],
    )
    def test_table_cells(self, length, cls, expected):
        assert tolerance(length, cls) == expected

    def test_range_upper_bound_is_inclusive(self):
        # ISO 2768 ranges are "over 6 up to 30": 6 mm belongs to the 3-6 row
        assert tolerance(6.0, "c") == 0.3
        assert tolerance(6.0001, "c") == 0.5

    def test_missing_cells_use_the_nearest_defined_one(self):
        assert ISO2768_TABLE["v"][0] is None and ISO2768_TABLE["f"][-1] is None
        assert tolerance(1.0, "v") == 0.5
        assert tolerance(3500.0, "f") == 0.5

    def test_classes_are_ordered(self):
        for length in (2, 20, 200, 2000):
            values = [tolerance(length, c) for c in "fmcv"]
            assert values == sorted(values)

    @pytest.mark.parametrize("bad", [-1.0, math.nan, math.inf])
    def test_bad_length(self, bad):
        with pytest.raises(InputError, match="nominal length"):
            tolerance(bad, "m")

    def test_bad_class(self):
        with pytest.raises(InputError, match="f, m, c, v"):
            tolerance(10, "x")


class TestTolerances:
    def test_frozen(self):
        with pytest.raises(Exception):
            TOLERANCES.contact = 1.0

    def test_with_class(self):
        t = TOLERANCES.with_class("C")
        assert t.iso_class == "c" and t.linear(50) == 0.8
        assert TOLERANCES.iso_class == "m"

    def test_rejects_negative(self):
        with pytest.raises(InputError, match="contact"):
            Tolerances(contact=-1)
