"""What the README promises about the repository itself: provenance a user can look up, examples that run, style.

Three checks that can fail: every ``assumed`` value's source names a section of
docs/assumptions.md that exists; no file cites documents outside the repository; the README's
Python examples pass ruff and run as written in a fresh interpreter.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from assc_verify.report.document import parameter_table

REPO = Path(__file__).resolve().parents[1]
ASSUMPTIONS = REPO / "docs" / "assumptions.md"


def _anchors() -> set[str]:
    """GitHub's heading anchors: lower case, punctuation dropped, spaces to hyphens."""
    heads = re.findall(r"^#{2,3} (.+)$", ASSUMPTIONS.read_text(encoding="utf-8"), re.M)
    return {re.sub(r"[^a-z0-9 -]", "", h.lower()).replace(" ", "-") for h in heads}


def test_every_assumed_value_points_to_a_section_of_the_assumptions_document() -> None:
    anchors = _anchors()
    rows = [r for r in parameter_table() if r["provenance"] == "assumed"]
    assert rows
    for r in rows:
        found = re.findall(r"docs/assumptions\.md#([a-z0-9-]+)", r["source"])
        assert found, f"{r['group']} {r['name']}: source {r['source']!r} names no section"
        assert found[0] in anchors, f"{r['group']} {r['name']}: no section #{found[0]}"


def _section(anchor: str) -> str:
    doc = ASSUMPTIONS.read_text(encoding="utf-8")
    heads = [(m.start(), re.sub(r"[^a-z0-9 -]", "", m.group(1).lower()).replace(" ", "-"))
             for m in re.finditer(r"^#{2,3} (.+)$", doc, re.M)]  # fmt: skip
    for i, (pos, a) in enumerate(heads):
        if a == anchor:
            return doc[pos : heads[i + 1][0] if i + 1 < len(heads) else len(doc)]
    raise AssertionError(f"no section #{anchor}")


def _spellings(v: float) -> set[str]:
    """How a number may be written in prose: 0.05, 20,000, 1e-4."""
    return {f"{v:g}", f"{v:,g}", f"{v:.0e}".replace("e-0", "e-").replace("e+0", "e")}


def _states(text: str, v: float | str) -> bool:
    if isinstance(v, str):  # a choice ("model", "none"): named in the section
        return v in text
    return any(re.search(r"(?<![\d.])" + re.escape(x) + r"(?![\d])", text) for x in _spellings(v))


def test_every_assumed_value_is_stated_in_its_section() -> None:
    """The document and the code say the same number: each assumed default appears in the section
    its source points to (a default changed in the code, or in the document alone, fails here)."""
    for r in (r for r in parameter_table() if r["provenance"] == "assumed"):
        anchor = re.findall(r"docs/assumptions\.md#([a-z0-9-]+)", r["source"])[0]
        value = r["value"] if isinstance(r["value"], str) else float(r["value"])
        assert _states(_section(anchor), value), f"{r['group']} {r['name']} = {r['value']} not in #{anchor}"


def test_every_plausible_range_is_stated_in_its_section() -> None:
    """Both ends of each assumed value's range (kept in the code beside the value) are stated in the
    section of the assumptions document that its source points to."""
    rows = [r for r in parameter_table() if r["provenance"] == "assumed" and r.get("plausible_low") is not None]
    assert len(rows) >= 30  # not an empty list
    for r in rows:
        anchor = re.findall(r"docs/assumptions\.md#([a-z0-9-]+)", r["source"])[0]
        text = _section(anchor)
        for end in (r["plausible_low"], r["plausible_high"]):
            assert _states(text, float(end)), f"{r['group']} {r['name']}: range end {end} not in #{anchor}"


def test_the_value_check_objects_to_a_number_the_section_does_not_state() -> None:
    assert _states("a layer of 0.05 rad/s", 0.05) and not _states("a layer of 0.05 rad/s", 1.05)
    assert _states("20,000 samples", 20000.0) and _states("below 1e-4 of", 1e-4) and not _states("0.055", 0.05)


