#!/usr/bin/env python3
"""Where a Thrower policy hits and misses: its episodes' hit rate per cell of a 3 x 3 grid over
the goal square (x in [0.275, 0.875], y in [0.2, 0.8]), from a JSONL export of its episodes.

    trgail expert record --policy D/checkpoints/best.safetensors --task thrower \\
        --episodes 200 --seed 5000000 --out /tmp/p.mcap
    trgail export /tmp/p.mcap --format jsonl --topics 'trgail/demos/expert' --out /tmp/p.jsonl
    python3 results/ablation/goal-cells.py /tmp/p.jsonl

`expert record` runs the mean action (deterministic, as the grid scores), so the cells add
up to the policy's success rate on those 200 goals. Observation layout: goal x, y at 20, 21."""
import json, sys

X0, Y0, W = 0.275, 0.2, 0.2
episodes = []
for line in open(sys.argv[1]):
    row = json.loads(line)
    if row["episode_start"]:
        episodes.append({"goal": row["obs"][20:22], "hit": False})
    episodes[-1]["hit"] |= row["reward"] > 0
cells = {}
for e in episodes:
    x, y = e["goal"]
    key = (min(2, int((x - X0) / W)), min(2, int((y - Y0) / W)))
    n, h = cells.get(key, (0, 0))
    cells[key] = (n + 1, h + e["hit"])
print(f"{sum(e['hit'] for e in episodes)} of {len(episodes)} episodes hit")
print("hits / episodes by goal cell; rows: x near to far, columns: y near to far")
for i in range(3):
    print("  ".join("%3d/%3d" % cells.get((i, j), (0, 0))[::-1] for j in range(3)))
