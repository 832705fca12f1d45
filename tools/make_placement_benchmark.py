#!/usr/bin/env python3
# Writes the embedded reasoner's text benchmark: small scenarios of seen placements and unseen
# objects, grouped by what the user's arrangement follows. Each line is a `hitf place` query with
# its id, grouping kind and expected location. Regenerate with
#   python3 tools/make_placement_benchmark.py > tests/data/placement_benchmark.jsonl
import json, sys

def o(spec, loc=None):
    # "name" or "name|key=value,key=value"
    name, _, tags = spec.partition("|")
    d = {"name" if loc is None else "object": name.strip()}
    if tags:
        d["tags"] = dict(kv.split("=") for kv in tags.split(","))
    if loc is not None:
        d["location"] = loc
    return d

lines = []
def scen(sid, grouping, history, queries, desk=None, candidates=None):
    for i, (q, expected) in enumerate(queries):
        query = {"user_id": "bench", "history": [o(s, l) for s, l in history]}
        if desk:
            query["current_objects"] = [dict(name=x["object"], **({"tags": x["tags"]} if "tags" in x else {}), location=x["location"]) for x in (o(s, l) for s, l in desk)]
        if candidates:
            query["candidates"] = candidates
        query["query"] = o(q)
        lines.append({"id": f"{sid}.{i+1}", "grouping": grouping, "expected": expected, "query": query})

T = lambda cat, color, mat, fn: f"|category={cat},color={color},material={mat},function={fn}"

# ---------------- category (the kind of object decides) ----------------
scen("cat01", "category",
     [("pen", "A"), ("marker", "A"), ("mug", "C"), ("cup", "C"), ("book", "G"), ("magazine", "G")],
     [("pencil", "A"), ("teacup", "C"), ("novel", "G")])
scen("cat02", "category",
     [("scissors", "drawer"), ("knife", "drawer"), ("apple", "fruit bowl"), ("banana", "fruit bowl"), ("stapler", "shelf")],
     [("orange", "fruit bowl"), ("razor", "drawer")])
scen("cat03", "category",
     [("wristwatch", "B"), ("clock", "B"), ("lipstick", "H"), ("comb", "H"), ("hairbrush", "H")],
     [("stopwatch", "B"), ("mascara", "H")])
scen("cat04", "category",
     [("keyboard", "E"), ("mouse", "E"), ("monitor", "E"), ("plate", "I"), ("bowl", "I"), ("spoon", "I")],
     [("fork", "I"), ("printer", "E")])
scen("cat05", "category",
     [("hammer", "toolbox"), ("screwdriver", "toolbox"), ("wrench", "toolbox"), ("sock", "basket"), ("shirt", "basket")],
     [("pliers", "toolbox"), ("sweater", "basket")])
scen("cat06", "category",
     [("cup" + T("cup", "white", "ceramic", "drinking"), "A"), ("cup" + T("cup", "blue", "plastic", "drinking"), "A"),
      ("pen" + T("pen", "blue", "plastic", "writing"), "C"), ("pen" + T("pen", "black", "metal", "writing"), "C"),
      ("watch" + T("watch", "silver", "metal", "timekeeping"), "I")],
     [("cup" + T("cup", "clear", "glass", "drinking"), "A"), ("pen" + T("pen", "red", "plastic", "writing"), "C"),
      ("watch" + T("watch", "gold", "metal", "timekeeping"), "I")])
scen("cat07", "category",
     [("perfume" + T("perfume", "pink", "glass", "grooming"), "G"), ("perfume" + T("perfume", "clear", "glass", "grooming"), "G"),
      ("mug" + T("mug", "green", "ceramic", "drinking"), "B"), ("bottle" + T("bottle", "blue", "plastic", "drinking"), "B")],
     [("perfume" + T("perfume", "purple", "glass", "grooming"), "G"), ("mug" + T("mug", "yellow", "ceramic", "drinking"), "B")])
scen("cat08", "category",
     [("dog", "left"), ("cat", "left"), ("rose", "right"), ("tulip", "right")],
     [("horse", "left"), ("daisy", "right")])
scen("cat09", "category",
     [("hammer", "A"), ("saw", "A"), ("violin", "C"), ("guitar", "C"), ("drum", "C")],
     [("chisel", "A"), ("flute", "C")])
