"""The documentation holds: README.md and docs/*.md.

* Every relative Markdown link and image resolves to a file of the repository, and an
  ``#anchor`` to a heading of that file (GitHub's slug rules).
* Every console script quoted in the docs, and every ``--flag`` quoted with it (in inline
  code, or in a code block, on a line that names the script), is accepted: the script's
  ``--help`` lists the flag. The scripts are run through their entry points, read from the
  installed distribution's metadata or from pyproject.toml's ``[project.scripts]``.
"""

from __future__ import annotations

import functools
import importlib.metadata
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCS = [ROOT / "README.md"] + sorted((ROOT / "docs").glob("*.md"))
DISTRIBUTION = "pursuit-ocp"
SCRIPTS = (
    "pursuit-solve",
    "pursuit-robot-sim",
    "pursuit-sweep",
    "pursuit-compare",
    "pursuit-camera",
)


def _rel(path: Path) -> str:
    return path.relative_to(ROOT).as_posix()


# --------------------------------------------------------------------------- Markdown parsing

_FENCE = re.compile(r"^ {0,3}(`{3,}|~{3,})")


def split_blocks(text: str) -> tuple[list[tuple[int, str]], list[tuple[int, str]]]:
    """Split Markdown into (code lines, prose lines), each as (line number, text).

    Code lines are those of fenced blocks (without the fences) and of indented blocks
    (4 spaces after a blank line, not inside a list item's continuation).
    """
    code, prose = [], []
    fence = None
    prev_blank, in_indented, in_list = True, False, False
    for no, line in enumerate(text.splitlines(), 1):
        if fence is not None:
            if line.strip().startswith(fence):
                fence = None
            else:
                code.append((no, line))
            continue
        m = _FENCE.match(line)
        if m:
            fence = m.group(1)[0] * 3
            in_indented = False
            continue
        blank = not line.strip()
        if re.match(r"^\s*([-*+]|\d+[.)])\s", line):
            in_list = True
        elif blank:
            pass
        elif not line.startswith(" "):
            in_list = False
        if line.startswith("    ") and not blank and (in_indented or (prev_blank and not in_list)):
            in_indented = True
            code.append((no, line))
        else:
            if not blank:
                in_indented = False
            prose.append((no, line))
        prev_blank = blank
    return code, prose


def code_spans(prose: list[tuple[int, str]]) -> list[tuple[int, int, str]]:
    """Inline code spans of prose lines as (first line, last line, content).

    A span may run over line breaks within a paragraph, as in Markdown.
    """
    spans = []
    paragraphs, current = [], []
    for no, line in prose + [(None, "")]:
        if line.strip():
            current.append((no, line))
        elif current:
            paragraphs.append(current)
            current = []
    for para in paragraphs:
        text = "\n".join(line for _, line in para)
        starts = []
        offset = 0
        for no, line in para:
            starts.append((offset, no))
            offset += len(line) + 1

        def line_at(pos: int) -> int:
            return [no for off, no in starts if off <= pos][-1]

        pos = 0
        while True:
            m = re.compile(r"(?<!`)(`+)(?!`)").search(text, pos)
            if not m:
                break
            ticks = m.group(1)
            end = re.compile(r"(?<!`)" + ticks + r"(?!`)").search(text, m.end())
            if not end:
                break
            spans.append((line_at(m.start()), line_at(end.start()), text[m.end() : end.start()]))
            pos = end.end()
    return spans


def strip_code_spans(line: str) -> str:
    return re.sub(r"(`+)(?!`).*?(?<!`)\1(?!`)", "", line)


_LINK = re.compile(r"!?\[((?:[^\[\]]|\[[^\]]*\])*)\]\(\s*<?([^)\s>]*)>?(?:\s+\"[^\"]*\")?\s*\)")
_REFDEF = re.compile(r"^ {0,3}\[[^\]]+\]:\s*<?(\S+?)>?(?:\s+.*)?$")


def links(text: str) -> list[tuple[int, str]]:
    """Link and image targets outside code, as (line number, target)."""
    _, prose = split_blocks(text)
    found = []
    for no, line in prose:
        plain = strip_code_spans(line)
        found += [(no, m.group(2)) for m in _LINK.finditer(plain)]
        m = _REFDEF.match(plain)
        if m:
            found.append((no, m.group(1)))
    return found


def slug(heading: str) -> str:
    """GitHub's anchor for a heading's text."""
    text = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", heading)  # links: their text
    text = re.sub(r"<[^>]+>", "", text).strip().lower()
    text = "".join(c for c in text if c.isalnum() or c in "-_ ")
    return text.replace(" ", "-")


