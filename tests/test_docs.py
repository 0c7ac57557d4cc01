"""The documentation site: `mkdocs build` (MkDocs, Material, mkdocstrings, mkdocs-jupyter) from mkdocs.yml."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import REPO


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:  # type: ignore[no-untyped-def]
    pytest.importorskip("mkdocs", reason="the documentation tools come with the test extra: pip install -e '.[test]'")
    out = tmp_path_factory.mktemp("site")
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1", "ASSC_DOCS_EXECUTE": "false"}
    res = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "-q", "-d", str(out)], cwd=REPO, env=env, capture_output=True,
        text=True, timeout=600,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr[-2000:]
    return out


def test_the_site_has_the_readme_the_docs_the_notebooks_and_the_api(site: Path) -> None:
    """The site's pages against their sources: the home page holds README.md's title and its links to docs/...
    point at the site's own pages; the architecture, the assumptions and the findings are pages; each notebook is
    a page with its first markdown heading; the API reference holds the docstrings of the modules it names (a
    function's name and the first words of its docstring, read from the module itself)."""
    import json

    home = (site / "index.html").read_text(encoding="utf-8")
    title = next(line for line in (REPO / "README.md").read_text().splitlines() if line.startswith("# "))[2:]
    assert title.split()[0] in home and 'href="docs/findings.md"' not in home
    for page in ("architecture", "assumptions", "findings"):
        assert (site / page / "index.html").is_file(), page
    for nb in sorted((REPO / "notebooks").glob("*.ipynb")):
        html = (site / "notebooks" / nb.stem / "index.html").read_text(encoding="utf-8")
        cells = json.loads(nb.read_text())["cells"]
        heading = next(line for c in cells if c["cell_type"] == "markdown" for line in c["source"] if line.strip())
        assert heading.strip("# \n")[:30] in html, nb.name
    from html import unescape

    from assc_verify.control import closed_loop
    from assc_verify.plugins import resolve

    api = unescape((site / "api" / "closed_loop" / "index.html").read_text(encoding="utf-8"))
    assert "closed_loop" in api and " ".join(closed_loop.closed_loop.__doc__.split()[:6]) in api
    robot = unescape((site / "api" / "robot" / "index.html").read_text(encoding="utf-8"))
    assert "resolve" in robot and " ".join(resolve.__doc__.split()[:3]) in robot
