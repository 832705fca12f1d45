"""HITF-Sim from Python: desk scenes in MuJoCo, placement reasoners and the S1/S2/S3 ablation.

    import hitf                                   # with PYTHONPATH=build/python
    world = hitf.World("desk_default", seed=0)    # build a scene; world.step(), world.render("desk_rgbd")
    hitf.Reasoner("embedded").decide(query, "S3") # one placement decision (the `hitf place` query and answer)
    summary = hitf.run_ablation("out/mine", policy=my_policy, quick=True)  # a Python callable as the policy
    results = hitf.read_results("out/mine")       # run.json, summary.json and decisions.jsonl
    diff = hitf.compare("results/ablation", "out/mine")  # B - A with clustered CIs and p-values

A policy is a callable from the query dict to the answer dict: {"location": "B"} or
{"next_to": "mug"}, optionally with "analysis" and "rationale", or {"error": "..."} to decline.
See docs/policies.md.
"""
import json
import os

from ._hitf import World, Reasoner, run_ablation, merge, compare, scene_names, backend_names, __version__  # noqa: F401

__all__ = ["World", "Reasoner", "run_ablation", "merge", "compare", "read_results", "place", "scene_names", "backend_names", "__version__"]


def place(query, config="S3", **reasoner_options):
    """One decision for `query` (a dict, the `hitf place` query) by a Reasoner built from the options."""
    return Reasoner(**reasoner_options).decide(query, config)


def read_results(folder):
    """A results folder as dicts: {"run": run.json, "summary": summary.json, "decisions": [decisions.jsonl rows]}."""
    with open(os.path.join(folder, "run.json")) as f:
        run = json.load(f)
    with open(os.path.join(folder, "summary.json")) as f:
        summary = json.load(f)
    with open(os.path.join(folder, "decisions.jsonl")) as f:
        decisions = [json.loads(line) for line in f if line.strip()]
    return {"run": run, "summary": summary, "decisions": decisions}
