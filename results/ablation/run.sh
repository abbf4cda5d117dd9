#!/usr/bin/env bash
# The discriminator-calibration ablation (issue 12): short runs of two cases, Thrower GAIL
# with 15 trajectories and Striker TRGAIL with 10, under each variant of the discriminator's
# settings. Resumable: a run whose summary.json exists is skipped, a partial one is redone.
#
#   results/ablation/run.sh [VARIANT ...]     (default: every variant, in the order below)
#   STEPS=1000000 SEEDS="0 1" TRGAIL=target/release/trgail CASES="striker trgail 10" results/ablation/run.sh
#   OUT=results/ablation/runs-3m STEPS=3000000 CASES="thrower gail 15;thrower trgail 15" results/ablation/run.sh mean-gp10-ent
#
# Then `python3 results/ablation/table.py [OUT]` prints the table (README, "Calibrating D").
set -euo pipefail
cd "$(dirname "$0")/../.."
bin=${TRGAIL:-target/release/trgail}
steps=${STEPS:-1000000}
seeds=${SEEDS:-"0 1"}
out=${OUT:-results/ablation/runs}

# name|flags ({task} is replaced by the case's task)
variants=(
  "base|"
  "gp10|--grad-penalty 10"
  "sampled|--demos data/demos/{task}-sampled.mcap"
  "sampled-gp10|--demos data/demos/{task}-sampled.mcap --grad-penalty 10"
  "sampled-gp10-ent|--demos data/demos/{task}-sampled.mcap --grad-penalty 10 --disc-entropy 0.001"
  "sampled-gp10-2steps|--demos data/demos/{task}-sampled.mcap --grad-penalty 10 --disc-steps-per-update 2"
  "sampled-gp10-anneal|--demos data/demos/{task}-sampled.mcap --grad-penalty 10 --disc-anneal-lr true"
  "sampled-gp10-ls|--demos data/demos/{task}-sampled.mcap --grad-penalty 10 --disc-label-smoothing 0.1"
  "gp10-ent|--grad-penalty 10 --disc-entropy 0.001"
  "gp10-ent-ls|--grad-penalty 10 --disc-entropy 0.001 --disc-label-smoothing 0.1"
  "sampled-gp10-ent-ls|--demos data/demos/{task}-sampled.mcap --grad-penalty 10 --disc-entropy 0.001 --disc-label-smoothing 0.1"
  "gp1-ent|--grad-penalty 1 --disc-entropy 0.001"
  "gp10-ent-wil1|--grad-penalty 10 --disc-entropy 0.001 --w-il 1"
  "gp10-ent-nlog1md|--grad-penalty 10 --disc-entropy 0.001 --psi neg-log-1m-d"
  "gp10-ent-logit|--grad-penalty 10 --disc-entropy 0.001 --psi logit"
  "mean-gp10-ent|--demo-set mean --grad-penalty 10 --disc-entropy 0.001"
  "sampled-gp1-ent|--demo-set sampled --grad-penalty 1 --disc-entropy 0.001"
  "sampled-gp0-ent|--demo-set sampled --grad-penalty 0 --disc-entropy 0.001"
  "demo-starts-100|--demo-starts 1"
  "demo-starts-50|--demo-starts 0.5"
  "successes|--demos data/demos/{task}-sampled-successes.mcap"
  "quiet50|--demos data/demos/{task}-sampled-std0.5.mcap"
  "quiet25|--demos data/demos/{task}-sampled-std0.25.mcap"
  # The discriminator regime of the paper authors' public code (akinose/trgail on machina): no
  # gradient penalty or entropy bonus, 300 D steps of 32 rows per 50,000 env steps (25 of 32
  # per 4,096-step update here), a policy entropy bonus of 0.001 and, for the GAIL case, its
  # reward -log(1 - D) (the code's TRGAIL uses log D).
  "paper-d|--grad-penalty 0 --disc-entropy 0 --disc-batch 32 --disc-steps-per-update 25 --psi neg-log-1m-d --ent-coef 0.001"
  # The default with 4x the D steps per PPO update (D keeps closer pace with the policy).
  "d32steps|--disc-steps-per-update 32"
  # The default with D's agent rows drawn from the last 8,192 (two updates) instead of 50,000.
  "replay8k|--disc-agent-replay 8192"
  # The default with the policy's log σ starting at -1 (σ ≈ 0.37) instead of 0, as the paper
  # authors' code: under GAIL the policy's σ stays near 0.8-1 for 5M steps on Thrower.
  "logstd-1|--init-log-std -1"
  # D of the observation alone (imitation from observation): the expert's action noise is
  # invisible to D, which must tell the sides apart by the states they reach (the ball's
  # flight to the goal on Thrower). With the default sampled demos, and with the mean-action
  # ones (no noise in the expert's states either).
  "obs-only|--disc-inputs obs"
  "obs-only-mean|--demo-set mean --disc-inputs obs"
  # The policy's learning rate held at 3e-4 instead of annealed to 0 over the budget: in a
  # 20M-step Thrower GAIL run the policy's entropy only started to fall while the rate was
  # still high, where a 5M run has annealed it to a fifth by 4M.
  "const-lr|--anneal-lr false"
  # A wider discriminator: what GAIL must reward on Thrower is the aim, a relation between the
  # goal's position in the observation and the action, which a 64-64 D under a gradient
  # penalty of 10 may be too smooth to represent (it stays near chance, accuracy ~0.6 on
  # agent rows). The paper authors' code uses 100-100.
  "d256|--disc-hidden 256,256"
  "d256-const-lr|--disc-hidden 256,256 --anneal-lr false"
  # The other way: every sharper D tried on Thrower GAIL (penalty 1 or 0, 4x the D steps, a
  # wider D) scored below the default's penalty of 10, so a stronger penalty, a flatter D.
  "gp50|--grad-penalty 50"
  # The policy's pace: 4x the samples per PPO update (16,384: minibatches of 512, the same 10
  # epochs x 32), so 4x fewer policy and D steps per env step; the paper authors' code takes
  # ~80x fewer policy steps per sample than our default.
  "batch16k|--steps-per-update 16384"
  # The policy's start and rate once more: log σ -0.5 (σ ≈ 0.61, the sampled expert's own
  # noise is ~0.6-0.7 per joint; -1 explored too little), and a 3x learning rate held
  # constant (a constant 3e-4 helped GAIL on Thrower by 14.5 points at 5M).
  "logstd-0.5|--init-log-std -0.5"
  "lr1e3-const|--lr 0.001 --anneal-lr false"
  # TRGAIL from scratch on Thrower keeps its entropy at 4-7 nats through 5M steps while its
  # training success still climbs, and plateaus at ~75 % hits by 20M where a BC start reaches
  # 99 %: the policy's capacity (the paper authors' 200-100 against our 64-64) and their
  # longer credit assignment (gamma 0.995, GAE lambda 0.97).
  "policy256|--config results/ablation/policy256.toml"
  "gamma995|--config results/ablation/gamma995.toml"
  # Striker's TRGAIL cells with 10 and 15 trajectories sit under the paper where their
  # demonstrations include misses (the 8th and 10th of 15): a third of the default's weight on
  # the imitation term, so the task reward decides more of what the policy keeps.
  "wil0.03|--w-il 0.03"
  # The mean-action demonstrations (86.5 on Thrower, the closest to the paper's 87; the sampled
  # set scores 75.1 with two misses) with the task reward beside D; under GAIL alone they
  # scored 21.2 against the sampled set's 32.7 at 3M (one seed).
  "mean-demos|--demo-set mean"
  # Every from-scratch Thrower policy misses the far corner of the goal square (x > 0.675, y > 0.6:
  # 0-3 of 28 hits for the 20M runs, where a BC start hits 28 of 28), and there the BC-started
  # policy's first torques are ~2x the from-scratch one's (elbow 8.3-8.8 against 4.8): the far
  # throws sit 6-9 sigma away at the default sigma of 1, a tenth of Thrower's +-10/+-15 torque range
  # (a half and a third of Pusher's and Striker's). So the policy starts wider: sigma e^1 = 2.7, and
  # e^1.5 = 4.5 (SB3's "normalize the action space" puts sigma 1 at the full range).
  "logstd1|--init-log-std 1"
  "logstd1.5|--init-log-std 1.5"
  # At sigma 4.5 half the runs found the far throws and half failed where D told the agent's wide
  # noise from the demonstrations' narrow one (mean D on agent rows 0.003-0.08) and its reward
  # narrowed the policy first. Here the expert rows get the agent's own noise as D trains
  # (--disc-expert-noise 1: sigma read off the agent's log-probabilities), so D must judge where
  # the actions are centred, not how spread they are.
  "logstd1.5-enoise|--init-log-std 1.5 --disc-expert-noise 1"
  "enoise|--disc-expert-noise 1"
  # The floor on log sigma (0.5) without the matched expert noise: which of the two lifted the
  # 10- and 15-trajectory Thrower cells, and whether GAIL, which the matched noise left at 0,
  # finds the far throws when only the policy's early narrowing is stopped.
  "logstd1.5-floor|--init-log-std 1.5 --min-log-std 0.5"
  # Striker's TRGAIL runs still climb at the 3M budget (the last updates' training score 43-65,
  # success 0.7-0.97): the policy's pace. Twice the learning rate (still annealed), and half the
  # samples per PPO update (2,048: twice the updates, minibatches of 64).
  "lr6e-4|--lr 0.0006"
  "batch2k|--steps-per-update 2048"
  # The far throws once more, at the default sigma: Thrower's joints low-pass the torques
  # (armature 0.75 over damping 1, a time constant of 15 control steps), so white noise of
  # sigma 1 moves a joint by 0.19 sigma (velocity sd) where noise that keeps its sign for a
  # while moves it by 0.63 sigma (rho 0.9) or 0.76 sigma (rho 0.95): the reach of a white sigma
  # of 3.4-4.1, which found the far corner, without the wide per-step sigma D told apart.
  "noise0.9|--noise-correlation 0.9"
  "noise0.95|--noise-correlation 0.95"
  # Under rho 0.95 the policy narrowed at once (entropy 10 -> -14 nats by 2.5M, sigma ~0.03:
  # coherent noise costs more return per unit of sigma, so PPO shrinks sigma until the reach is
  # less than white noise's): the floor holds sigma at 1 for the first half, then lowers it to
  # e^-1 by the end, so the coherent reach stays while the far throws are to be found.
  "noise0.95-floor|--noise-correlation 0.95 --min-log-std 0 --min-log-std-release 0.5 --min-log-std-end -1"
  # The control: the same floor with white noise.
  "floor0-release|--min-log-std 0 --min-log-std-release 0.5 --min-log-std-end -1"
)
# task algo trajectories (CASES="striker trgail 10;thrower gail 15" picks some)
IFS=';' read -r -a cases <<<"${CASES:-thrower gail 15;striker trgail 10}"

wanted=("$@")
for seed in $seeds; do
  for v in "${variants[@]}"; do
    name=${v%%|*}
    flags=${v#*|}
    if ((${#wanted[@]})) && [[ ! " ${wanted[*]} " =~ " $name " ]]; then continue; fi
    for c in "${cases[@]}"; do
      read -r task algo k <<<"$c"
      dir=$out/$name/$task-$algo-${k}traj-seed$seed
      [[ -f $dir/summary.json ]] && continue
      rm -rf "$dir"
      mkdir -p "$(dirname "$dir")"
      echo "$(date -u +%H:%M:%S) $name $task $algo $k traj seed $seed"
      # shellcheck disable=SC2086
      "$bin" train --task "$task" --algo "$algo" --trajectories "$k" --seed "$seed" \
        --steps "$steps" --no-progress --no-record --run-dir "$dir" ${flags//\{task\}/$task} \
        >"$dir.log" 2>&1 || { echo "failed: see $dir.log"; continue; }
      mv "$dir.log" "$dir/train.log"
      # Keep what the table and a re-score need: config, metrics, curve, summary, best policy.
      rm -rf "$dir/checkpoints/latest" "$dir/checkpoints/final.safetensors" "$dir/disc"
    done
  done
done
