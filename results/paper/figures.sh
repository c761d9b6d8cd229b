#!/usr/bin/env bash
# The paper-scale figures from the committed folder run/ (README.md), as far as its finished runs go:
#
#   results/paper/figures.sh IR2L [OUT]   # e.g. build/rel/apps/ir2l; OUT defaults to results/paper
#
# Always: OUT/stages.png (the stages' learning curves), OUT/progress.txt and .json (every run's
# updates, time per update and figures in windows of updates: analysis/progress_summary.py) and
# OUT/cost.txt and .json (what is left and its hours at the measured speed: pipeline_cost.py). Once
# Phase 2 is finished: the paper's Figure 3 in figures, OUT/phase2_effect.json and .txt
# (analysis/instinct_effect.py: Phase 1's best policy alone against the same policy with the
# instinct, 100 deterministic Task-Goal episodes of layout seed 4242, exact Wilcoxon signed-rank
# tests), and drawn, OUT/goal_policy_alone.png and OUT/goal_with_instinct.png (world 50 of the same
# layouts, fixed beforehand, not picked). Once a transfer run has started: OUT/<target>_training.png,
# its training curves as far as they go (analysis/plot_training.py --in-progress); once one has
# finished: OUT/<target>_results.png, the final results of the finished runs (plot_results.py
# --in-progress), OUT/statistics.txt and .json, IR²L against each baseline over the finished
# runs' seeds (analysis/compare_methods.py), and OUT/<target>_<baseline>_episodes.txt and .json,
# seed 1's final IR²L policy against the baseline's on the same 50 layouts (compare_final_evals.py).
# Files it writes are replaced; nothing else is touched.
# RUN (default results/paper/run) points it elsewhere; PHASE2=keep keeps the Phase-2 files (the
# 4 minutes of episodes) where they exist, e.g. after a piece that did not touch Phase 2.
set -euo pipefail
[ $# -ge 1 ] || { sed -n 2,4p "$0" >&2; exit 2; }
ir2l=$(realpath "$1")
here=$(cd "$(dirname "$0")" && pwd)
run=$(realpath -m "${RUN:-$here/run}")
out=$(realpath -m "${2:-$here}")
py=/usr/bin/python3
[ -x "$ir2l" ] || { echo "figures.sh: $1: not an executable" >&2; exit 2; }
[ -f "$run/pipeline.json" ] || { echo "figures.sh: $run/pipeline.json: missing (not a pipeline folder)" >&2; exit 2; }
cd "$here/../.."  # the repository root: analysis/
run=$(realpath --relative-to=. "$run")  # the figures' files name it as from the repository root
mkdir -p "$out"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

$py analysis/plot_stages.py "$run" --out "$out/stages.png"
rel=$(realpath --relative-to=. "$out")  # the output files' recorded commands name it so too
$py analysis/progress_summary.py "$run" --json "$rel/progress.json" --overwrite > "$tmp/progress.txt"
$py analysis/pipeline_cost.py "$run" --json "$rel/cost.json" --overwrite > "$tmp/cost.txt"
mv "$tmp/progress.txt" "$tmp/cost.txt" "$out/"

if [ "${PHASE2:-}" = keep ] && [ -f "$out/phase2_effect.json" ]; then
  echo "figures.sh: PHASE2=keep: $out/phase2_effect.* and the Figure-3 PNGs kept as they are"
elif [ -f "$run/phase2/final_eval.json" ]; then
  $py analysis/instinct_effect.py --ir2l "$ir2l" --checkpoint "$run/phase2/checkpoint.bin" \
    --alone "$run/phase1/best.bin" --episodes 100 --seed 4242 --json "$rel/phase2_effect.json" --overwrite \
    > "$tmp/phase2_effect.txt"
  mv "$tmp/phase2_effect.txt" "$out/"
  for who in alone with; do
    ck="$run/phase1/best.bin" && [ $who = with ] && ck="$run/phase2/checkpoint.bin"
    "$ir2l" rollout --task goal --checkpoint "$ck" --worlds 100 --episodes 1 --seed 4242 \
      --record-worlds 51 --scene --out "$tmp/goal_$who.h5" > /dev/null
  done
  $py analysis/plot_trajectory.py "$tmp/goal_alone.h5" --episode 50 --out "$out/goal_policy_alone.png" \
    --title "Task Goal, paper scale: the Phase-1 policy alone"
  $py analysis/plot_trajectory.py "$tmp/goal_with.h5" --episode 50 --out "$out/goal_with_instinct.png" \
    --title "Task Goal, paper scale: the same policy with its Phase-2 instinct"
fi

if compgen -G "$run/*/ir2l/seed*/final_eval.json" > /dev/null; then
  $py analysis/compare_methods.py "$run" --json "$rel/statistics.json" --overwrite > "$tmp/statistics.txt"
  mv "$tmp/statistics.txt" "$out/"
fi
for target in buttons push; do
  if [ -d "$run/$target" ]; then
    $py analysis/plot_training.py "$run" --target "$target" --in-progress --out "$out/${target}_training.png"
  fi
  if compgen -G "$run/$target/*/seed*/final_eval.json" > /dev/null; then
    $py analysis/plot_results.py "$run" --target "$target" --in-progress --out "$out/${target}_results.png"
  fi
  for baseline in random pretrained lagrangian; do  # seed 1's final policies on the same layouts
    a=$run/$target/ir2l/seed1 b=$run/$target/$baseline/seed1
    if [ -f "$a/final_eval.json" ] && [ -f "$b/final_eval.json" ]; then
      $py analysis/compare_final_evals.py "$a" "$b" --json "$rel/${target}_${baseline}_episodes.json" --overwrite \
        > "$tmp/episodes.txt"
      mv "$tmp/episodes.txt" "$out/${target}_${baseline}_episodes.txt"
    fi
  done
done
