#!/usr/bin/env python3
"""The ablation table of results/ablation/runs, or of the directory given (see run.sh): per variant and case, the best
policy's score on 100 deterministic episodes (mean ± sd over seeds, and each seed's), and the
discriminator's state over the second half of each run (mean over metrics.csv rows): mean D
on the learner's fresh batch (d_mean), mean D on expert rows (d_expert), the share of the
batch at ψ's clip, D's accuracy on agent rows. Prints Markdown."""
import csv
import json
import statistics
import sys
from pathlib import Path

root = Path(sys.argv[1]).resolve() if len(sys.argv) > 1 else Path(__file__).resolve().parent / "runs"
order = [line.split('"')[1].split("|")[0] for line in (Path(__file__).parent / "run.sh").read_text().splitlines()
         if line.strip().startswith('"') and "|" in line]


def second_half(run):
    rows = list(csv.DictReader(open(run / "metrics.csv")))
    if not rows:
        return {}
    end = int(rows[-1]["env_steps"])
    rows = [r for r in rows if int(r["env_steps"]) >= end / 2]
    def mean(col):
        vals = [float(r[col]) for r in rows if r.get(col) not in (None, "", "NaN", "nan")]
        return statistics.fmean(vals) if vals else float("nan")
    return {c: mean(c) for c in ("d_mean", "d_expert", "psi_clip_frac", "d_acc_agent")}


def fmt(xs, digits=1):
    if not xs:
        return "—"
    m = statistics.fmean(xs)
    sd = f" ± {statistics.stdev(xs):.{digits}f}" if len(xs) > 1 else ""
    return f"{m:.{digits}f}{sd}"


cases = {}
for run in sorted(root.glob("*/*/summary.json")):
    variant, name = run.parent.parent.name, run.parent.name
    case = name.rsplit("-seed", 1)[0]
    s = json.loads(run.read_text())
    score = s["best_eval"]["mean_score"]
    cases.setdefault(case, {}).setdefault(variant, []).append((score, second_half(run.parent)))

if not cases:
    sys.exit("no finished runs under " + str(root))
for case, variants in sorted(cases.items()):
    print(f"\n### {case}\n")
    print("| variant | score (best policy) | seeds | d_mean | d_expert | at ψ clip | D acc. agent |")
    print("|---|---|---|---|---|---|---|")
    for v in sorted(variants, key=lambda v: order.index(v) if v in order else len(order)):
        runs = variants[v]
        scores = [r[0] for r in runs]
        col = lambda c: fmt([r[1].get(c, float("nan")) for r in runs], 3)
        each = ", ".join(f"{x:.1f}" for x in scores)
        print(f"| {v} | {fmt(scores)} | {each} | {col('d_mean')} | {col('d_expert')} | {col('psi_clip_frac')} | {col('d_acc_agent')} |")