def anchors(text: str) -> set[str]:
    """Every anchor the headings of a Markdown file define (duplicates get -1, -2, ...)."""
    _, prose = split_blocks(text)
    seen: dict[str, int] = {}
    out = set()
    for _, line in prose:
        m = re.match(r"^ {0,3}#{1,6}\s+(.*?)\s*#*\s*$", line)
        if not m:
            continue
        base = slug(m.group(1))
        n = seen.get(base, 0)
        seen[base] = n + 1
        out.add(base if n == 0 else f"{base}-{n}")
    return out


def broken_links(path: Path) -> list[str]:
    """One line per link of ``path`` that does not resolve."""
    problems = []
    for no, target in links(path.read_text(encoding="utf-8")):
        where = f"{_rel(path)}:{no}: {target}"
        if not target or re.match(r"^[a-zA-Z][a-zA-Z0-9+.-]*:", target) or target.startswith("//"):
            continue  # absolute URL: not checked
        file_part, _, anchor = target.partition("#")
        dest = (path.parent / file_part).resolve() if file_part else path
        try:
            dest.relative_to(ROOT)
        except ValueError:
            problems.append(f"{where}: outside the repository")
            continue
        if not dest.exists():
            problems.append(f"{where}: no such file")
            continue
        if anchor:
            if dest.is_dir() or dest.suffix.lower() != ".md":
                problems.append(f"{where}: an anchor into a file that is not Markdown")
            elif anchor not in anchors(dest.read_text(encoding="utf-8")):
                problems.append(f"{where}: no heading with anchor #{anchor} in {_rel(dest)}")
    return problems


# --------------------------------------------------------------------------- console scripts


def _pyproject_scripts() -> dict[str, str]:
    text = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    try:
        import tomllib  # Python 3.11+
    except ModuleNotFoundError:
        try:
            import tomli as tomllib  # noqa: F401  (3.10, if installed)
        except ModuleNotFoundError:
            tomllib = None
    if tomllib is not None:
        return dict(tomllib.loads(text).get("project", {}).get("scripts", {}))
    scripts, inside = {}, False  # the one table, by hand
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if line.startswith("["):
            inside = line == "[project.scripts]"
        elif inside and "=" in line:
            name, value = (part.strip().strip("\"'") for part in line.split("=", 1))
            scripts[name] = value
    return scripts


@functools.lru_cache(maxsize=None)
def entry_points() -> dict[str, str]:
    """Console script -> ``module:attr``: pyproject.toml's, else the installed distribution's.

    The installed metadata is read first; where pyproject.toml (the tree under test) names a
    script too, its entry point wins, so a stale install does not test old code paths.
    """
    found = {}
    for ep in importlib.metadata.entry_points(group="console_scripts"):
        dist = getattr(ep, "dist", None)
        if dist is not None and dist.metadata["Name"].lower().replace("_", "-") == DISTRIBUTION:
            found[ep.name] = ep.value
    found.update(_pyproject_scripts())
    return found


