#!/usr/bin/env python3
"""A nearest-neighbour placement policy: the new object goes where its most similar known object is.

Two ways to run it, with the same logic and the same ratings:
  over the pipe:   build/hitf ablation --backend exec --policy-cmd "python3 tools/policies/nearest_neighbour.py"
  as a callable:   hitf.run_ablation(out="out/nn", policy=nearest_neighbour.decide)

The known objects are the user's history (S3 sees it) or else the objects on the desk. Similarity:
2 points per attribute tag with the same value, 1 per word the names share; the latest best wins.
"""
import json
import re
import sys


def words(name):
    return set(w for w in re.split(r"[ _\-]+", name.lower()) if w)


def similarity(a, b):
    tags_a, tags_b = a.get("tags", {}), b.get("tags", {})
    same_tags = sum(1 for k, v in tags_a.items() if tags_b.get(k) == v)
    return 2 * same_tags + len(words(a["name"]) & words(b["name"]))


def decide(query):
    """The answer to one placement query (the `hitf place` query and answer, as dicts)."""
    new = query["query"]
    desk = [o for o in query.get("current_objects", []) if o.get("location")]
    known = [{"name": h["object"], "tags": h.get("tags", {}), "location": h["location"]} for h in query.get("history", [])]
    known = known or desk
    if not known:
        return {"error": "nothing known to compare with"}
    best, best_score = None, -1
    for o in known:
        score = similarity(new, o)
        if score >= best_score:
            best, best_score = o, score
    location = best["location"]
    if query.get("candidates") and location not in query["candidates"]:
        location = query["candidates"][0]
    answer = {"location": location, "rationale": "most like %s (score %d)" % (best["name"], best_score)}
    beside = [o["name"] for o in desk if o["location"] == location]
    if beside:
        answer["next_to"] = beside[0]
    return answer


def main():
    hello = json.loads(sys.stdin.readline())
    if hello.get("protocol") != "hitf-policy" or hello.get("version") != 1:
        sys.exit("nearest_neighbour.py: unexpected handshake %r" % hello)
    print(json.dumps({"protocol": "hitf-policy", "version": 1, "name": "nearest_neighbour.py"}), flush=True)
    for line in sys.stdin:
        query = json.loads(line)
        answer = decide(query)
        answer["id"] = query.get("id")
        print(json.dumps(answer), flush=True)


if __name__ == "__main__":
    main()
