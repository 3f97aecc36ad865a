"""The repository carries its own sources: no private notes, no issue numbers, pointers that resolve.

Every literature value the code uses is stated with its citation in ``docs/sources.md``; code
and docs point there as ``docs/sources.md, <heading>``. Nothing may cite a notes file outside
the repository, which users cannot read, nor an issue number: history lives in git.
"""

import functools
import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SOURCES = ROOT / "docs" / "sources.md"

# Assembled from pieces, so that this file does not contain what it looks for.
PRIVATE_NOTES = re.compile("FIELD" + r"[ _]?NOTES", re.IGNORECASE)
ISSUE_NUMBER = re.compile(r"\b" + "issue" + r"s?\s*(?:no\.?\s*)?#?\s*\d+", re.IGNORECASE)
POINTER = re.compile(r"docs/sources\.md,[ \t]*")


@functools.cache
def _tracked_text_files() -> tuple[tuple[str, str], ...]:
    """``(path, text)`` of every text file git tracks (a copy without git skips these tests)."""
    try:
        listing = subprocess.run(
            ["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, text=True, check=True
        )
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout: no list of tracked files")
    files = []
    for name in filter(None, listing.stdout.split("\0")):
        path = ROOT / name
        if not path.is_file():  # deleted in the work tree, not yet committed
            continue
        data = path.read_bytes()
        if b"\0" in data[:8192]:  # binary (figures)
            continue
        files.append((name, data.decode("utf-8", errors="replace")))
    return tuple(files)


def _headings() -> list[str]:
    return [m.group(1).strip() for m in re.finditer(r"^#{2,4}\s+(.+)$", SOURCES.read_text(), re.MULTILINE)]


def test_the_files_are_found():
    names = {name for name, _ in _tracked_text_files()}
    assert {"bistable_robot/physics/elastomer.py", "README.md", "models/robot.xml"} <= names


def test_no_file_cites_the_private_notes():
    hits = [
        f"{name}:{n}"
        for name, text in _tracked_text_files()
        for n, line in enumerate(text.splitlines(), 1)
        if PRIVATE_NOTES.search(line)
    ]
    assert not hits, hits


def test_no_file_cites_an_issue_number():
    hits = [
        f"{name}:{n}: {line.strip()[:80]}"
        for name, text in _tracked_text_files()
        for n, line in enumerate(text.splitlines(), 1)
        if ISSUE_NUMBER.search(line)
    ]
    assert not hits, hits


@pytest.mark.parametrize(
    "line",
    [
        "the membrane's loss (is" + "sue 13)",
        "before is" + "sue 17, the sweep",
        "see Is" + "sue #12",
        "(is" + "sues 12 and 13)",
    ],
    ids=["in-parentheses", "before", "hash", "plural"],
)
def test_the_issue_pattern_finds_the_forms_it_must(line):
    assert ISSUE_NUMBER.search(line)


@pytest.mark.parametrize(
    "line",
    ["Fig. 11 speed", "upstream report google-deepmind/mujoco#1014", "the issue's rule"],
    ids=["figure", "upstream", "no-number"],
)
def test_the_issue_pattern_leaves_other_numbers_alone(line):
    assert not ISSUE_NUMBER.search(line)


def test_sources_has_the_entries_the_code_relies_on():
    headings = _headings()
    for needed in (
        "The paper",
        "Elastomer (VHB 4910)",
        "PETG",
        "Pads",
        "Drive",
        "Substrates",
        "MuJoCo on this machine",
    ):
        assert needed in headings, needed
    assert len(set(headings)) == len(headings), "headings must be unique to be pointed at"


def test_every_pointer_names_a_heading_of_sources():
    headings = _headings()
    pointers, bad = 0, []
    for name, text in _tracked_text_files():
        for n, line in enumerate(text.splitlines(), 1):
            for match in POINTER.finditer(line):
                rest = line[match.end() :]
                if rest.startswith("<heading>"):  # the form itself, as the docs describe it
                    continue
                pointers += 1
                named = [
                    h for h in headings if rest.startswith(h) and not rest[len(h) : len(h) + 1].isalnum()
                ]
                if not named:
                    bad.append(f"{name}:{n}: {line.strip()[:100]}")
    assert pointers > 40, pointers  # the code and docs do point here
    assert not bad, "a pointer must name a heading of docs/sources.md on its own line:\n" + "\n".join(bad)