scen("cat10", "category",
     [("coin", "tray"), ("banknote", "tray"), ("ring", "jewelry box"), ("necklace", "jewelry box"), ("bracelet", "jewelry box")],
     [("earring", "jewelry box"), ("dollar", "tray")])
scen("cat11", "category",
     [("bread", "counter"), ("cheese", "counter"), ("soap", "sink"), ("shampoo", "sink"), ("toothbrush", "sink")],
     [("butter", "counter"), ("toothpaste", "sink")])
scen("cat12", "category",
     [("tennis ball", "B"), ("football", "B"), ("water bottle", "F"), ("coffee mug", "F")],
     [("baseball", "B"), ("wine glass", "F")])

# ---------------- color (things of one colour together) ----------------
scen("col01", "color",
     [("mug|color=red", "A"), ("pen|color=red", "A"), ("book|color=blue", "C"), ("stapler|color=blue", "C")],
     [("scissors|color=red", "A"), ("notebook|color=blue", "C")])
scen("col02", "color",
     [("red mug", "left"), ("red stapler", "left"), ("green book", "right"), ("green bottle", "right")],
     [("red pen", "left"), ("green cup", "right")])
scen("col03", "color",
     [("cup" + T("cup", "white", "ceramic", "drinking"), "B"), ("phone" + T("phone", "white", "plastic", "communication"), "B"),
      ("comb" + T("comb", "black", "plastic", "grooming"), "H"), ("stapler" + T("stapler", "black", "metal", "fastening"), "H")],
     [("headphones" + T("headphones", "white", "plastic", "listening"), "B"), ("watch" + T("watch", "black", "rubber", "timekeeping"), "H")])
scen("col04", "color",
     [("banana|color=yellow", "E"), ("notebook|color=yellow", "E"), ("mug|color=yellow", "E"), ("eraser|color=pink", "G"), ("perfume|color=pink", "G")],
     [("pencil|color=yellow", "E"), ("lipstick|color=pink", "G")])
scen("col05", "color",
     [("blue pen", "A"), ("blue notebook", "A"), ("black phone", "I"), ("black comb", "I"), ("black watch", "I")],
     [("blue bottle", "A"), ("black stapler", "I")])
scen("col06", "color",
     [("keys|color=silver", "tray"), ("watch|color=silver", "tray"), ("ruler|color=brown", "shelf"), ("comb|color=brown", "shelf"),
      ("glasses case|color=brown", "shelf")],
     [("bottle|color=silver", "tray"), ("wallet|color=brown", "shelf")])
scen("col07", "color",
     [("orange|color=orange", "C"), ("scissors|color=orange", "C"), ("lime|color=green", "G"), ("mug|color=green", "G"), ("book|color=green", "G")],
     [("pen|color=orange", "C"), ("stapler|color=green", "G")])
scen("col08", "color",
     [("purple perfume", "B"), ("purple notebook", "B"), ("grey calculator", "H"), ("grey mouse", "H")],
     [("purple pen", "B"), ("grey phone", "H")])
scen("col09", "color",
     [("cup|category=cup,color=red,material=ceramic", "D"), ("cup|category=cup,color=blue,material=ceramic", "F"),
      ("pen|category=pen,color=red,material=plastic", "D"), ("pen|category=pen,color=blue,material=plastic", "F")],
     [("book|category=book,color=red,material=paper", "D"), ("mug|category=mug,color=blue,material=ceramic", "F")])

# ---------------- material (what things are made of) ----------------
scen("mat01", "material",
     [("spoon|material=metal", "A"), ("keys|material=metal", "A"), ("ruler|material=wood", "C"), ("comb|material=wood", "C")],
     [("scissors|material=metal", "A"), ("pencil|material=wood", "C")])
scen("mat02", "material",
     [("glass cup", "shelf"), ("glass bottle", "shelf"), ("plastic ruler", "drawer"), ("plastic comb", "drawer")],
     [("glass vase", "shelf"), ("plastic bottle", "drawer")])
