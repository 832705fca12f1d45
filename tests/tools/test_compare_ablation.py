"""tools/compare_ablation in both modes on the committed quick run: exact fails on any changed figure;
statistical passes a run against itself and fails one that is made much worse for every user."""
import json
import os
import pathlib
import shutil
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent.parent
TOOL = ROOT / "tools" / "compare_ablation"
QUICK = ROOT / "results" / "ablation_quick"
HITF = os.environ.get("HITF_BINARY", str(ROOT / "build" / "hitf"))


def run(*args):
    return subprocess.run([sys.executable, str(TOOL), *map(str, args)], capture_output=True, text=True)


def copy_of(tmp_path, name):
    dst = tmp_path / name
    for f in ("run.json", "summary.json", "decisions.jsonl", "decisions.csv"):
        if (QUICK / f).exists():
            dst.mkdir(exist_ok=True)
            shutil.copy(QUICK / f, dst / f)
    return dst


def test_exact_mode_passes_the_same_run_and_fails_a_changed_figure(tmp_path):
    assert run(QUICK / "summary.json", QUICK / "summary.json").returncode == 0
    changed = copy_of(tmp_path, "changed")
    summary = json.loads((changed / "summary.json").read_text())
    summary["configs"]["S3"]["new_objects"]["satisfaction_pct"] += 0.5
    (changed / "summary.json").write_text(json.dumps(summary))
    done = run(changed / "summary.json", QUICK / "summary.json")
    assert done.returncode == 1 and "CHANGED" in done.stdout


@pytest.mark.skipif(not os.path.exists(HITF), reason="needs the hitf binary (HITF_BINARY)")
def test_statistical_mode_fails_only_a_significantly_worse_run(tmp_path):
    same = run(QUICK / "summary.json", QUICK / "summary.json", "--mode", "statistical", "--hitf", HITF)
    assert same.returncode == 0, same.stdout + same.stderr
    assert "WORSE" not in same.stdout
    worse = copy_of(tmp_path, "worse")
    rows = [json.loads(line) for line in (worse / "decisions.jsonl").read_text().splitlines() if line.strip()]
    for r in rows:
        if r["config"] == "S3" and r["policy"] == "policy" and r["is_new"]:
            r["likert"] = 1
    (worse / "decisions.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    done = run(worse / "summary.json", QUICK / "summary.json", "--mode", "statistical", "--hitf", HITF)
    assert done.returncode == 1, done.stdout + done.stderr
    assert any(line.startswith("S3 ") and "decision" in line and line.endswith("WORSE") for line in done.stdout.splitlines()), done.stdout


def test_summaries_of_other_protocols_are_not_compared():
    done = run(ROOT / "results" / "ablation_tidy" / "summary.json", QUICK / "summary.json", "--mode", "statistical")
    assert done.returncode == 2 and "not comparable" in done.stderr
