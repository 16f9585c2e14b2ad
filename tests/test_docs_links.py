"""Every relative Markdown link in README.md, docs/**/*.md and agent/versions/*.figures.md points at a file that
exists and, with ``#anchor``, at a heading of that file (GitHub's slug: lower case, punctuation dropped, spaces to
hyphens, ``-1``, ``-2`` for repeats). Links inside code blocks and code spans are not links; ``http(s)://`` and
``mailto:`` ones are not checked."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

FENCE = re.compile(r"^ {0,3}(`{3,}|~{3,})")
CODE_SPAN = re.compile(r"(`+)(?:.+?)\1")
HTML_COMMENT = re.compile(r"<!--.*?-->", re.DOTALL)
LINK = re.compile(r"!?\[(?:[^\[\]]|\[[^\[\]]*\])*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
HEADING = re.compile(r"^ {0,3}(#{1,6})\s+(.*?)\s*#*\s*$")
SCHEME = re.compile(r"^[a-zA-Z][a-zA-Z0-9+.-]*:")


def documents() -> list[Path]:
    return [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md")),
            *sorted((ROOT / "agent" / "versions").glob("*.figures.md"))]


def prose_lines(text: str) -> list[str]:
    """The lines of ``text`` outside fenced code blocks and HTML comments (fenced lines come back empty, so that
    line numbers stay right)."""
    text = HTML_COMMENT.sub(lambda m: "\n" * m.group(0).count("\n"), text)
    lines, fence = [], None
    for line in text.split("\n"):
        opening = FENCE.match(line)
        if fence is None and opening:
            fence = opening.group(1)[0] * len(opening.group(1))
            lines.append("")
        elif fence is not None:
            if line.strip().startswith(fence) and set(line.strip()) <= {fence[0]}:
                fence = None
            lines.append("")
        else:
            lines.append(line)
    return lines


def slug(heading: str) -> str:
    """GitHub's anchor of a heading's text: the rendered text (code spans, links and emphasis reduced to their
    text), lower case, every character that is not a letter, digit, underscore, space or hyphen dropped, spaces
    to hyphens."""
    text = re.sub(r"`+([^`]*)`+", r"\1", heading)
    text = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", text)
    text = re.sub(r"<[^>]+>", "", text)
    text = text.replace("*", "")
    text = re.sub(r"[^\w\- ]", "", text.lower())
    return text.replace(" ", "-")


def anchors(path: Path) -> set[str]:
    seen: dict[str, int] = {}
    result = set()
    for line in prose_lines(path.read_text(encoding="utf-8")):
        match = HEADING.match(line)
        if not match:
            continue
        base = slug(match.group(2))
        count = seen.get(base, 0)
        seen[base] = count + 1
        result.add(base if count == 0 else f"{base}-{count}")
    return result


def broken_links(path: Path) -> list[str]:
    """``file:line: target (why)`` for each relative link of ``path`` that does not resolve."""
    problems = []
    for number, line in enumerate(prose_lines(path.read_text(encoding="utf-8")), start=1):
        for match in LINK.finditer(CODE_SPAN.sub("", line)):
            target = match.group(1)
            if SCHEME.match(target):
                continue
            file_part, _, anchor = target.partition("#")
            linked = (path.parent / file_part).resolve() if file_part else path
            where = f"{path.relative_to(ROOT) if path.is_relative_to(ROOT) else path}:{number}: {target}"
            if not linked.exists():
                problems.append(f"{where} (no such file)")
            elif anchor and linked.suffix == ".md" and anchor not in anchors(linked):
                problems.append(f"{where} (no heading with the anchor #{anchor} in {linked.name})")
    return problems


def test_every_relative_link_in_the_docs_resolves():
    problems = [problem for path in documents() for problem in broken_links(path)]
    assert not problems, "broken links:\n" + "\n".join(problems)


def test_the_check_finds_a_missing_file_and_a_missing_heading(tmp_path):
    twice = "## Why `zeta_ee` 20? (measured)\n\n"
    (tmp_path / "other.md").write_text("# Other page\n\n" + twice + twice)
    page = tmp_path / "page.md"
    page.write_text(
        "# Page\n"
        "[fine](other.md) [fine too](other.md#why-zeta_ee-20-measured) [repeat](other.md#why-zeta_ee-20-measured-1)\n"
        "[here](#page) [web](https://example.org/x.md) `[code](nowhere.md)`\n"
        "```\n[in a block](nowhere.md)\n```\n"
        "[gone](nowhere.md) [no heading](other.md#not-there) [no such anchor](#nope)\n"
    )
    problems = broken_links(page)
    assert [problem.split(": ", 1)[1] for problem in problems] == [
        "nowhere.md (no such file)",
        "other.md#not-there (no heading with the anchor #not-there in other.md)",
        "#nope (no heading with the anchor #nope in page.md)",
    ]
    assert all(problem.startswith(f"{page}:7: ") for problem in problems)


def test_slugs_follow_github():
    assert slug("Params (validated on load: unknown key, wrong type, value outside its rule → `ValueError`)") == (
        "params-validated-on-load-unknown-key-wrong-type-value-outside-its-rule--valueerror"
    )
    assert slug("Skills (`policies.home`, `defend`)") == "skills-policieshome-defend"
    assert slug("**Bold** and [a link](x.md)") == "bold-and-a-link"
