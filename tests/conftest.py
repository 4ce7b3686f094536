import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))


@pytest.fixture(scope="session")
def shared_data():
    """The peer project's test data (Siconos LCPs and 2-D friction-contact problems), kept in
    ``tests/data`` with their licence notes, so that a clone alone runs every test."""
    return Path(__file__).parent / "data"
