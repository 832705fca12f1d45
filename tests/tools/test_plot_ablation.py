"""tools/plot/ablation on copies of the committed results folders: the PNGs it writes, that it
writes only into its output folder, and its exit 2 on bad input.

Run: /usr/bin/python3 -m pytest -q -p no:cacheprovider tests/tools
"""
import csv
import os
import shutil
import struct
import subprocess
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.image  # noqa: E402
import pytest  # noqa: E402

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
SCRIPT = os.path.join(ROOT, "tools", "plot", "ablation")
RESULTS = os.path.join(ROOT, "results")
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
FIGURES = {"satisfaction.png", "desk.png", "strata.png", "latency.png", "learning_curve.png"}


def copy_results(name, destination, files):
    os.makedirs(destination)
    for f in files:
        shutil.copy(os.path.join(RESULTS, name, f), destination)
    return str(destination)


def plot(*args):
    return subprocess.run([sys.executable, SCRIPT, *map(str, args)], capture_output=True, text=True, timeout=120)


def written(proc):
    """The PNG paths the script printed (its other stdout lines are notes)."""
    return [line for line in proc.stdout.splitlines() if not line.startswith("note:")]


def tree(folder):
    return sorted(os.path.relpath(os.path.join(d, f), folder) for d, _, fs in os.walk(folder) for f in fs)


def check_png(path):
    with open(path, "rb") as f:
        head = f.read(24)
    assert head[:8] == PNG_SIGNATURE, path
    assert head[12:16] == b"IHDR", path
    width, height = struct.unpack(">II", head[16:24])
    image = matplotlib.image.imread(path)
    assert image.shape[1] == width and image.shape[0] == height, path
    assert width > 300 and height > 300, (path, width, height)
    return width, height


@pytest.fixture(scope="module")
def paper(tmp_path_factory):
    """results/ablation (the paper protocol, with decisions.csv), plotted into its default plots/."""
    folder = copy_results("ablation", tmp_path_factory.mktemp("paper") / "ablation",
                          ["summary.json", "run.json", "decisions.csv"])
    return folder, plot(folder)


@pytest.fixture(scope="module")
def sessions(tmp_path_factory):
    """results/ablation_sessions (summary.json and run.json only), plotted with --out into a fresh
    nested folder beside it."""
    base = tmp_path_factory.mktemp("sessions")
    folder = copy_results("ablation_sessions", base / "ablation_sessions", ["summary.json", "run.json"])
    before = tree(base)
    out = base / "fresh" / "nested" / "plots"
    proc = plot(folder, "--out", out)
    return base, folder, str(out), before, proc


def test_the_script_is_an_executable_python3_script():
    assert os.access(SCRIPT, os.X_OK)
    with open(SCRIPT) as f:
        assert f.readline().strip() == "#!/usr/bin/env python3"
    proc = plot("--help")
    assert proc.returncode == 0 and "RESULTS_DIR" in proc.stdout and "--out" in proc.stdout


def test_the_paper_folder_gives_satisfaction_strata_and_latency(paper):
    folder, proc = paper
    assert proc.returncode == 0, proc.stderr
    plots = os.path.join(folder, "plots")
    expected = [os.path.join(plots, n) for n in ("satisfaction.png", "desk.png", "strata.png", "latency.png")]
    assert written(proc) == expected
    for path in expected:
        check_png(path)
    assert sorted(os.listdir(plots)) == sorted(os.path.basename(p) for p in expected)
    assert any(line.startswith("note: learning_curve.png skipped") for line in proc.stdout.splitlines())


def test_the_sessions_folder_gives_the_learning_curve_and_no_latency(sessions):
    _, _, out, _, proc = sessions
    assert proc.returncode == 0, proc.stderr
    expected = [os.path.join(out, n) for n in ("satisfaction.png", "desk.png", "strata.png", "learning_curve.png")]
    assert written(proc) == expected
    for path in expected:
        check_png(path)
    assert any(line.startswith("note: latency.png skipped") for line in proc.stdout.splitlines())


def test_the_learning_curve_appears_only_for_the_sessions_protocol(paper, sessions):
    assert not os.path.exists(os.path.join(paper[0], "plots", "learning_curve.png"))
    assert os.path.exists(os.path.join(sessions[2], "learning_curve.png"))


def test_out_creates_a_fresh_folder_and_writes_nothing_else(sessions):
    base, folder, out, before, proc = sessions
    assert proc.returncode == 0, proc.stderr
    assert not os.path.exists(os.path.join(folder, "plots"))
    after = tree(base)
    new = sorted(set(after) - set(before))
    assert set(before) <= set(after)
    assert new == sorted(os.path.relpath(os.path.join(out, n), base) for n in os.listdir(out))
    assert set(os.listdir(out)) <= FIGURES


def test_two_lightings_in_decisions_csv_add_a_lighting_panel(paper, tmp_path):
    folder = copy_results("ablation", tmp_path / "two_lightings", ["summary.json"])
    with open(os.path.join(RESULTS, "ablation", "decisions.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    for row in rows:
        if row["episode"].endswith("_t1"):
            row["lighting"] = "dim"
    with open(os.path.join(folder, "decisions.csv"), "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    proc = plot(folder)
    assert proc.returncode == 0, proc.stderr
    _, one_panel = check_png(os.path.join(paper[0], "plots", "strata.png"))
    _, two_panels = check_png(os.path.join(folder, "plots", "strata.png"))
    assert two_panels > 1.6 * one_panel


@pytest.mark.parametrize("case", ["missing_folder", "no_summary", "malformed_summary", "no_configs"])
def test_bad_input_exits_2_naming_the_file(tmp_path, case):
    folder = tmp_path / "results"
    if case != "missing_folder":
        folder.mkdir()
        shutil.copy(os.path.join(RESULTS, "ablation", "run.json"), folder)
    summary = folder / "summary.json"
    if case == "malformed_summary":
        summary.write_text('{"configs": {"S1": {"new_objects": ')
    elif case == "no_configs":
        summary.write_text('{"protocol": "paper", "configs": {}}')
    proc = plot(folder)
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    named = str(folder) if case == "missing_folder" else str(summary)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and named in lines[0], proc.stderr
    assert proc.stdout == ""
    assert not (folder / "plots").exists()
