"""The code blocks of the README and of the documentation pages run as a user pastes them, in order
(issue 29: a block used names no block defines, another a problem file that did not exist).

``python`` blocks of one page run in one namespace; ``bash`` blocks line by line in a shell, in a
folder of their own that holds the repository's ``problems/`` and ``tests/data`` as a clone does.
``pip install ...`` is what brought the reader here: it is left out of the line it starts (the
command after ``&&`` runs), and ``python -m pytest`` is this suite itself. Blocks of other
languages (a file's text, a layout) are not commands.
"""

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BLOCK = re.compile(r"^```(\w*)\n(.*?)^```", re.S | re.M)

#: pages whose blocks start a server or name the reader's own files (tested elsewhere: explore)
NOT_RUN = {"explore.md", "index.md"}


def blocks(path):
    return [(lang, code) for lang, code in BLOCK.findall(path.read_text()) if lang in ("python", "bash")]


def shell_lines(code):
    """The commands of a bash block: continued lines joined, comments and ``pip install`` dropped."""
    out = []
    for line in code.replace("\\\n", " ").splitlines():
        line = line.split("  #")[0].strip()
        if not line or line.startswith("#"):
            continue
        if line.startswith("pip install"):
            line = line.split("&&", 1)[1].strip() if "&&" in line else ""
        if line and not line.startswith("python -m pytest"):
            out.append(line)
    return out


@pytest.fixture
def clone(tmp_path):
    """A folder as the reader's clone looks from its root: ``problems`` and ``tests/data``."""
    (tmp_path / "tests").mkdir()
    (tmp_path / "tests" / "data").symlink_to(ROOT / "tests" / "data")
    (tmp_path / "problems").symlink_to(ROOT / "problems")
    return tmp_path


def run_page(path, folder):
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""),
           "MPLBACKEND": "Agg"}
    env.pop("FRICTIONWRENCH_TRACEBACK", None)
    namespace, ran = {"__name__": "__main__"}, 0
    cwd = os.getcwd()
    os.chdir(folder)
    try:
        for lang, code in blocks(path):
            if lang == "python":
                exec(compile(code, f"{path.name} (a python block)", "exec"), namespace)
                ran += 1
                continue
            for line in shell_lines(code):
                if line.startswith("frictionwrench "):          # the installed command, this checkout
                    line = f"{sys.executable} -m frictionwrench.cli " + line[len("frictionwrench "):]
                proc = subprocess.run(line, shell=True, env=env, capture_output=True, text=True)
                assert proc.returncode == 0, f"{path.name}: `{line}` exited {proc.returncode}:\n{proc.stderr}"
                assert "Traceback" not in proc.stderr, proc.stderr
                ran += 1
    finally:
        os.chdir(cwd)
    return ran


@pytest.mark.slow
@pytest.mark.subprocess
def test_the_readme_runs_as_written(clone):
    assert run_page(ROOT / "README.md", clone) >= 10


PAGES = sorted(p.name for p in (ROOT / "docs").glob("*.md") if p.name not in NOT_RUN and blocks(p))


@pytest.mark.slow
@pytest.mark.subprocess
@pytest.mark.parametrize("page", PAGES)
def test_every_documentation_page_runs_as_written(clone, page):
    assert run_page(ROOT / "docs" / page, clone) >= 1


def test_the_pages_with_blocks_are_run():
    """A page with commands is run above unless it is named in NOT_RUN with its reason."""
    assert {"cli.md", "contacts.md", "friction_contact.md", "studies.md", "simulation.md"} <= set(PAGES)
    assert shell_lines("pip install '.[plot]' && frictionwrench reproduce\npip install '.[test]' && python -m pytest -q"
                       "\nfrictionwrench a \\\n  --b c  # x\n") == ["frictionwrench reproduce", "frictionwrench a    --b c"]
