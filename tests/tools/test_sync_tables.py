"""The docs: tools/docs/sync_tables keeps every generated table equal to its committed source, finds
and fixes a stale one, and refuses bad markers; README.md stays a front page; every relative link
in README.md and docs/*.md points to a file that exists.

Run: python3 -m pytest -q -p no:cacheprovider tests/tools/test_sync_tables.py
"""
import glob
import os
import re
import subprocess
import sys

import pytest

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
SCRIPT = os.path.join(ROOT, "tools", "docs", "sync_tables")
README_MAX_LINES = 250

SUMMARY = """# A summary

| config | satisfaction |
|---|---|
| S1 | 60.0 % |
| S2 | 70.0 % |

Some prose with a figure: 12 runs, 3.4 s wall clock.

| gap | points |
|---|---|
| S2-S1 | +10.0 |
"""


def sync(*args, root=None):
    command = [sys.executable, SCRIPT]
    if root is not None:
        command += ["--root", str(root)]
    return subprocess.run(command + [str(a) for a in args], capture_output=True, text=True, timeout=60)


def make_tree(tmp_path, page_text, page="README.md"):
    """A small repository: results/x/summary.md and one page."""
    (tmp_path / "results" / "x").mkdir(parents=True)
    (tmp_path / "results" / "x" / "summary.md").write_text(SUMMARY)
    path = tmp_path / page
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(page_text)
    return path


def region(source, *lines):
    return "\n".join([f"<!-- table: {source} -->", *lines, "<!-- end table -->"])


# (a) the real repository


def test_the_docs_tables_equal_the_committed_results():
    proc = sync("--check")
    assert proc.returncode == 0, "a table in the docs differs from its committed source; run tools/docs/sync_tables\n" + proc.stderr


def test_the_docs_have_generated_tables():
    pages = [os.path.join(ROOT, "README.md")] + glob.glob(os.path.join(ROOT, "docs", "*.md"))
    markers = sum(open(p, encoding="utf-8").read().count("<!-- table: results/") for p in pages)
    assert markers >= 10
    with open(os.path.join(ROOT, "README.md"), encoding="utf-8") as f:
        assert "<!-- table: results/ablation/summary.md#1 -->" in f.read()


def test_readme_is_a_front_page():
    with open(os.path.join(ROOT, "README.md"), encoding="utf-8") as f:
        lines = f.read().splitlines()
    assert len(lines) <= README_MAX_LINES, f"README.md has {len(lines)} lines; move detail into docs/"


def test_readme_keeps_the_two_commands_that_ci_runs():
    with open(os.path.join(ROOT, "README.md"), encoding="utf-8") as f:
        text = f.read()
    assert "tools/setup --run" in text and "tools/setup --test" in text
    with open(os.path.join(ROOT, ".ci", "run"), encoding="utf-8") as f:
        assert "tools/setup --test" in f.read()


# (b) a stale region is found, then fixed


def test_a_stale_region_fails_the_check_and_is_fixed(tmp_path):
    stale = region("results/x/summary.md#1", "| config | satisfaction |", "|---|---|", "| S1 | 55.0 % |")
    fresh = region("results/x/summary.md#2", "| gap | points |", "|---|---|", "| S2-S1 | +10.0 |")
    page = make_tree(tmp_path, f"# Page\n\nIntro.\n\n{stale}\n\nMiddle.\n\n{fresh}\n\nEnd.\n")

    proc = sync("--check", root=tmp_path)
    assert proc.returncode == 1, proc.stderr
    assert "README.md:5:" in proc.stderr and "results/x/summary.md#1" in proc.stderr
    assert "summary.md#2" not in proc.stderr
    assert "55.0 %" in page.read_text(), "--check must not write"

    proc = sync(root=tmp_path)
    assert proc.returncode == 0, proc.stderr
    text = page.read_text()
    assert "| S1 | 60.0 % |\n| S2 | 70.0 % |\n<!-- end table -->" in text
    assert "55.0 %" not in text
    assert text.startswith("# Page\n\nIntro.\n\n") and text.endswith("\n\nEnd.\n")

    assert sync("--check", root=tmp_path).returncode == 0
    assert sync(root=tmp_path).returncode == 0
    assert page.read_text() == text, "a second run changes nothing"


def test_docs_pages_paragraphs_and_all_tables(tmp_path):
    make_tree(tmp_path, "# Front\n")
    doc = tmp_path / "docs" / "a.md"
    doc.parent.mkdir()
    doc.write_text(region("results/x/summary.md#all") + "\n\n" + region("results/x/summary.md#p1") + "\n")
    assert sync("--check", root=tmp_path).returncode == 1
    assert sync(root=tmp_path).returncode == 0
    text = doc.read_text()
    assert "| S2 | 70.0 % |\n\n| gap | points |" in text
    assert "<!-- table: results/x/summary.md#p1 -->\nSome prose with a figure: 12 runs, 3.4 s wall clock.\n<!-- end table -->" in text
    assert sync("--check", root=tmp_path).returncode == 0


def test_markers_inside_code_fences_are_examples(tmp_path):
    page = make_tree(tmp_path, "```\n" + region("results/nothing.md#1") + "\n```\n")
    assert sync("--check", root=tmp_path).returncode == 0
    assert sync(root=tmp_path).returncode == 0
    assert "results/nothing.md" in page.read_text()


# (c) bad markers: exit 2 with a message naming the page and its line