@functools.lru_cache(maxsize=None)
def help_text(script: str) -> str:
    """``SCRIPT --help``, run through its entry point with this interpreter."""
    module, _, attr = entry_points()[script].partition(":")
    code = (
        "import importlib, sys; f = importlib.import_module(sys.argv[1])\n"
        "for a in sys.argv[2].split('.'): f = getattr(f, a)\n"
        "sys.argv = [sys.argv[3], '--help']; f()"
    )
    run = subprocess.run(
        [sys.executable, "-c", code, module, attr or "main", script],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 0, f"{script} --help exited {run.returncode}: {run.stderr[-2000:]}"
    return run.stdout


def _mentions(text: str, names) -> list[tuple[int, str]]:
    """(position, script) of every script named in ``text``."""
    out = []
    for name in names:
        out += [
            (m.start(), name)
            for m in re.finditer(r"(?<![\w-])" + re.escape(name) + r"(?![\w-])", text)
        ]
    return sorted(out)


def _owner(mentions, pos: int):
    """The script a flag at ``pos`` belongs to: the nearest named before it, else after."""
    before = [name for p, name in mentions if p <= pos]
    return before[-1] if before else mentions[0][1]


_FLAG = re.compile(r"(?<![\w-])--[a-zA-Z0-9][a-zA-Z0-9-]*")


def quoted_flags(text: str, names=SCRIPTS) -> list[tuple[int, str, str]]:
    """(line number, script, flag) for every flag quoted with a script in Markdown ``text``."""
    code, prose = split_blocks(text)
    found = []
    for no, line in code:  # code blocks: the whole line
        mentions = _mentions(line, names)
        if mentions:
            found += [(no, _owner(mentions, m.start()), m.group()) for m in _FLAG.finditer(line)]
    lines = dict(prose)
    for first, last, span in code_spans(prose):  # prose: inline code on such lines
        context = "\n".join(lines[n] for n in range(first, last + 1) if n in lines)
        mentions = _mentions(context, names)
        if not mentions:
            continue
        offset = context.find(span)
        for m in _FLAG.finditer(span):
            found.append((first, _owner(mentions, offset + m.start()), m.group()))
    return found


def listed(flag: str, help_output: str) -> bool:
    return re.search(r"(?<![\w-])" + re.escape(flag) + r"(?![\w-])", help_output) is not None


def _all_quoted():
    out = {}
    for path in DOCS:
        for no, script, flag in quoted_flags(path.read_text(encoding="utf-8")):
            out.setdefault(script, []).append((f"{_rel(path)}:{no}", flag))
    return out


# --------------------------------------------------------------------------- the tests


def test_docs_exist():
    names = {p.name for p in DOCS}
    assert "README.md" in names and "index.md" in names, names


@pytest.mark.parametrize("path", DOCS, ids=_rel)
def test_relative_links_resolve(path):
    assert broken_links(path) == []


def test_every_page_is_in_the_index():
    index = ROOT / "docs" / "index.md"
    linked = {
        (index.parent / t.partition("#")[0]).resolve()
        for _, t in links(index.read_text(encoding="utf-8"))
        if t.partition("#")[0]
    }
    pages = {p.resolve() for p in DOCS if p.parent == index.parent and p != index}
    assert sorted(_rel(p) for p in pages - linked) == []


def test_link_checker_catches_broken_links(tmp_path, monkeypatch):
    monkeypatch.setattr(sys.modules[__name__], "ROOT", tmp_path)
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "a.md").write_text("# A page\n\n## Sec. 5.1: the `x` trends\n")
    page = tmp_path / "README.md"
    page.write_text(
        "[ok](docs/a.md) [ok](docs/a.md#sec-51-the-x-trends) [ok](#top)\n"
        "# Top\n![img](docs/missing.png) [bad](docs/a.md#nope) [web](https://x.org)\n"
        "`[in code](nowhere.md)`\n\n    [indented code](nowhere.md)\n"
    )
    problems = broken_links(page)
    assert len(problems) == 2, problems
    assert "docs/missing.png: no such file" in problems[0]
    assert "#nope" in problems[1]


def test_slugs_follow_github():
    assert slug("Indirect method (PMP cross-check)") == "indirect-method-pmp-cross-check"
    assert (
        slug("Typed fields instead of `PlanResult.extras`")
        == "typed-fields-instead-of-planresultextras"
    )
    assert slug("Migrating from 0.1") == "migrating-from-01"
    assert anchors("# A\n## A\n```\n# not a heading\n```\n") == {"a", "a-1"}


def test_flag_collector():
    text = (
        "Run `pursuit-solve S.yaml --json OUT.json`; `--plot` too.\n"
        "A line without a script: `--ignored`.\n\n"
        "- `pursuit-robot-sim [--listen HOST:PORT] [--scenario S.yaml |\n"
        "  --start X Y H]` and `pursuit-solve --robot udp://H:P`\n\n"
        "A paragraph.\n\n"
        "    pursuit-sweep s.yaml --store r.sqlite &\n"
        "```\n"
        "dask worker --nworkers 8\n"
        "```\n"
    )
    assert sorted(quoted_flags(text)) == sorted(
        [
            (1, "pursuit-solve", "--json"),
            (1, "pursuit-solve", "--plot"),
            (4, "pursuit-robot-sim", "--listen"),
            (4, "pursuit-robot-sim", "--scenario"),
            (4, "pursuit-robot-sim", "--start"),
            (5, "pursuit-solve", "--robot"),
            (9, "pursuit-sweep", "--store"),
        ]
    )


def test_entry_points_cover_the_scripts():
    assert set(SCRIPTS) <= set(entry_points()), entry_points()


def test_docs_quote_every_script_with_flags():
    quoted = _all_quoted()
    assert sorted(quoted) == sorted(SCRIPTS), sorted(quoted)


@pytest.mark.parametrize("script", SCRIPTS)
def test_quoted_flags_are_accepted(script):
    output = help_text(script)
    assert listed("--help", output)
    assert not listed("--no-such-flag", output), "the check could never fail"
    missing = [
        f"{where}: {flag}"
        for where, flag in _all_quoted().get(script, [])
        if not listed(flag, output)
    ]
    assert missing == [], f"not in `{script} --help`:\n" + "\n".join(missing)


def test_every_log_kind_is_documented():
    """docs/closed-loop.md lists every kind of mission log entry, and no other."""
    from pursuit_ocp.mission.events import LOG_KINDS

    text = (ROOT / "docs" / "closed-loop.md").read_text()
    section = text.split("## The mission log", 1)[1].split("\n## ", 1)[0]
    listed = re.findall(r"^\| `([a-z-]+)` \|", section, flags=re.M)
    assert listed == list(LOG_KINDS)
