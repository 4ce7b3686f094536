import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))


@pytest.fixture(scope="session")
def shared_data():
    """The peer project's test data in ../shared/data (beside the repository)."""
    here = Path(__file__).resolve().parents[1]
    for root in (here.parent / "shared" / "data", here / "shared" / "data"):
        if root.is_dir():
            return root
    if os.environ.get("CI"):
        pytest.fail("../shared/data must be beside the checkout in CI")
    pytest.skip("../shared/data is not beside this checkout")