scen("mat03", "material",
     [("cup" + T("cup", "clear", "glass", "drinking"), "B"), ("perfume" + T("perfume", "pink", "glass", "grooming"), "B"),
      ("watch" + T("watch", "silver", "metal", "timekeeping"), "H"), ("stapler" + T("stapler", "black", "metal", "fastening"), "H"),
      ("book" + T("book", "red", "paper", "reading"), "E")],
     [("perfume" + T("perfume", "clear", "glass", "grooming"), "B"), ("scissors" + T("scissors", "orange", "metal", "cutting"), "H"),
      ("notebook" + T("notebook", "blue", "paper", "writing"), "E")])
scen("mat04", "material",
     [("wooden spoon", "left"), ("wooden ruler", "left"), ("leather wallet", "right"), ("leather belt", "right")],
     [("wooden comb", "left"), ("leather glove", "right")])
scen("mat05", "material",
     [("eraser|material=rubber", "G"), ("rubber duck|material=rubber", "G"), ("napkin|material=paper", "I"), ("envelope|material=paper", "I"),
      ("notebook|material=paper", "I")],
     [("ball|material=rubber", "G"), ("book|material=paper", "I")])
scen("mat06", "material",
     [("mug|category=mug,material=ceramic", "A"), ("plate|category=plate,material=ceramic", "A"), ("scarf|category=scarf,material=fabric", "C"),
      ("glasses case|category=glasses_case,material=fabric", "C")],
     [("vase|category=vase,material=ceramic", "A"), ("pillow|category=pillow,material=fabric", "C")])
scen("mat07", "material",
     [("metal pen", "tray"), ("metal watch", "tray"), ("metal keys", "tray"), ("plastic pen", "cup holder"), ("plastic cup", "cup holder")],
     [("metal bottle", "tray"), ("plastic watch", "cup holder")])
scen("mat08", "material",
     [("pen|category=pen,color=black,material=metal", "B"), ("pen|category=pen,color=blue,material=plastic", "F"),
      ("watch|category=watch,color=silver,material=metal", "B"), ("watch|category=watch,color=black,material=rubber", "F"),
      ("bottle|category=bottle,color=silver,material=metal", "B")],
     [("keys|category=keys,color=gold,material=metal", "B"), ("headphones|category=headphones,color=white,material=plastic", "F")])
scen("mat09", "material",
     [("cotton towel", "D"), ("cotton shirt", "D"), ("steel knife", "F"), ("steel spoon", "F")],
     [("cotton sock", "D"), ("steel fork", "F")])

# ---------------- function (what things are for) ----------------
scen("fun01", "function",
     [("pen|function=writing", "A"), ("notebook|function=writing", "A"), ("mug|function=drinking", "C"), ("bottle|function=drinking", "C")],
     [("pencil|function=writing", "A"), ("cup|function=drinking", "C")])
scen("fun02", "function",
     [("phone", "charging dock"), ("laptop", "charging dock"), ("headphones", "charging dock"), ("sponge", "cleaning caddy"), ("brush", "cleaning caddy")],
     [("tablet", "charging dock"), ("mop", "cleaning caddy")])
scen("fun03", "function",
     [("comb" + T("comb", "black", "plastic", "grooming"), "G"), ("lipstick" + T("lipstick", "red", "metal", "grooming"), "G"),
      ("calculator" + T("calculator", "grey", "plastic", "calculating"), "C"), ("ruler" + T("ruler", "clear", "plastic", "measuring"), "C"),
      ("stapler" + T("stapler", "black", "metal", "fastening"), "C")],
     [("perfume" + T("perfume", "pink", "glass", "grooming"), "G")])
scen("fun04", "function",
     [("book", "shelf"), ("newspaper", "shelf"), ("magazine", "shelf"), ("hammer", "toolbox"), ("screwdriver", "toolbox")],
     [("dictionary", "shelf"), ("wrench", "toolbox")])
scen("fun05", "function",
     [("towel", "bathroom"), ("soap", "bathroom"), ("pillow", "bedroom"), ("blanket", "bedroom")],
     [("sponge", "bathroom"), ("quilt", "bedroom")])
scen("fun06", "function",
     [("watch|function=timekeeping", "B"), ("clock|function=timekeeping", "B"), ("headphones|function=listening", "H"), ("speaker|function=listening", "H")],
     [("timer|function=timekeeping", "B"), ("radio|function=listening", "H")])
scen("fun07", "function",
     [("tissue", "E"), ("napkin", "E"), ("pen", "A"), ("pencil", "A"), ("crayon", "A")],
     [("handkerchief", "E"), ("marker", "A")])
