import pytest

from .helpers_report import make_row


@pytest.fixture
def row():
    return make_row()