def test_the_anchor_check_objects_to_a_missing_section() -> None:
    assert "scenario" in _anchors() and "no-such-section" not in _anchors()


def _tracked_text_files() -> list[Path]:
    skip = {".git", ".venv", ".hypothesis", ".pytest_cache", "report", "robustness", ".mutation", "__pycache__"}
    out = []
    for p in REPO.rglob("*"):
        if p.is_file() and not (set(p.relative_to(REPO).parts) & skip) and not p.name.startswith(".venv"):
            if p.suffix in {".py", ".md", ".ipynb", ".toml", ".urdf", ".txt", ""}:
                out.append(p)
    return out


def test_no_file_cites_documents_outside_the_repository() -> None:
    outside = re.compile("CONVENTIONS" + r"\.md|\.\./" + "shared")
    bad = [str(p.relative_to(REPO)) for p in _tracked_text_files() if outside.search(p.read_text(errors="replace"))]
    assert bad == []


def _readme_blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", (REPO / "README.md").read_text(encoding="utf-8"), re.S)


def test_readme_python_examples_pass_ruff(tmp_path: Path) -> None:
    files = []
    for i, block in enumerate(_readme_blocks()):
        f = tmp_path / f"readme_{i}.py"
        f.write_text(block, encoding="utf-8")
        files.append(str(f))
    assert files
    cfg = ["--config", str(REPO / "pyproject.toml")]
    for cmd in (["check", *cfg, *files], ["format", "--check", *cfg, *files]):
        res = subprocess.run([sys.executable, "-m", "ruff", *cmd], capture_output=True, text=True)
        assert res.returncode == 0, res.stdout + res.stderr


@pytest.mark.parametrize("index", range(len(_readme_blocks())))
def test_readme_python_examples_run(index: int, tmp_path: Path) -> None:
    env = {**os.environ, "MPLBACKEND": "Agg"}
    res = subprocess.run(
        [sys.executable, "-c", _readme_blocks()[index]], capture_output=True, text=True, env=env, cwd=tmp_path
    )
    assert res.returncode == 0, res.stderr[-2000:]


def test_equivalent_mutants_name_lines_that_exist() -> None:
    """Each mutant listed as equivalent has a reason and names a line that is in its module today,
    so that the list cannot go stale unnoticed when the code changes."""
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10: the test extra installs tomli
        import tomli as tomllib  # type: ignore[no-redef]
    with (REPO / "tests" / "mutation" / "equivalent.toml").open("rb") as fh:
        table = tomllib.load(fh)
    import importlib.util

    spec = importlib.util.spec_from_file_location("mutation_script", REPO / "scripts" / "mutation.py")
    assert spec is not None and spec.loader is not None
    mutation = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mutation)
    with (REPO / "pyproject.toml").open("rb") as fh:
        listed = tomllib.load(fh)["tool"]["assc-verify"]["mutation"]["modules"]
    modules = {mutation.short_name(m, listed): REPO / m for m in listed}
    assert len(modules) == len(listed)  # one key per module: no two share session files or a table
    for stem, entries in table.items():
        assert stem in modules, stem
        source = [ln.strip() for ln in modules[stem].read_text(encoding="utf-8").splitlines()]
        lines = set(source)
        for e in entries:
            assert e["reason"].strip() and e["after"].strip() != e["before"].strip()
            assert e["before"].strip() in lines, f"{stem}: {e['before']!r} is no longer in the module"
            count = source.count(e["before"].strip())
            if count > 1:  # the entry must say which of the lines it covers
                assert set(e.get("occurrences", ())) and set(e["occurrences"]) <= set(range(1, count + 1)), (
                    f"{stem}: {e['before']!r} stands on {count} lines; name them with occurrences = [...]"
                )


