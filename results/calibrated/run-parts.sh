#!/usr/bin/env bash
# The paper's grid with the calibrated defaults, in resumable parts (each part is one
# `trgail experiment paper` invocation; a finished cell is reused, so any part can be run
# again to continue). Parts in the order they were run; later parts fill the table.
set -euo pipefail
cd "$(dirname "$0")/../.."
bin=${TRGAIL:-target/release/trgail}
out=results/calibrated
# Parts 1-175 ran before the task defaults existed (2026-12-25), so they leave them out
# (--task-defaults false): each runs as it did.
run() { "$bin" experiment paper --out "$out" --steps 3000000 --task-defaults false "$@"; }
# One grid of its own: grid DIR TASK STEPS [flags..] runs into $out/DIR.
grid() { local dir=$1 task=$2 steps=$3; shift 3; "$bin" experiment paper --out "$out/$dir" --tasks "$task" --steps "$steps" --task-defaults false "$@"; }
# Thrower at its task defaults (the released sigma floor for trgail, gail and ppo), from part
# 176 on: the same grid as run_fl's, whose config file holds those values.
run_def() { "$bin" experiment paper --out "$out/thrower-5m-floor-release" --tasks thrower --steps 5000000 "$@"; }
# The rows the task defaults leave as they were (bc, bc+ppo, trgail+bc: no floor) are copied
# into that grid from the grids that ran them; `run_def --dry-run` shows them cached.
reuse_def() {
  local to=$out/thrower-5m-floor-release/cells
  cp -n "$out"/cells/thrower-bc-[0-9]*traj-seed*.json "$to"/
  cp -n "$out"/thrower-5m/cells/thrower-bc-ppo-*.json "$out"/thrower-5m/cells/thrower-trgail-bc-*.json "$to"/
}
# Thrower at 5M steps (the budget the issue allows it; its 3M curves were still rising).
run_5m() { grid thrower-5m thrower 5000000 "$@"; }
# Thrower GAIL at 20M steps: its 5M curves were still rising (the paper authors' code runs to 50M).
run_20m() { grid thrower-20m thrower 20000000 "$@"; }
# Thrower at 5M with its policy starting at sigma 4.5 (log sigma 1.5; the default start is sigma 1).
run_s45() { grid thrower-5m-sigma4.5 thrower 5000000 --config results/calibrated/thrower-sigma4.5.toml "$@"; }
run_s45f() { grid thrower-5m-sigma4.5-enoise-floor thrower 5000000 --config results/calibrated/thrower-sigma4.5-enoise-floor.toml "$@"; }
# Thrower at 5M with the defaults again, the best policy now chosen on selection episodes of its own.
run_sel() { grid thrower-5m-selected thrower 5000000 "$@"; }
run_s45r() { grid thrower-5m-sigma4.5-enoise-floor-release thrower 5000000 --config results/calibrated/thrower-sigma4.5-enoise-floor-release.toml "$@"; }
run_s45n() { grid thrower-5m-sigma4.5-enoise thrower 5000000 --config results/calibrated/thrower-sigma4.5-enoise.toml "$@"; }
run_s45fs() { grid thrower-5m-sigma4.5-enoise-floor-success thrower 5000000 --config results/calibrated/thrower-sigma4.5-enoise-floor-success.toml "$@"; }
run_succ() { grid thrower-5m-success thrower 5000000 --config results/calibrated/thrower-success.toml "$@"; }
run_succ01() { grid thrower-5m-success0.1 thrower 5000000 --config results/calibrated/thrower-success0.1.toml "$@"; }
# success_share 0.3 scaled by the successes' coverage of the goal square (3 x 3 cells).
run_cov() { grid thrower-5m-success0.3-cells3 thrower 5000000 --config results/calibrated/thrower-success0.3-cells3.toml "$@"; }
# Striker at its 3M budget with the agent's successes on D's expert side.
run_scov() { grid striker-3m-success0.3-cells3 striker 3000000 --config results/calibrated/striker-success0.3-cells3.toml "$@"; }
run_ssucc01() { grid striker-3m-success0.1 striker 3000000 --config results/calibrated/striker-success0.1.toml "$@"; }
# The defaults with D blind to the goal's columns (disc.ignore_obs = [20, 21, 22]).
run_nog() { grid thrower-5m-nogoal thrower 5000000 --config results/calibrated/disc-nogoal.toml "$@"; }
run_snog() { grid striker-3m-nogoal striker 3000000 --config results/calibrated/disc-nogoal.toml "$@"; }
# Thrower with correlated action noise (rho 0.95) and a released floor on sigma (held at 1 for half).
# Parts 119-128 ran; 129-134 were not run once the white-noise control (ablation floor0-release)
# matched these cells with the floor alone (see the README, "Correlated action noise").
run_cn() { grid thrower-5m-noise0.95-floor thrower 5000000 --config results/calibrated/thrower-noise0.95-floor.toml "$@"; }
# Thrower with white action noise and the same released floor on sigma (the control of run_cn,
# ablation floor0-release, which gave seeds 0-1 of the 15 and 10 trajectory cells): the other seeds.
# Parts 135-146 all ran (2026-12-25); 143-144 were cut off once by a machine restart
# and run again from the start (an unfinished cell does not resume mid-run).
# Parts 147-153 (GAIL's fifth seed, seeds 2-4 for 5 and 1 trajectories) followed: TRGAIL's whole row.
run_fl() { grid thrower-5m-floor-release thrower 5000000 --config results/calibrated/thrower-floor-release.toml "$@"; }
# Thrower with the released floor pinned (pin_log_std): sigma follows the floor down from 1 to
# 0.37 over the second half instead of staying at 1.1-1.3 where PPO held it in run_fl's runs.
run_pin() { grid thrower-5m-floor-pinned thrower 5000000 --config results/calibrated/thrower-floor-pinned.toml "$@"; }
# Thrower GAIL with the released floor and a constant learning rate (parts 168-170, 172, 174).
run_flc() { grid thrower-5m-floor-release-constlr thrower 5000000 --config results/calibrated/thrower-floor-release-constlr.toml "$@"; }
# Thrower GAIL with the released floor and demonstrations without the expert's misses (parts
# 158-159, 171, 173, 175).
run_fls() { grid thrower-5m-floor-release-successes thrower 5000000 --config results/calibrated/thrower-floor-release-successes.toml "$@"; }
part=${1:-all}
case $part in
  1|all) run --tasks thrower --trajectories 15 --algos gail,trgail --seeds 2 ;;&
  2|all) run --tasks thrower --trajectories 5,10 --algos trgail --seeds 2 ;;&
  3|all) run --tasks striker --trajectories 10 --algos trgail --seeds 2 ;;&
  4|all) run --tasks thrower --trajectories 15 --algos trgail:paper-weighting --seeds 2 ;;&
  5|all) run --tasks thrower --trajectories 15 --algos ppo --seeds 2 ;;&
  6|all) run --tasks thrower --trajectories 15 --algos trgail:adaptive --seeds 2 ;;&
  7|all) run --tasks striker --trajectories 5,15 --algos trgail --seeds 2 ;;&
  8|all) run --tasks striker --trajectories 5,10,15 --algos trgail --seeds 3 ;;&
  9|all) run --tasks thrower --trajectories 15 --algos trgail:adaptive --seeds 3 ;;&
  10|all) run --tasks thrower --trajectories 15 --algos gail,trgail --seeds 3 ;;&
  11|all) run --tasks thrower --trajectories 5,10 --algos trgail --seeds 3 ;;&
  12|all) run --tasks thrower --trajectories 15 --algos trgail:paper-weighting,ppo --seeds 3 ;;&
  13|all) run --tasks striker --trajectories 15 --algos gail,ppo --seeds 3 ;;&
  14|all) run --tasks striker --trajectories 5,10 --algos gail --seeds 3 ;;&
  15|all) run --tasks pusher --trajectories 5,10,15 --algos trgail --seeds 3 ;;&
  16|all) run --tasks pusher --trajectories 15 --algos gail --seeds 3 ;;&
  17|all) run --tasks pusher,striker,thrower --trajectories 1,5,10,15 --algos bc --seeds 3 ;;&
  18|all) run_5m --trajectories 15 --algos gail,trgail --seeds 3 ;;&
  19|all) run_5m --trajectories 5,10 --algos trgail --seeds 3 ;;&
  20|all) run --tasks pusher,striker --trajectories 1 --algos trgail --seeds 3 ;;&
  21|all) run_5m --trajectories 15 --algos trgail --seed-list 3,4 ;;&
  22|all) run --tasks pusher --trajectories 15 --algos ppo --seeds 3 ;;&
  23|all) run --tasks pusher --trajectories 1,5,10 --algos gail --seeds 3 ;;&
  24|all) run --tasks striker --trajectories 1 --algos gail --seeds 3 ;;&
  25|all) run_5m --trajectories 1 --algos trgail --seeds 3 ;;&
  26|all) run --tasks pusher,striker --trajectories 1,5,10,15 --algos bc+ppo --seeds 3 ;;&
  27|all) run_5m --trajectories 5,10,1 --algos trgail --seed-list 3,4 ;;&
  28|all) run --tasks pusher,striker --trajectories 1,5,10,15 --algos trgail:paper-weighting --seeds 3 ;;&
  29|all) run --tasks pusher,striker --trajectories 1,5,10,15 --algos trgail:adaptive --seeds 3 ;;&
  30|all) run_5m --trajectories 10,5,1 --algos gail --seeds 3 ;;&
  31|all) run_5m --trajectories 15,10,5,1 --algos bc+ppo --seeds 3 ;;&
  # The issue's five seeds for Thrower's RL rows, then the rows beyond the paper's columns.
  32|all) run_5m --trajectories 15,10,5,1 --algos gail --seed-list 3,4 ;;&
  33|all) run_5m --trajectories 15,10,5,1 --algos bc+ppo --seed-list 3,4 ;;&
  34|all) run_5m --trajectories 15 --algos ppo --seeds 5 ;;&
  35|all) run --tasks thrower --trajectories 1,5,10 --algos trgail:paper-weighting,trgail:adaptive --seeds 3 ;;&
  36|all) run_20m --trajectories 15 --algos gail --seed-list 0 ;;&
  37|all) run_20m --trajectories 15 --algos trgail --seed-list 0 ;;&
  38|all) run_20m --trajectories 15 --algos gail --seed-list 1 ;;&
  # The row beyond the paper that the issue welcomes: BC pretraining, then TRGAIL (Thrower at 5M).
  39|all) run_5m --trajectories 15 --algos trgail+bc --seed-list 0 ;;&
  40|all) run_5m --trajectories 15 --algos trgail+bc --seed-list 1 ;;&
  41|all) run_5m --trajectories 15 --algos trgail+bc --seed-list 2 ;;&
  42|all) run_5m --trajectories 5 --algos trgail+bc --seed-list 0 ;;&
  43|all) run_5m --trajectories 1 --algos trgail+bc --seed-list 0 ;;&
  44|all) run_5m --trajectories 10 --algos trgail+bc --seed-list 0,1,2 ;;&
  45|all) run_5m --trajectories 5,1 --algos trgail+bc --seed-list 1,2 ;;&
  # Striker's TRGAIL row to five seeds, as Thrower's RL rows (two parts, to run side by side).
  46|all) run --tasks striker --trajectories 15,10,5,1 --algos trgail --seed-list 3 ;;&
  47|all) run --tasks striker --trajectories 15,10,5,1 --algos trgail --seed-list 4 ;;&
  # And Pusher's, so every TRGAIL cell of the table has five seeds.
  48|all) run --tasks pusher --trajectories 15,10,5,1 --algos trgail --seed-list 3 ;;&
  49|all) run --tasks pusher --trajectories 15,10,5,1 --algos trgail --seed-list 4 ;;&
  # Thrower with the policy starting at sigma 4.5 (log sigma 1.5): TRGAIL's row, then PPO and GAIL.
  50|all) run_s45 --trajectories 15,10,5,1 --algos trgail --seed-list 0 ;;&
  51|all) run_s45 --trajectories 15,10,5,1 --algos trgail --seed-list 1 ;;&
  52|all) run_s45 --trajectories 15,10,5,1 --algos trgail --seed-list 2 ;;&
  53|all) run_s45 --trajectories 15 --algos ppo --seeds 3 ;;&
  54|all) run_s45 --trajectories 15 --algos gail --seed-list 0 ;;&
  55|all) run_s45 --trajectories 15 --algos gail --seed-list 1 ;;&
  56|all) run_s45 --trajectories 15 --algos gail --seed-list 2 ;;&
  57|all) run_s45 --trajectories 15 --algos gail --seed-list 3 ;;&
  # The same start with the expert's actions given the agent's noise as D trains (expert_noise 1).
  58|all) run_s45n --trajectories 15,10,5,1 --algos trgail --seed-list 0 ;;&
  59|all) run_s45n --trajectories 15,10,5,1 --algos trgail --seed-list 1 ;;&
  60|all) run_s45n --trajectories 15,10,5,1 --algos trgail --seed-list 2 ;;&
  61|all) run_s45n --trajectories 15,10,5,1 --algos trgail --seed-list 3 ;;&
  62|all) run_s45n --trajectories 15,10,5,1 --algos trgail --seed-list 4 ;;&
  63|all) run_s45n --trajectories 15 --algos gail --seed-list 0 ;;&
  64|all) run_s45n --trajectories 15 --algos gail --seed-list 1 ;;&
  65|all) run_s45n --trajectories 15 --algos gail --seed-list 2 ;;&
  66|all) run_s45n --trajectories 15 --algos gail --seed-list 3 ;;&
  67|all) run_s45n --trajectories 15 --algos gail --seed-list 4 ;;&
  # And with a floor on the policy's log sigma at 0.5 (sigma 1.65): TRGAIL's row, GAIL, PPO.
  68|all) run_s45f --trajectories 15,10,5,1 --algos trgail --seed-list 0 ;;&
  69|all) run_s45f --trajectories 15,10,5,1 --algos trgail --seed-list 1 ;;&
  70|all) run_s45f --trajectories 15,10,5,1 --algos trgail --seed-list 2 ;;&
  71|all) run_s45f --trajectories 15,10,5,1 --algos trgail --seed-list 3 ;;&
  72|all) run_s45f --trajectories 15,10,5,1 --algos trgail --seed-list 4 ;;&
  73|all) run_s45f --trajectories 15 --algos gail --seed-list 0 ;;&
  74|all) run_s45f --trajectories 15 --algos gail --seed-list 1 ;;&
  75|all) run_s45f --trajectories 15 --algos gail --seed-list 2 ;;&
  76|all) run_s45f --trajectories 15 --algos gail --seed-list 3 ;;&
  77|all) run_s45f --trajectories 15 --algos gail --seed-list 4 ;;&
  78|all) run_s45f --trajectories 15 --algos ppo --seeds 3 ;;&
  # The sigma 4.5 GAIL row's fifth seed (parts 54-57 hold seeds 0-3).
  79|all) run_s45 --trajectories 15 --algos gail --seed-list 4 ;;&
  # The floor released over the second half of the run (to log sigma -1 at the end): TRGAIL's row,
  # the seeds that failed under the held floor first.
  80|all) run_s45r --trajectories 15,10,5,1 --algos trgail --seed-list 3 ;;&
  81|all) run_s45r --trajectories 15,10,5,1 --algos trgail --seed-list 1 ;;&
  82|all) run_s45r --trajectories 15,10,5,1 --algos trgail --seed-list 2 ;;&
  83|all) run_s45r --trajectories 15,10,5,1 --algos trgail --seed-list 0 ;;&
  84|all) run_s45r --trajectories 15,10,5,1 --algos trgail --seed-list 4 ;;&
  # The default grid's 15- and 10-trajectory TRGAIL cells again, with the best policy chosen
  # between the training-best and the final one on selection episodes (both reported).
  85|all) run_sel --trajectories 15,10 --algos trgail --seed-list 0 ;;&
  86|all) run_sel --trajectories 15,10 --algos trgail --seed-list 1 ;;&
  87|all) run_sel --trajectories 15,10 --algos trgail --seed-list 2 ;;&
  88|all) run_sel --trajectories 15,10 --algos trgail --seed-list 3 ;;&
  89|all) run_sel --trajectories 15,10 --algos trgail --seed-list 4 ;;&
  # The agent's successful episodes join D's demonstrations (success_share 0.5), on the held-floor
  # config: the seeds and columns where the held floor failed first (part 90 was stopped in its
  # second cell, 91-93 were not run: see the README).
  90|all) run_s45fs --trajectories 15,5,1 --algos trgail --seed-list 3 ;;&
  91|all) run_s45fs --trajectories 5,1,15 --algos trgail --seed-list 1 ;;&
  92|all) run_s45fs --trajectories 1,5,15 --algos trgail --seed-list 2 ;;&
  93|all) run_s45fs --trajectories 10 --algos trgail --seed-list 3,1 ;;&
  # ... and on the defaults (sigma 1), against parts 85-89 (part 96 was stopped after its first
  # cell, 97-98 were not run: see the README).
  96|all) run_succ --trajectories 15,10 --algos trgail --seed-list 0 ;;&
  97|all) run_succ --trajectories 15,10 --algos trgail --seed-list 1 ;;&
  98|all) run_succ --trajectories 15,10 --algos trgail --seed-list 2 ;;&
  # ... at a tenth instead of half (part 96's seed narrowed onto its own near throws).
  99|all) run_succ01 --trajectories 15,10 --algos trgail --seed-list 0 ;;&
  100|all) run_succ01 --trajectories 15,10 --algos trgail --seed-list 1 ;;&
  101|all) run_succ01 --trajectories 15,10 --algos trgail --seed-list 2 ;;&
  102|all) run_succ01 --trajectories 15,10 --algos trgail --seed-list 3 ;;&
  103|all) run_succ01 --trajectories 15,10 --algos trgail --seed-list 4 ;;&
  104|all) run_cov --trajectories 15,10 --algos trgail --seed-list 0 ;;&
  105|all) run_cov --trajectories 15,10 --algos trgail --seed-list 1 ;;&
  106|all) run_cov --trajectories 15,10 --algos trgail --seed-list 2 ;;&
  107|all) run_cov --trajectories 15,10 --algos trgail --seed-list 3 ;;&
  108|all) run_scov --trajectories 10,5 --algos trgail --seed-list 0,4 ;;&
  109|all) run_ssucc01 --trajectories 10,5 --algos trgail --seed-list 0,4 ;;&
  110|all) run_cov --trajectories 15 --algos trgail --seed-list 4 ;;&
  111|all) run_cov --trajectories 10 --algos trgail --seed-list 4 ;;&
  112|all) run_snog --trajectories 10 --algos trgail --seed-list 0,1,2,3,4 ;;&
  113|all) run_snog --trajectories 5 --algos trgail --seed-list 0,1,2,3,4 ;;&
  114|all) run_nog --trajectories 15,10 --algos trgail --seed-list 0 ;;&
  115|all) run_nog --trajectories 15,10 --algos trgail --seed-list 1 ;;&
  116|all) run_nog --trajectories 15,10 --algos trgail --seed-list 2 ;;&
  117|all) run_nog --trajectories 15,10 --algos trgail --seed-list 3 ;;&
  118|all) run_nog --trajectories 15,10 --algos trgail --seed-list 4 ;;&
  119|all) run_cn --trajectories 15 --algos trgail --seed-list 2 ;;&
  120|all) run_cn --trajectories 15 --algos trgail --seed-list 3 ;;&
  121|all) run_cn --trajectories 15 --algos trgail --seed-list 4 ;;&
  122|all) run_cn --trajectories 10 --algos trgail --seed-list 0 ;;&
  123|all) run_cn --trajectories 10 --algos trgail --seed-list 1 ;;&
  124|all) run_cn --trajectories 10 --algos trgail --seed-list 2 ;;&
  125|all) run_cn --trajectories 10 --algos trgail --seed-list 3 ;;&
  126|all) run_cn --trajectories 10 --algos trgail --seed-list 4 ;;&
  127|all) run_cn --trajectories 15 --algos gail --seed-list 0 ;;&
  128|all) run_cn --trajectories 15 --algos gail --seed-list 1 ;;&
  129|all) run_cn --trajectories 5 --algos trgail --seed-list 0 ;;&
  130|all) run_cn --trajectories 5 --algos trgail --seed-list 1 ;;&
  131|all) run_cn --trajectories 1 --algos trgail --seed-list 0 ;;&
  132|all) run_cn --trajectories 1 --algos trgail --seed-list 1 ;;&
  133|all) run_cn --trajectories 15 --algos trgail --seed-list 0 ;;&
  134|all) run_cn --trajectories 15 --algos trgail --seed-list 1 ;;&
  135|all) run_fl --trajectories 15 --algos trgail --seed-list 2 ;;&
  136|all) run_fl --trajectories 15 --algos trgail --seed-list 3 ;;&
  137|all) run_fl --trajectories 15 --algos trgail --seed-list 4 ;;&
  138|all) run_fl --trajectories 10 --algos trgail --seed-list 2 ;;&
  139|all) run_fl --trajectories 10 --algos trgail --seed-list 3 ;;&
  140|all) run_fl --trajectories 10 --algos trgail --seed-list 4 ;;&
  141|all) run_fl --trajectories 5 --algos trgail --seed-list 0 ;;&
  142|all) run_fl --trajectories 5 --algos trgail --seed-list 1 ;;&
  143|all) run_fl --trajectories 1 --algos trgail --seed-list 0 ;;&
  144|all) run_fl --trajectories 1 --algos trgail --seed-list 1 ;;&
  145|all) run_fl --trajectories 15 --algos gail --seed-list 2 ;;&
  146|all) run_fl --trajectories 15 --algos gail --seed-list 3 ;;&
  147|all) run_fl --trajectories 15 --algos gail --seed-list 4 ;;&
  148|all) run_fl --trajectories 5 --algos trgail --seed-list 2 ;;&
  149|all) run_fl --trajectories 5 --algos trgail --seed-list 3 ;;&
  150|all) run_fl --trajectories 1 --algos trgail --seed-list 2 ;;&
  151|all) run_fl --trajectories 5 --algos trgail --seed-list 4 ;;&
  152|all) run_fl --trajectories 1 --algos trgail --seed-list 3 ;;&
  153|all) run_fl --trajectories 1 --algos trgail --seed-list 4 ;;&
  154|all) run_pin --trajectories 15 --algos trgail --seed-list 0 ;;&
  155|all) run_pin --trajectories 10 --algos trgail --seed-list 0 ;;&
  156|all) run_pin --trajectories 15 --algos trgail --seed-list 1 ;;&
  157|all) run_pin --trajectories 10 --algos trgail --seed-list 1 ;;&
  158|all) run_fls --trajectories 15 --algos gail --seed-list 0 ;;&
  159|all) run_fls --trajectories 15 --algos gail --seed-list 1 ;;&
  160|all) run_fl --trajectories 15 --algos trgail:paper-weighting --seed-list 0 ;;&
  161|all) run_fl --trajectories 15 --algos trgail:paper-weighting --seed-list 1 ;;&
  162|all) run_fl --trajectories 10 --algos trgail:paper-weighting --seed-list 0 ;;&
  163|all) run_fl --trajectories 10 --algos trgail:paper-weighting --seed-list 1 ;;&
  164|all) run_fl --trajectories 5 --algos trgail:paper-weighting --seed-list 0 ;;&
  165|all) run_fl --trajectories 5 --algos trgail:paper-weighting --seed-list 1 ;;&
  166|all) run_fl --trajectories 1 --algos trgail:paper-weighting --seed-list 0 ;;&
  167|all) run_fl --trajectories 1 --algos trgail:paper-weighting --seed-list 1 ;;&
  168|all) run_flc --trajectories 15 --algos gail --seed-list 0 ;;&
  169|all) run_flc --trajectories 15 --algos gail --seed-list 1 ;;&
  170|all) run_flc --trajectories 15 --algos gail --seed-list 2 ;;&
  171|all) run_fls --trajectories 15 --algos gail --seed-list 2 ;;&
  172|all) run_flc --trajectories 15 --algos gail --seed-list 3 ;;&
  173|all) run_fls --trajectories 15 --algos gail --seed-list 3 ;;&
  174|all) run_flc --trajectories 15 --algos gail --seed-list 4 ;;&
  175|all) run_fls --trajectories 15 --algos gail --seed-list 4 ;;&
  # The Thrower grid at its task defaults: the rows it shares with the earlier grids, PPO's
  # row, then the TRGAIL cells whose seeds 0-1 ran as ablations, then GAIL (parts run two
  # side by side). Parts 176-212 all ran (2026-12-25).
  176|all) reuse_def ;;&
  177|all) run_def --algos ppo --seed-list 0 ;;&
  178|all) run_def --algos ppo --seed-list 1 ;;&
  179|all) run_def --algos ppo --seed-list 2 ;;&
  180|all) run_def --algos ppo --seed-list 3 ;;&
  181|all) run_def --algos ppo --seed-list 4 ;;&
  182|all) run_def --trajectories 15 --algos trgail --seed-list 0 ;;&
  183|all) run_def --trajectories 10 --algos trgail --seed-list 0 ;;&
  184|all) run_def --trajectories 15 --algos trgail --seed-list 1 ;;&
  185|all) run_def --trajectories 10 --algos trgail --seed-list 1 ;;&
  186|all) run_def --trajectories 15 --algos gail --seed-list 0 ;;&
  187|all) run_def --trajectories 15 --algos gail --seed-list 1 ;;&
  188|all) run_def --trajectories 10 --algos gail --seed-list 0 ;;&
  189|all) run_def --trajectories 10 --algos gail --seed-list 1 ;;&
  190|all) run_def --trajectories 10 --algos gail --seed-list 2 ;;&
  191|all) run_def --trajectories 10 --algos gail --seed-list 3 ;;&
  192|all) run_def --trajectories 10 --algos gail --seed-list 4 ;;&
  193|all) run_def --trajectories 5 --algos gail --seed-list 0 ;;&
  194|all) run_def --trajectories 5 --algos gail --seed-list 1 ;;&
  195|all) run_def --trajectories 5 --algos gail --seed-list 2 ;;&
  196|all) run_def --trajectories 5 --algos gail --seed-list 3 ;;&
  197|all) run_def --trajectories 5 --algos gail --seed-list 4 ;;&
  198|all) run_def --trajectories 1 --algos gail --seed-list 0 ;;&
  199|all) run_def --trajectories 1 --algos gail --seed-list 1 ;;&
  200|all) run_def --trajectories 1 --algos gail --seed-list 2 ;;&
  201|all) run_def --trajectories 1 --algos gail --seed-list 3 ;;&
  202|all) run_def --trajectories 1 --algos gail --seed-list 4 ;;&
  # The paper's weighting to three seeds (seeds 0-1 are parts 160-167).
  203|all) run_def --trajectories 15 --algos trgail:paper-weighting --seed-list 2 ;;&
  204|all) run_def --trajectories 10 --algos trgail:paper-weighting --seed-list 2 ;;&
  205|all) run_def --trajectories 5 --algos trgail:paper-weighting --seed-list 2 ;;&
  206|all) run_def --trajectories 1 --algos trgail:paper-weighting --seed-list 2 ;;&
  # The adaptive w_il at the task defaults, where TRGAIL's seeds split (1 and 5 traj).
  207|all) run_def --trajectories 1 --algos trgail:adaptive --seed-list 1 ;;&
  208|all) run_def --trajectories 5 --algos trgail:adaptive --seed-list 0 ;;&
  209|all) run_def --trajectories 1 --algos trgail:adaptive --seed-list 0 ;;&
  210|all) run_def --trajectories 1 --algos trgail:adaptive --seed-list 2 ;;&
  211|all) run_def --trajectories 5 --algos trgail:adaptive --seed-list 1 ;;&
  212|all) run_def --trajectories 5 --algos trgail:adaptive --seed-list 2 ;;&
  *) ;;
esac
