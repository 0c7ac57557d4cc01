"""MkDocs hooks of the documentation site (mkdocs.yml ``hooks``).

The home page is README.md. Its links are relative to the repository's top, where it lives, so on the site the
``docs/...`` pages it links to become the pages beside it. The notebooks (``docs/notebooks`` is a link to
``notebooks/``, kept without outputs) are pages rendered by mkdocs-jupyter; with ``ASSC_DOCS_EXECUTE=1`` they are
executed while the site is built, so that their plots show.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any) -> str:  # noqa: ARG001 - the hook's
    """The home page: README.md's text, its links to ``docs/...`` made relative to the site's pages."""
    if page.file.src_uri != "index.md":
        return markdown
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    return re.sub(r"\]\(docs/", "](", readme)
