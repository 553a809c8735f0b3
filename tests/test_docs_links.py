"""The README and the pages in docs/: every relative link leads somewhere.

A link ``[text](target)`` (or an image, or a reference definition ``[name]: target``)
whose target has no URL scheme must name an existing file, relative to the page; a
``#anchor`` (alone or after a Markdown file) must be the slug of a heading of that page,
by GitHub's rules. Links inside code (fenced blocks, inline code) are not links. The
README is the front page: at most 150 lines, linking every page of docs/.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from urllib.parse import unquote

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
DOCS = ROOT / "docs"
PAGES = [README, *sorted(DOCS.glob("*.md"))]
NOTEBOOKS = sorted(DOCS.glob("*.ipynb"))
README_MAX_LINES = 150

_FENCE = re.compile(r"^ {0,3}(```|~~~)")
_INLINE_CODE = re.compile(r"(`+)(?:(?!\1).)+?\1")
# [text](target "title") and ![alt](target).
_INLINE_LINK = re.compile(
    r"!?\[(?:[^\[\]]|\[[^\[\]]*\])*\]"  # [text], one level of nested brackets
    r"\(\s*<?([^)\s>]*)>?(?:\s+[\"'(][^)]*)?\)"  # (target "optional title")
)
_REFERENCE = re.compile(r"^ {0,3}\[[^\]]+\]:\s*<?(\S+?)>?(?:\s|$)")
_HEADING = re.compile(r"^ {0,3}(#{1,6})\s+(.*?)\s*#*\s*$")
_SCHEME = re.compile(r"^[A-Za-z][A-Za-z0-9+.-]*:")


def _unfenced_lines(text: str):
    """(line number, line) outside fenced code blocks."""
    fence = None
    for number, line in enumerate(text.splitlines(), start=1):
        match = _FENCE.match(line)
        if match:
            if fence is None:
                fence = match.group(1)
            elif match.group(1) == fence:
                fence = None
            continue
        if fence is None:
            yield number, line


def _prose_lines(text: str):
    """(line number, line) outside fenced code blocks, inline code removed."""
    for number, line in _unfenced_lines(text):
        yield number, _INLINE_CODE.sub(lambda m: "x" * len(m.group(0)), line)


def links(text: str) -> list[tuple[int, str]]:
    """(line number, target) of every link in Markdown ``text``."""
    found = []
    for number, line in _prose_lines(text):
        found += [(number, m.group(1)) for m in _INLINE_LINK.finditer(line)]
        reference = _REFERENCE.match(line)
        if reference:
            found.append((number, reference.group(1)))
    return found


def github_slug(heading: str) -> str:
    """The anchor GitHub gives a heading: markup dropped, lower case, every character
    but letters, digits, ``-``, ``_`` and spaces removed, each space a hyphen."""
    text = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", heading)  # a link keeps its text
    text = text.replace("`", "").replace("*", "")
    text = re.sub(r"<[^>]+>", "", text)
    text = "".join(c for c in text.lower() if c.isalnum() or c in "-_ ")
    return text.replace(" ", "-")


def anchors(text: str) -> set[str]:
    """Every heading anchor of a Markdown page (repeats get -1, -2, ... as on GitHub)."""
    seen: dict[str, int] = {}
    found = set()
    for _, line in _unfenced_lines(text):
        heading = _HEADING.match(line)
        if heading:
            slug = github_slug(heading.group(2))
            count = seen.get(slug, 0)
            seen[slug] = count + 1
            found.add(slug if count == 0 else f"{slug}-{count}")
    return found


def _markdown_of_notebook(path: Path) -> str:
    cells = json.loads(path.read_text(encoding="utf-8"))["cells"]
    return "\n\n".join(
        "".join(c["source"]) if isinstance(c["source"], list) else c["source"]
        for c in cells
        if c["cell_type"] == "markdown"
    )


def broken_links(page: Path, text: str, root: Path = ROOT) -> list[str]:
    """One line per link of ``text`` (the content of ``page``) that leads nowhere."""
    problems = []
    for number, target in links(text):
        if not target or _SCHEME.match(target) or target.startswith("//"):
            continue  # a web address: not checked here (no network in the tests)
        file_part, _, anchor = target.partition("#")
        where = f"{page.relative_to(root)}:{number}: {target}"
        destination = (page.parent / unquote(file_part)).resolve() if file_part else page
        if not destination.is_file():
            problems.append(f"{where}: no such file")
            continue
        if anchor and destination.suffix == ".md":
            own = text if destination == page else destination.read_text(encoding="utf-8")
            if unquote(anchor) not in anchors(own):
                problems.append(f"{where}: no heading with anchor '#{anchor}'")
    return problems


@pytest.mark.parametrize("page", PAGES + NOTEBOOKS, ids=lambda p: p.name)
def test_relative_links_resolve(page):
    text = _markdown_of_notebook(page) if page.suffix == ".ipynb" else page.read_text("utf-8")
    assert broken_links(page, text) == []


def test_readme_is_short_and_links_every_page():
    text = README.read_text(encoding="utf-8")
    assert len(text.splitlines()) <= README_MAX_LINES
    linked = {(README.parent / t.partition("#")[0]).resolve() for _, t in links(text) if t}
    pages = [*DOCS.glob("*.md"), *NOTEBOOKS]
    assert [p.name for p in pages if p.resolve() not in linked] == []


def test_the_checker_sees_what_github_sees(tmp_path):
    page = tmp_path / "page.md"
    (tmp_path / "other.md").write_text("# Other\n")
    text = "\n".join(
        [
            "# `seatfit models --json`",
            "## Ranking, and reports (HTML)",
            "## Notes",
            "## Notes",
            "[ok](other.md) [ok](#seatfit-models---json) [ok](#ranking-and-reports-html)",
            "[ok](#notes-1) [ok](other.md#other) ![img](other.md) [web](https://example.org/x)",
            "`[not a link](nowhere.md)`",
            "```",
            "[not a link](nowhere.md)",
            "```",
            "[bad](missing.md) [bad](#notes-2) [bad](other.md#nothing)",
            "[ref]: missing.md",
        ]
    )
    page.write_text(text)
    problems = broken_links(page, text, root=tmp_path)
    assert problems == [
        "page.md:11: missing.md: no such file",
        "page.md:11: #notes-2: no heading with anchor '#notes-2'",
        "page.md:11: other.md#nothing: no heading with anchor '#nothing'",
        "page.md:12: missing.md: no such file",
    ]
