import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))


@pytest.fixture(scope="session")
def shared_data():
    """The peer project's test data (Siconos LCPs and 2-D friction-contact problems), kept in
    ``tests/data`` with their licence notes, so that a clone alone runs every test."""
    return Path(__file__).parent / "data"


@pytest.fixture(scope="session")
def executed_notebook():
    """``run(path)``: the tutorial notebook at ``path`` executed by nbclient in its own folder (as a
    reader runs it), once per session: the tutorial tests and the site build share the runs."""
    nbformat = pytest.importorskip("nbformat", reason="the tutorials need nbformat: pip install '.[docs]'")
    nbclient = pytest.importorskip("nbclient", reason="the tutorials need nbclient: pip install '.[docs]'")
    done = {}

    def run(path):
        if path not in done:
            book = nbformat.read(path, as_version=4)
            nbclient.NotebookClient(book, timeout=600, kernel_name="python3",
                                    resources={"metadata": {"path": str(path.parent)}}).execute()
            done[path] = book
        return done[path]

    return run
