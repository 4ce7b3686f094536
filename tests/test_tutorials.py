"""The tutorials (docs/tutorials/*.ipynb) run from top to bottom: a tutorial that breaks fails the
build. Their cells assert what they show (a URDF snake equals its Python twin, every Siconos
problem is solved, the ellipsoid's largest point is Psi_max, the page shows the library's numbers)."""

from pathlib import Path

import pytest

TUTORIALS = sorted((Path(__file__).resolve().parent.parent / "docs" / "tutorials").glob("*.ipynb"))


def test_every_tutorial_is_in_the_site_navigation():
    nav = (Path(__file__).resolve().parent.parent / "mkdocs.yml").read_text()
    assert TUTORIALS and all(f"tutorials/{p.name}" in nav for p in TUTORIALS)


@pytest.mark.notebook
@pytest.mark.slow
@pytest.mark.subprocess
@pytest.mark.parametrize("path", TUTORIALS, ids=[p.stem for p in TUTORIALS])
def test_the_tutorial_runs(executed_notebook, path):
    book = executed_notebook(path)
    code = [cell for cell in book.cells if cell.cell_type == "code"]
    assert code and all(cell.get("execution_count") for cell in code)       # every cell ran
    errors = [out for cell in code for out in cell.get("outputs", []) if out.get("output_type") == "error"]
    assert not errors
