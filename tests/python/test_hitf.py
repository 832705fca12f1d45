"""The Python module (build/python/hitf): worlds and frames as numpy arrays, reasoners, and the
ablation with a Python callable as the policy, which rates as the same policy over the pipe."""
import os
import shutil
import sys

import numpy as np
import pytest

import hitf

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "tools", "policies"))
import nearest_neighbour  # noqa: E402  (the example policy, used both ways in)

QUERY = {
    "user_id": "u1",
    "history": [{"object": "banana", "tags": {"color": "yellow"}, "location": "C"}],
    "current_objects": [{"name": "mug", "tags": {"color": "red"}, "location": "B"}, {"name": "pen", "location": "C"}],
    "candidates": ["A", "B", "C"],
    "query": {"name": "lemon", "tags": {"color": "yellow"}},
}
# the quick paper run on two users; oracle perception and identity, kinematic executor: only the policy differs
QUICK = dict(quick=True, configs=["S1", "S3"], identity_reference=False, perception="oracle", identity="oracle", executor="kinematic")


@pytest.fixture(scope="module")
def users(tmp_path_factory):
    folder = tmp_path_factory.mktemp("users")
    for split, name in (("dev", "bob"), ("test", "lena")):
        os.makedirs(folder / split)
        shutil.copy(os.path.join(ROOT, "scenes", "users", split, name + ".json"), folder / split)
    return str(folder)


def ratings(folder):
    return [(d["episode"], d["config"], d["object"], d["likert"]) for d in hitf.read_results(folder)["decisions"] if d["policy"] == "policy"]


def test_a_world_steps_and_renders_numpy_frames():
    world = hitf.World("desk_default", seed=0)
    assert "desk_default" in hitf.scene_names()
    t0 = world.time
    world.step(100)
    assert world.time == pytest.approx(t0 + 100 * world.timestep)
    names = world.object_names()
    assert [o["name"] for o in world.objects()] == names and names
    frame = world.render("desk_rgbd", segmentation=True)
    rgb, depth = frame["rgb"], frame["depth_m"]
    assert rgb.dtype == np.uint8 and rgb.ndim == 3 and rgb.shape[2] == 3
    assert depth.dtype == np.float32 and depth.shape == rgb.shape[:2]
    assert frame["labels"].shape == rgb.shape[:2]
    assert frame["K"].shape == (3, 3) and frame["T_world_cam"].shape == (4, 4)
    if "none" not in world.renderer:  # a GL backend rendered pixels: the desk fills the view at about a metre
        assert rgb.std() > 5
        assert 0.5 < np.median(depth[depth > 0]) < 2.0
    # moving an object moves its ground truth
    world.set_object_pose(names[0], 0.0, -0.15, 0.0)
    moved = next(o for o in world.objects() if o["name"] == names[0])
    assert moved["position_m"][0] == pytest.approx(0.0, abs=1e-6) and moved["position_m"][1] == pytest.approx(-0.15, abs=1e-6)
    with pytest.raises(ValueError, match="no_such_scene"):
        hitf.World("no_such_scene")


def test_reasoners_decide_with_any_backend_or_a_callable():
    embedded = hitf.Reasoner("embedded").decide(QUERY, "S3")
    assert embedded["location"] in QUERY["candidates"] and embedded["backend"] == "embedded"
    mine = hitf.Reasoner(policy=nearest_neighbour.decide).decide(QUERY, "S3")
    assert (mine["location"], mine["next_to"], mine["backend"], mine["fallback"]) == ("C", "pen", "python", False)
    piped = hitf.place(QUERY, "S3", policy_cmd=sys.executable + " " + os.path.join(ROOT, "tools", "policies", "nearest_neighbour.py"))
    assert (piped["location"], piped["next_to"], piped["backend"]) == ("C", "pen", "exec")
    with pytest.raises(ValueError, match="query"):
        hitf.Reasoner().decide({"current_objects": []}, "S3")
    with pytest.raises(ValueError, match="S4"):
        hitf.Reasoner().decide(QUERY, "S4")


def test_a_failing_callable_falls_back_and_says_why():
    def broken(query):
        raise KeyError("no such key")

    d = hitf.Reasoner(policy=broken).decide(QUERY, "S2")
    assert d["fallback"] and d["backend"] == "embedded" and "python: raised" in d["fallback_reason"] and "KeyError" in d["fallback_reason"]
    d = hitf.Reasoner(policy=lambda q: object()).decide(QUERY, "S2")
    assert d["fallback"] and "not a JSON value" in d["fallback_reason"]
    d = hitf.Reasoner(policy=lambda q: {"location": "Z"}, fallback=False).decide(QUERY, "S2")
    assert "error" in d and "not one of the candidates" in d["error"]


def test_the_callable_and_the_pipe_give_the_same_ratings(tmp_path, users):
    by_call = hitf.run_ablation(str(tmp_path / "call"), policy=nearest_neighbour.decide, users=users, **QUICK)
    by_pipe = hitf.run_ablation(str(tmp_path / "pipe"), users=users,
                                policy_cmd=sys.executable + " " + os.path.join(ROOT, "tools", "policies", "nearest_neighbour.py"), **QUICK)
    assert by_call["backend"] == "python" and by_pipe["backend"] == "exec"
    assert len(ratings(tmp_path / "call")) == 12
    assert ratings(tmp_path / "call") == ratings(tmp_path / "pipe")
    for summary in (by_call, by_pipe):
        assert all(c["fallbacks"] == 0 for c in summary["configs"].values())
    results = hitf.read_results(str(tmp_path / "call"))
    assert results["run"]["backends"]["reasoner"] == "python"
    assert results["summary"]["configs"]["S1"]["new_objects"]["n"] == 6
    # the two folders are one grid with one set of decision points: their comparison is 0, p = 1
    same = hitf.compare(str(tmp_path / "call"), str(tmp_path / "pipe"))
    assert same["points"] == 12 and same["gaps"]
    assert all(g["difference"]["gap_pct"] == 0 and g["difference"]["p_value"] == 1 for g in same["gaps"])
    with pytest.raises(ValueError, match="not of one grid|another grid"):
        hitf.compare(str(tmp_path / "call"), os.path.join(ROOT, "results", "ablation"))


def test_a_policy_that_raises_or_answers_garbage_never_stops_the_run(tmp_path, users):
    calls = []

    def flaky(query):
        calls.append(query["id"])
        if len(calls) % 3 == 1:
            raise RuntimeError("boom")
        if len(calls) % 3 == 2:
            return ["not", "an", "answer"]
        return nearest_neighbour.decide(query)

    summary = hitf.run_ablation(str(tmp_path / "flaky"), policy=flaky, users=users, **QUICK)
    assert len(calls) == 12
    assert len(ratings(tmp_path / "flaky")) == 12  # every decision made
    s1 = summary["configs"]["S1"]
    assert s1["fallbacks"] == 4 and s1["fallback_reasons"] == {"python: raised": 2, "python: malformed": 2}