@pytest.mark.parametrize(
    "source, message",
    [
        ("results/missing/summary.md#1", "no such file"),
        ("../outside/summary.md#1", ".."),
        ("results/../results/x/summary.md#1", ".."),
        ("/etc/passwd#1", "absolute"),
        ("results/x/summary.md#3", "no table 3"),
        ("results/x/summary.md#p9", "no paragraph 9"),
        ("results/x/summary.md#0", "selector"),
        ("results/x/summary.md", "PATH#N"),
        ("results/x#1", "not a file"),
    ],
)
def test_a_bad_marker_exits_2_naming_the_page_and_line(tmp_path, source, message):
    page = make_tree(tmp_path, "# Page\n\n" + region(source, "| old |") + "\n")
    before = page.read_text()
    for args in (["--check"], []):
        proc = sync(*args, root=tmp_path)
        assert proc.returncode == 2, (source, proc.stdout, proc.stderr)
        assert "README.md:3:" in proc.stderr, proc.stderr
        assert message in proc.stderr, proc.stderr
    assert page.read_text() == before, "nothing is written on a bad marker"


def test_an_unclosed_or_stray_marker_exits_2(tmp_path):
    page = make_tree(tmp_path, "Text.\n<!-- table: results/x/summary.md#1 -->\n| a |\n")
    proc = sync("--check", root=tmp_path)
    assert proc.returncode == 2 and "README.md:2:" in proc.stderr and "not closed" in proc.stderr, proc.stderr

    page.write_text("<!-- table: results/x/summary.md#1 -->\n<!-- table: results/x/summary.md#2 -->\n<!-- end table -->\n")
    proc = sync(root=tmp_path)
    assert proc.returncode == 2 and "README.md:1:" in proc.stderr and "not closed" in proc.stderr, proc.stderr

    page.write_text("Text.\n\n<!-- end table -->\n")
    proc = sync("--check", root=tmp_path)
    assert proc.returncode == 2 and "README.md:3:" in proc.stderr and "without a table marker" in proc.stderr, proc.stderr


def test_a_bad_page_in_one_file_writes_no_other_file(tmp_path):
    good = make_tree(tmp_path, region("results/x/summary.md#1", "| stale |") + "\n")
    bad = tmp_path / "docs" / "b.md"
    bad.parent.mkdir()
    bad.write_text(region("results/none.md#1") + "\n")
    proc = sync(root=tmp_path)
    assert proc.returncode == 2 and "docs/b.md:1:" in proc.stderr, proc.stderr
    assert "| stale |" in good.read_text()


# links


LINK = re.compile(r"!?\[(?:[^\]\\]|\\.)*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
REFERENCE = re.compile(r"^\s{0,3}\[[^\]]+\]:\s*<?(\S+?)>?(?:\s+.*)?$")


def links_of(text):
    """The link targets of a markdown page, outside code fences and code spans."""
    targets, in_fence = [], False
    for number, line in enumerate(text.splitlines(), 1):
        if re.match(r"^\s*(```|~~~)", line):
            in_fence = not in_fence
            continue
        if in_fence:
            continue
        line = re.sub(r"`[^`]*`", "", line)
        targets += [(number, m.group(1)) for m in LINK.finditer(line)]
        m = REFERENCE.match(line)
        if m:
            targets.append((number, m.group(1)))
    return targets


def slug(heading):
    """GitHub's anchor for a heading."""
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", heading.strip().lower())
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def anchors_of(path):
    anchors, seen, in_fence = set(), {}, False
    with open(path, encoding="utf-8") as f:
        for line in f:
            if re.match(r"^\s*(```|~~~)", line):
                in_fence = not in_fence
                continue
            m = None if in_fence else re.match(r"^#{1,6}\s+(.*?)\s*#*\s*$", line)
            if m:
                base = slug(m.group(1))
                n = seen.get(base, 0)
                seen[base] = n + 1
                anchors.add(base if n == 0 else f"{base}-{n}")
    return anchors


PAGES = ["README.md"] + sorted(os.path.relpath(p, ROOT) for p in glob.glob(os.path.join(ROOT, "docs", "*.md")))


@pytest.mark.parametrize("page", PAGES)
def test_every_relative_link_points_to_an_existing_file(page):
    with open(os.path.join(ROOT, page), encoding="utf-8") as f:
        text = f.read()
    broken = []
    for number, target in links_of(text):
        if re.match(r"^[a-z][a-z0-9+.-]*:", target, re.I):  # http:, https:, mailto:
            continue
        path, _, anchor = target.partition("#")
        full = os.path.normpath(os.path.join(ROOT, os.path.dirname(page), path)) if path else os.path.join(ROOT, page)
        if os.path.commonpath([ROOT, full]) != ROOT or not os.path.exists(full):
            broken.append(f"{page}:{number}: {target}: no such file")
        elif anchor and full.endswith(".md") and anchor not in anchors_of(full):
            broken.append(f"{page}:{number}: {target}: no such heading in {os.path.relpath(full, ROOT)}")
    assert not broken, "\n".join(broken)


def test_every_docs_page_is_in_the_index():
    with open(os.path.join(ROOT, "docs", "README.md"), encoding="utf-8") as f:
        index = {t for _, t in links_of(f.read())}
    missing = [p for p in PAGES if p.startswith("docs/") and p != "docs/README.md" and os.path.basename(p) not in index]
    assert not missing, f"docs/README.md does not list {missing}"


def test_the_link_checker_finds_links_and_anchors():
    assert links_of("See [a](docs/a.md#x), ![b](b.png) and `[c](c.md)`.\n```\n[d](d.md)\n```\n[e]: e.md\n") == [
        (1, "docs/a.md#x"),
        (1, "b.png"),
        (5, "e.md"),
    ]
    assert slug("`hitf db`") == "hitf-db"
    assert slug("What S3's store keeps") == "what-s3s-store-keeps"
