"""Every committed ablation results folder matches docs/summary.schema.json, and the schema refuses
what it should (a summary without its version, an unknown outcome, a key it does not know)."""
import copy
import json
import pathlib

import jsonschema
import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent.parent
SCHEMA = json.loads((ROOT / "docs" / "summary.schema.json").read_text())
FOLDERS = sorted(p.parent for p in (ROOT / "results").glob("*/summary.json"))  # the ablations' folders (the studies write eval.json)


def validator():
    jsonschema.Draft202012Validator.check_schema(SCHEMA)
    return jsonschema.Draft202012Validator(SCHEMA)


def test_there_are_committed_ablation_folders():
    assert any(f.name == "ablation" for f in FOLDERS) and any(f.name == "ablation_quick" for f in FOLDERS)


@pytest.mark.parametrize("folder", FOLDERS, ids=lambda f: f.name)
def test_a_committed_summary_matches_the_schema(folder):
    summary = json.loads((folder / "summary.json").read_text())
    errors = sorted(validator().iter_errors(summary), key=lambda e: list(e.absolute_path))
    assert not errors, f"{folder}/summary.json: " + "; ".join(f"{'/'.join(map(str, e.absolute_path))}: {e.message}" for e in errors[:5])


def test_the_schema_refuses_drift():
    summary = json.loads((ROOT / "results" / "ablation_quick" / "summary.json").read_text())
    v = validator()
    assert v.is_valid(summary)
    for change in (lambda s: s.pop("schema_version"),
                   lambda s: s.update(schema_version=2),
                   lambda s: s["configs"]["S1"]["execution"]["statuses"].update(teleported=1),
                   lambda s: s["configs"]["S1"].update(new_field=1),
                   lambda s: s["configs"]["S1"]["new_objects"].pop("ci95_pct")):
        bad = copy.deepcopy(summary)
        change(bad)
        assert not v.is_valid(bad)
