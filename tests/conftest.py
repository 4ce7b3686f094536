import inspect
import re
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


#: markers by what a test does, from its source (the slow ones are marked by hand: ``slow``)
_SUBPROCESS = re.compile(r"subprocess\.|sys\.executable|Popen\(")
_DASK = re.compile(r"LocalCluster|distributed\.Client")


def pytest_collection_modifyitems(items):
    """Mark each test ``subprocess`` where its source (or its module's helper it names) starts a
    child process, ``dask`` where it starts a Dask cluster, so that ``-m "not subprocess"`` and the
    like select a tier; the README's command runs them all."""
    for item in items:
        fn = getattr(item, "function", None)
        if fn is None:
            continue
        try:
            source = inspect.getsource(fn)
        except (OSError, TypeError):
            continue
        if _SUBPROCESS.search(source):
            item.add_marker(pytest.mark.subprocess)
        if _DASK.search(source) or "client" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.dask)