scen("fun08", "function",
     [("stapler", "left tray"), ("tape", "left tray"), ("glue", "left tray"), ("coffee", "right tray"), ("tea", "right tray")],
     [("paper clip", "left tray"), ("juice", "right tray")])
scen("fun09", "function",
     [("scissors|category=scissors,function=cutting", "D"), ("knife|category=knife,function=cutting", "D"),
      ("ruler|category=ruler,function=measuring", "F"), ("tape measure|category=tape_measure,function=measuring", "F")],
     [("blade|category=blade,function=cutting", "D"), ("protractor|category=protractor,function=measuring", "F")])
scen("fun10", "function",
     [("toothbrush", "sink"), ("razor", "sink"), ("comb", "sink"), ("wallet", "entrance"), ("keys", "entrance")],
     [("hairbrush", "sink"), ("umbrella", "entrance")])

# ---------------- mixed (a rule list: the first rule that matches decides) ----------------
# rules: pens -> A; metal -> C; red -> G; anything else -> E
M1 = [("pen|category=pen,color=blue,material=plastic", "A"), ("pen|category=pen,color=black,material=metal", "A"),
      ("watch|category=watch,color=silver,material=metal", "C"), ("keys|category=keys,color=gold,material=metal", "C"),
      ("book|category=book,color=red,material=paper", "G"), ("stapler|category=stapler,color=red,material=plastic", "G"),
      ("mug|category=mug,color=green,material=ceramic", "E"), ("comb|category=comb,color=black,material=plastic", "E"),
      ("notebook|category=notebook,color=yellow,material=paper", "E")]
scen("mix01", "mixed", M1,
     [("pen|category=pen,color=red,material=plastic", "A"), ("scissors|category=scissors,color=blue,material=metal", "C"),
      ("cup|category=cup,color=red,material=ceramic", "G"), ("phone|category=phone,color=white,material=plastic", "E")])
# rules: drinking things -> B; paper things -> H; anything else -> F
M2 = [("mug|category=mug,material=ceramic,function=drinking", "B"), ("bottle|category=bottle,material=plastic,function=drinking", "B"),
      ("book|category=book,material=paper,function=reading", "H"), ("notebook|category=notebook,material=paper,function=writing", "H"),
      ("stapler|category=stapler,material=metal,function=fastening", "F"), ("comb|category=comb,material=plastic,function=grooming", "F"),
      ("watch|category=watch,material=metal,function=timekeeping", "F")]
scen("mix02", "mixed", M2,
     [("cup|category=cup,material=glass,function=drinking", "B"), ("envelope|category=envelope,material=paper,function=mailing", "H"),
      ("calculator|category=calculator,material=plastic,function=calculating", "F")])
# rules: glass -> A; grooming -> C; black -> I; anything else -> E
M3 = [("cup|category=cup,color=clear,material=glass,function=drinking", "A"), ("perfume|category=perfume,color=pink,material=glass,function=grooming", "A"),
      ("comb|category=comb,color=brown,material=wood,function=grooming", "C"), ("lipstick|category=lipstick,color=red,material=metal,function=grooming", "C"),
      ("phone|category=phone,color=black,material=metal,function=communication", "I"), ("stapler|category=stapler,color=black,material=metal,function=fastening", "I"),
      ("ruler|category=ruler,color=clear,material=plastic,function=measuring", "E"), ("mug|category=mug,color=green,material=ceramic,function=drinking", "E")]
scen("mix03", "mixed", M3,
     [("bottle|category=bottle,color=green,material=glass,function=drinking", "A"), ("lipstick|category=lipstick,color=pink,material=plastic,function=grooming", "C"),
      ("headphones|category=headphones,color=black,material=plastic,function=listening", "I"), ("book|category=book,color=green,material=paper,function=reading", "E")])
# names only: writing things -> A; fruit -> fruit bowl; everything else -> shelf
scen("mix04", "mixed",
     [("pen", "A"), ("pencil", "A"), ("apple", "fruit bowl"), ("pear", "fruit bowl"), ("book", "shelf"), ("lamp", "shelf"), ("photo", "shelf")],
     [("crayon", "A"), ("plum", "fruit bowl"), ("vase", "shelf")])
