"""The docs cannot drift from the code or point outside the repository: the definition table in
docs/benchmark.md is `definition_table()`'s output, no Markdown file cites notes that users do
not have, and every link to a section of docs/benchmark.md names a section it has."""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BENCHMARK = ROOT / "docs" / "benchmark.md"
START, END = "<!-- definition:start -->", "<!-- definition:end -->"


def markdown_files() -> list[Path]:
    """The repository's own Markdown: the README, docs/, leaderboards/ and examples/."""
    files = [ROOT / "README.md"]
    for folder in ("docs", "leaderboards", "examples"):
        files += sorted(path for path in (ROOT / folder).rglob("*.md") if ".egg-info" not in str(path))
    return files


def test_the_definition_table_in_the_spec_is_the_codes():
    from hcp_bench.definition import definition_table

    text = BENCHMARK.read_text()
    assert text.count(START) == 1 and text.count(END) == 1, f"docs/benchmark.md needs one {START} and one {END}"
    written = text.split(START, 1)[1].split(END, 1)[0].strip()
    assert written == definition_table().strip(), (
        "docs/benchmark.md's definition table differs from the code's: paste the output of\n"
        '  python -c "from hcp_bench.definition import definition_table; print(definition_table())"\n'
        f"between {START} and {END}"
    )


@pytest.mark.parametrize("phrase", ["../shared", "reference section"])
def test_no_markdown_file_cites_what_users_do_not_have(phrase):
    """The design notes the project was built from live outside the repository: the docs cite
    docs/benchmark.md instead."""
    citing = [  # a phrase may break across lines
        str(path.relative_to(ROOT)) for path in markdown_files() if phrase in " ".join(path.read_text().lower().split())
    ]
    assert not citing, f"{phrase!r} in {citing}"


def github_anchor(heading: str) -> str:
    """The anchor GitHub gives a heading: lower case, punctuation but `-` and `_` dropped,
    spaces as `-`."""
    text = re.sub(r"[`*]", "", heading.strip().lower())
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def anchors(path: Path) -> set[str]:
    """The sections a link can name in `path`: its headings' anchors and its `<a name=...>`s."""
    text = path.read_text()
    found = set(re.findall(r'<a name="([^"]+)"', text))
    in_code = False
    for line in text.splitlines():
        if line.startswith("```"):
            in_code = not in_code
        elif line.startswith("#") and not in_code:
            found.add(github_anchor(line.lstrip("#")))
    return found


def test_links_to_sections_name_sections_that_exist():
    """A link such as `docs/benchmark.md#protocol` or `(#types)` names a heading of that file."""
    broken, checked = [], 0
    for path in markdown_files():
        for target, anchor in re.findall(r"\]\(([^)#\s]*)#([\w\-]+)\)", path.read_text()):
            linked = (path.parent / target).resolve() if target else path
            if linked.suffix != ".md" or not linked.is_file():
                continue
            checked += 1
            if anchor not in anchors(linked):
                broken.append(f"{path.relative_to(ROOT)}: {target}#{anchor}")
    assert checked >= 10, "too few section links found: the pattern no longer matches the docs"
    assert not broken, f"links to sections that do not exist: {broken}"