def test_an_equivalent_entry_covers_only_its_own_line_and_operator() -> None:
    """The mutation score's matching: an entry written for one of two identical lines does not cover the
    same mutation of the other line, nor another operator's mutant with the same text."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("mutation_script", REPO / "scripts" / "mutation.py")
    assert spec is not None and spec.loader is not None
    mutation = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mutation)
    source = ["x = 1", "if cols == 1:", "    pass", "if cols == 1:"]
    assert [mutation.occurrence(source, k) for k in (2, 4)] == [1, 2]
    entry = {"before": "if cols == 1:", "after": "if cols <= 1:", "occurrences": [1], "reason": "r"}
    assert mutation.matches(entry, "if cols == 1:", "if cols <= 1:", "core/Op", 1)
    assert not mutation.matches(entry, "if cols == 1:", "if cols <= 1:", "core/Op", 2)
    assert not mutation.matches(entry, "if cols == 1:", "if cols < 1:", "core/Op", 1)
    narrow = {**entry, "operator": "core/ReplaceComparisonOperator_Eq_LtE"}
    assert mutation.matches(narrow, "if cols == 1:", "if cols <= 1:", "core/ReplaceComparisonOperator_Eq_LtE", 1)
    assert not mutation.matches(narrow, "if cols == 1:", "if cols <= 1:", "core/NumberReplacer", 1)


# ----------------------------------------------------------------------------- the paper's robot as a plug-in
PLUGIN = REPO / "assc_verify" / "robots" / "scorbot"
PLUGIN_NAMES = frozenset({"SCORBOT_ANGLE_MAP", "PaperParameters", "load_scorbot", "paper_circle"})
"""What only the paper's robot's package may name: its angle map, its parameter table, its URDF loader, its circle."""


def _plugin_names_used(source: str) -> set[str]:
    """The plug-in's names a module's code uses (imported, referred to or read as an attribute; not prose)."""
    import ast

    used = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Name):
            used.add(node.id)
        elif isinstance(node, ast.Attribute):
            used.add(node.attr)
        elif isinstance(node, ast.alias):
            used.add(node.name.split(".")[-1])
    return used & PLUGIN_NAMES


def test_only_the_paper_robots_package_names_its_angle_map_table_loader_and_circle() -> None:
    """Outside assc_verify/robots/scorbot/ no module of the package uses those names in its code."""
    offenders = {}
    for path in sorted((REPO / "assc_verify").rglob("*.py")):
        if PLUGIN in path.parents:
            continue
        names = _plugin_names_used(path.read_text(encoding="utf-8"))
        if names:
            offenders[str(path.relative_to(REPO))] = sorted(names)
    assert offenders == {}


def test_the_plugin_check_objects_to_a_module_that_names_the_table() -> None:
    src = "from assc_verify.robots.scorbot.params import PaperParameters\nx = robots.scorbot.angles.SCORBOT_ANGLE_MAP\n"
    assert _plugin_names_used(src) == {"PaperParameters", "SCORBOT_ANGLE_MAP"}
    assert _plugin_names_used('"""PaperParameters in prose is not code."""\n') == set()


# ----------------------------------------------------------------------------- scripts name what exists
def _missing_imports(source: str) -> list[str]:
    """The ``from assc_verify... import name`` of a script whose module or name does not exist."""
    import ast
    import importlib

    missing = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "assc_verify":
            try:
                module = importlib.import_module(node.module)
            except ImportError:
                missing.append(node.module)
                continue
            for alias in node.names:
                if not hasattr(module, alias.name):
                    try:
                        importlib.import_module(f"{node.module}.{alias.name}")
                    except ImportError:
                        missing.append(f"{node.module}.{alias.name}")
    return missing


def test_benchmarks_and_scripts_import_only_what_the_library_has() -> None:
    """A benchmark is not run by the tests; each name it imports from the library must still exist."""
    files = sorted((REPO / "benchmarks").glob("*.py")) + sorted((REPO / "scripts").glob("*.py"))
    assert files
    missing = {str(p.relative_to(REPO)): m for p in files if (m := _missing_imports(p.read_text(encoding="utf-8")))}
    assert missing == {}


def test_the_import_check_objects_to_a_name_that_is_gone() -> None:
    assert _missing_imports("from assc_verify.robustness.sweep import _warm, evaluate\n") == [
        "assc_verify.robustness.sweep._warm"
    ]
    assert _missing_imports("from assc_verify.report.build import x\n") == ["assc_verify.report.build"]
