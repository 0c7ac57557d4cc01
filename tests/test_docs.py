"""The documentation site: `mkdocs build` (MkDocs, Material, mkdocstrings, mkdocs-jupyter) from mkdocs.yml."""

from __future__ import annotations

import importlib
import inspect
import os
import re
import subprocess
import sys
import types
from pathlib import Path

import pytest

from conftest import REPO


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:  # type: ignore[no-untyped-def]
    pytest.importorskip("mkdocs", reason="the documentation tools come with the test extra: pip install -e '.[test]'")
    out = tmp_path_factory.mktemp("site")
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1", "ASSC_DOCS_EXECUTE": "false"}
    res = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-q", "-d", str(out)], cwd=REPO, env=env,
        capture_output=True,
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


def undocumented(module: types.ModuleType) -> list[str]:
    """The public names of ``module`` (its ``__all__``, else its names without a leading underscore) that are
    functions or classes of the library without a docstring, and the public methods and properties of those
    classes without one: what the API reference would show bare."""
    names = getattr(module, "__all__", None) or [n for n in vars(module) if not n.startswith("_")]
    out = []
    for name in names:
        obj = getattr(module, name)
        if not (inspect.isfunction(obj) or inspect.isclass(obj)) or not obj.__module__.startswith("assc_verify"):
            continue
        if not (obj.__doc__ or "").strip():
            out.append(f"{module.__name__}.{name}")
        for key, member in vars(obj).items() if inspect.isclass(obj) else ():
            f = member.fget if isinstance(member, property) else getattr(member, "__func__", member)
            if not key.startswith("_") and inspect.isfunction(f) and not (f.__doc__ or "").strip():
                out.append(f"{module.__name__}.{name}.{key}")
    return out


def api_modules() -> list[str]:
    """The modules the API reference's pages render (their ``::: module`` lines)."""
    pages = sorted((REPO / "docs" / "api").glob("*.md"))
    return [m for p in pages for m in re.findall(r"^::: (\S+)", p.read_text(encoding="utf-8"), re.M)]


def test_every_public_name_the_api_reference_shows_has_a_docstring() -> None:
    """Each module the API pages render: none of its public functions, classes, methods or properties is
    without a docstring (mkdocs --strict fails a broken reference; this fails a bare public name)."""
    modules = api_modules()
    assert len(modules) >= 10 and "assc_verify.testing" in modules
    missing = [n for m in modules for n in undocumented(importlib.import_module(m))]
    assert missing == []


def test_the_docstring_check_objects_to_a_bare_public_name() -> None:
    """The check above fed a module with an undocumented function and an undocumented method: it names both,
    and not the documented ones or the private one."""
    mod = types.ModuleType("assc_verify.fake_api")

    def documented() -> None:
        """Documented."""

    def bare() -> None:
        pass

    class Thing:
        """A class."""

        def method(self) -> None:
            pass

        def _private(self) -> None:
            pass

    for f in (documented, bare, Thing):
        f.__module__ = mod.__name__
        setattr(mod, f.__name__, f)
    assert undocumented(mod) == ["assc_verify.fake_api.bare", "assc_verify.fake_api.Thing.method"]
