#!/usr/bin/env python3
"""Copies each task's "### Score" table of results/calibrated/paper-table.md (and of the
grids beside it, such as thrower-5m/paper-table.md) into README.md between the
<!-- calibrated-table --> markers, under a bold task heading with its budget."""
import pathlib, re

root = pathlib.Path(__file__).resolve().parents[2]
here = root / "results/calibrated"
def budget_of(path):
    m = re.search(r"Budget (\d+) env steps", path.read_text())
    return int(m.group(1)) if m else 0


# The grids beside the main one by budget (thrower-5m before thrower-20m), in the order LABELS
# lists them: Thrower's task defaults first, then the global defaults, the re-run of them with
# the new selection, the other σ 1 variants, the σ 4.5 ones.
LABELS = {
    "thrower-5m-floor-release": "**Thrower's task defaults** since 2026-12-25: for trgail, gail and ppo the policy's log σ held at or above 0 for the first half of the run, then released to −1 (the values of `results/calibrated/thrower-floor-release.toml`, white action noise); the bc, bc+ppo and trgail+bc cells, which the task defaults leave as they were, are the grids' that ran them (run-parts.sh part 176)",
    "thrower-5m": "the global defaults, Thrower's until 2026-12-25",
    "thrower-5m-selected": "the defaults again, the best policy chosen between the training-best and the final one on selection episodes of its own",
    "thrower-5m-success": "the defaults with the agent's successful episodes joining D's demonstrations (`success_share` 0.5)",
    "thrower-5m-success0.1": "as the one above at a share of 0.1",
    "thrower-5m-success0.3-cells3": "the defaults with `success_share` 0.3 scaled by the successes' coverage of the goal square in 3 × 3 cells (`success_cells` 3)",
    "striker-3m-success0.3-cells3": "Striker's defaults with `success_share` 0.3 scaled by coverage in 3 × 3 cells (`success_cells` 3)",
    "striker-3m-success0.1": "Striker's defaults with `success_share` 0.1",
    "striker-3m-nogoal": "Striker's defaults with D blind to the goal's columns (`ignore_obs` [20, 21, 22])",
    "thrower-5m-nogoal": "the defaults with D blind to the goal's columns (`ignore_obs` [20, 21, 22])",
    "thrower-5m-noise0.95-floor": "the actors' action noise correlated in time (`noise_correlation` 0.95) and the policy's log σ held at or above 0 for the first half, then released to −1 (`results/calibrated/thrower-noise0.95-floor.toml`)",
    "thrower-5m-floor-pinned": "the released floor of Thrower's task defaults, pinned: log σ held on the floor as it falls (`pin_log_std`, `results/calibrated/thrower-floor-pinned.toml`)",
    "thrower-5m-floor-release-constlr": "the released floor with PPO's learning rate held at 3e-4 (`anneal_lr` false, `results/calibrated/thrower-floor-release-constlr.toml`)",
    "thrower-5m-floor-release-successes": "the released floor with demonstrations without the expert's misses (`results/calibrated/thrower-floor-release-successes.toml`)",
    "thrower-5m-sigma4.5": "policy σ starting at 4.5 instead of the default 1",
    "thrower-5m-sigma4.5-enoise": "σ starting at 4.5, the expert's actions given the agent's noise in D (`expert_noise` 1)",
    "thrower-5m-sigma4.5-enoise-floor": "as the one above, with the policy's log σ held at or above 0.5 (`min_log_std`)",
    "thrower-5m-sigma4.5-enoise-floor-release": "as the one above, the floor released over the second half of the run (`min_log_std_release` 0.5, to −1)",
    "thrower-5m-sigma4.5-enoise-floor-success": "the held floor's config with the agent's successful episodes joining D's demonstrations (`success_share` 0.5)",
}
ORDER = list(LABELS)
tables = [here / "paper-table.md"] + sorted(
    here.glob("*/paper-table.md"),
    key=lambda p: (budget_of(p), ORDER.index(p.parent.name) + 1 if p.parent.name in LABELS else 0),
)
blocks = []
for path in tables:
    table = path.read_text()
    budget = re.search(r"Budget (\d+) env steps", table)
    steps = f"{int(budget.group(1)) / 1e6:g}M" if budget else "?"
    label = LABELS.get(path.parent.name)
    where = "" if path.parent == here else f" (`{path.parent.relative_to(root)}/`{'; ' + label if label else ''})"
    for m in re.finditer(r"^## (\w+)\n(.*?)(?=^## |\Z)", table, re.S | re.M):
        task, body = m.group(1), m.group(2)
        score = re.search(r"### Score\n\n(.*?)\n\n", body, re.S)
        if score:
            blocks.append(f"**{task}, {steps} steps**{where}\n\n{score.group(1).strip()}")
readme = root / "README.md"
text = readme.read_text()
start, end = "<!-- calibrated-table -->\n", "<!-- /calibrated-table -->"
i, j = text.index(start) + len(start), text.index(end)
readme.write_text(text[:i] + "\n\n".join(blocks) + "\n" + text[j:])
print(f"README: {len(blocks)} task tables from {len(tables)} grids")
