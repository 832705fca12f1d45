#!/usr/bin/env python3
"""What a policy pays per decision for the way in, on queries from a real ablation.

    PYTHONPATH=build/python /usr/bin/python3 bench/python_policy_bench.py [--queries QUERIES.jsonl] [--n 200]

Each policy times its own work; the overhead is the decision's latency as hitf measures it (from
the query to the checked decision) minus that. Two ways in: a Python callable (hitf.Reasoner(policy=...))
and the exec pipe to the same Python policy (tools/policies/nearest_neighbour.py's decide, reporting
its own time, JSON parse and dump included, in the rationale). Medians over 5 repetitions of every query.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import hitf

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
sys.path.insert(0, os.path.join(ROOT, "tools", "policies"))
import nearest_neighbour  # noqa: E402

# the pipe policy: nearest_neighbour.decide, reporting its own time (read to write) in microseconds
TIMED_PIPE_POLICY = r'''
import json, sys, time
sys.path.insert(0, %r)
import nearest_neighbour
sys.stdin.readline()
print(json.dumps({"protocol": "hitf-policy", "version": 1}), flush=True)
for line in sys.stdin:
    t0 = time.perf_counter()
    query = json.loads(line)
    answer = nearest_neighbour.decide(query)
    answer["id"] = query["id"]
    json.dumps(answer)  # what printing costs it, timed with the rest
    answer["rationale"] = "%%.3f" %% ((time.perf_counter() - t0) * 1e6)
    print(json.dumps(answer), flush=True)
''' % os.path.join(ROOT, "tools", "policies")


def queries_from(path, limit):
    """Queries (a JSONL file of hitf place queries, e.g. recorded by a policy), or made up like the
    ablation's: 10 objects on the desk, 60 sightings of 25 objects in the history."""
    out = []
    if path:
        with open(path) as f:
            out = [json.loads(line) for line in f if line.strip()][:limit]
    if not out:
        desk = [{"name": "object %d" % i, "tags": {"color": "red", "material": "plastic"}, "location": "ABCDEFGHI"[i % 9]} for i in range(10)]
        history = [{"object": "thing %d" % (i % 25), "tags": {"color": "blue"}, "location": "ABCDEFGHI"[i % 9]} for i in range(60)]
        out = [{"user_id": "u", "history": history, "current_objects": desk, "candidates": list("ABCDEFGHI"),
                "query": {"name": "new thing %d" % k, "tags": {"color": "red"}}} for k in range(limit)]
    for q in out:
        q.pop("id", None)
    return out


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--queries", default="")
    parser.add_argument("--n", type=int, default=200)
    parser.add_argument("--repetitions", type=int, default=5)
    args = parser.parse_args()
    queries = queries_from(args.queries, args.n)

    own = []

    def timed(query):
        t0 = time.perf_counter()
        answer = nearest_neighbour.decide(query)
        own.append((time.perf_counter() - t0) * 1e3)
        return answer

    callable_reasoner = hitf.Reasoner(policy=timed)
    with tempfile.NamedTemporaryFile("w", suffix=".py", delete=False) as f:
        f.write(TIMED_PIPE_POLICY)
    pipe_reasoner = hitf.Reasoner(policy_cmd="%s %s" % (sys.executable, f.name))
    embedded = hitf.Reasoner("embedded")

    rows = {"callable": [], "pipe": [], "embedded": []}
    for _ in range(args.repetitions):
        per = {"callable": [], "pipe": [], "embedded": []}
        for q in queries:
            own.clear()
            d = callable_reasoner.decide(q, "S3")
            assert not d["fallback"], d
            per["callable"].append(d["latency_ms"] - own[0])
            d = pipe_reasoner.decide(q, "S3")
            assert not d["fallback"], d
            per["pipe"].append(d["latency_ms"] - float(d["rationale"]) / 1e3)
            per["embedded"].append(embedded.decide(q, "S3")["latency_ms"])
        for k in rows:
            rows[k].append(statistics.median(per[k]))
    os.unlink(f.name)
    print("queries: %d (%s), repetitions: %d" % (len(queries), args.queries or "made up", args.repetitions))
    for k, label in (("callable", "Python callable: overhead per decision"), ("pipe", "exec pipe: overhead per decision"),
                     ("embedded", "embedded reasoner: whole decision (for scale)")):
        print("%-48s median %.4f ms (medians of the repetitions: %s)" % (label, statistics.median(rows[k]),
                                                                         ", ".join("%.4f" % v for v in rows[k])))


if __name__ == "__main__":
    main()
