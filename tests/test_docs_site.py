"""The documentation site builds from docs/ with warnings as errors (``mkdocs build --strict``):
the pages, the tutorials rendered with their outputs (run once by the tutorial tests' fixture) and
the API reference generated from the docstrings."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.notebook
@pytest.mark.slow
@pytest.mark.subprocess
def test_the_site_builds_without_warnings(executed_notebook, tmp_path):
    pytest.importorskip("mkdocs", reason="the site needs MkDocs: pip install '.[docs]'")
    shutil.copytree(ROOT / "docs", tmp_path / "docs")
    shutil.copyfile(ROOT / "mkdocs.yml", tmp_path / "mkdocs.yml")
    for path in sorted((ROOT / "docs" / "tutorials").glob("*.ipynb")):   # the executed notebooks
        nbformat.write(executed_notebook(path), tmp_path / "docs" / "tutorials" / path.name)
    env = dict(os.environ, FRICTIONWRENCH_DOCS_EXECUTE="false", NO_MKDOCS_2_WARNING="1")
    out = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-f", str(tmp_path / "mkdocs.yml"),
                          "-d", str(tmp_path / "site")], capture_output=True, text=True, env=env, cwd=tmp_path)
    log = out.stdout + out.stderr
    assert out.returncode == 0, log
    assert "WARNING" not in log, log
    site = tmp_path / "site"
    paper = (site / "tutorials" / "paper" / "index.html").read_text()
    assert "data:image/png;base64" in paper and "Psi_max" in paper         # rendered with its outputs
    api = (site / "api" / "contact" / "index.html").read_text()
    assert "solve_contact" in api and "Parameters" in api                  # generated from the docstrings
    assert (site / "explore" / "index.html").is_file()