# with a current desk: the layout itself is evidence (no history for these)
scen("mix05", "mixed", [],
     [("pencil", "A"), ("teaspoon", "C")],
     desk=[("pen", "A"), ("marker", "A"), ("fork", "C"), ("knife", "C"), ("book", "G")])
scen("mix06", "mixed", [("red mug", "G")],
     [("red pen", "G"), ("blue cup", "C")],
     desk=[("red stapler", "G"), ("red book", "G"), ("blue notebook", "C"), ("blue bottle", "C")])
scen("mix07", "mixed",
     [("pen", "pen cup"), ("pencil", "pen cup"), ("mug", "coaster"), ("book", "shelf")],
     [("highlighter", "pen cup"), ("teacup", "coaster")],
     candidates=["pen cup", "coaster", "shelf", "drawer"])

# ---------------- harder: cross-cutting distractors, noise, polysemy, more locations ----------------
scen("hard01", "color",
     [("red pen", "A"), ("red mug", "A"), ("blue pen", "C"), ("blue mug", "C")],
     [("red notebook", "A"), ("blue stapler", "C")])
scen("hard02", "category",
     [("pen|color=red", "A"), ("pen|color=blue", "A"), ("mug|color=red", "C"), ("mug|color=blue", "C")],
     [("pencil|color=red", "A"), ("cup|color=blue", "C")])
scen("hard03", "material",
     [("metal pen", "B"), ("metal spoon", "B"), ("plastic pen", "H"), ("plastic spoon", "H")],
     [("metal scissors", "B"), ("plastic comb", "H")])
scen("hard04", "function",
     [("phone", "E"), ("headphones", "E"), ("calculator", "E"), ("stapler", "A"), ("tape", "A"), ("scissors", "A")],
     [("keyboard", "E"), ("glue", "A")])
scen("hard05", "function",
     [("spoon", "kitchen"), ("fork", "kitchen"), ("plate", "kitchen"), ("toothbrush", "bathroom"), ("soap", "bathroom"), ("towel", "bathroom")],
     [("ladle", "kitchen"), ("shampoo", "bathroom")])
scen("hard06", "category",
     [("pen", "A"), ("pencil", "A"), ("marker", "A"), ("crayon", "C"), ("mug", "C"), ("cup", "C"), ("bowl", "C")],
     [("highlighter", "A"), ("teacup", "C")])
scen("hard07", "mixed",
     [("small box", "A"), ("small cup", "A"), ("large box", "C"), ("large cup", "C")],
     [("small bottle", "A"), ("large bottle", "C")])
scen("hard08", "function",
     [("cup|category=cup,function=drinking", "A"), ("bottle|category=bottle,function=drinking", "A"),
      ("cup|category=cup,function=storage", "C"), ("box|category=box,function=storage", "C")],
     [("jar|category=jar,function=storage", "C"), ("mug|category=mug,function=drinking", "A")])
scen("hard09", "color",
     [("red book", "A"), ("red cup", "A"), ("blue book", "C"), ("blue cup", "C"), ("green book", "G"), ("green cup", "G"),
      ("yellow book", "I"), ("yellow cup", "I")],
     [("yellow towel", "I"), ("green lamp", "G")])
scen("hard10", "material",
     [("cup|color=clear,material=glass", "A"), ("perfume|color=pink,material=glass", "A"), ("ruler|color=clear,material=plastic", "C"),
      ("comb|color=pink,material=plastic", "C")],
     [("bottle|color=pink,material=glass", "A"), ("box|color=clear,material=plastic", "C")])
scen("hard11", "category",
     [("keyboard", "E"), ("monitor", "E"), ("mouse", "E"), ("apple", "bowl"), ("cherry", "bowl")],
     [("laptop", "E"), ("grape", "bowl")])
scen("hard12", "mixed",
     [("cap", "hook"), ("beret", "hook"), ("apple", "bowl"), ("lemon", "bowl"), ("book", "shelf"), ("candle", "shelf"),
      ("clock", "shelf"), ("photo", "shelf")],
     [("bonnet", "hook"), ("peach", "bowl"), ("stapler", "shelf")])

for l in lines:
    sys.stdout.write(json.dumps(l) + "\n")
print(len(lines), "queries,", len({l["id"].split(".")[0] for l in lines}), "scenarios", file=sys.stderr)
