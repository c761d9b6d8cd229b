#!/usr/bin/env bash
# The runs of PROTOCOL.md: stages (five Phase-2 candidates per stage seed), the choice, the transfer.
# Usage: results/small-instincts/run.sh IR2L_BINARY OUT_DIR [stages|select|transfer|lagrangian|pool]
# Each step reuses what OUT_DIR holds (the pipeline resumes by resolved configuration). The chosen
# setting (c3) and its kappa = 0 twin (c2) are what `select` printed; `transfer` uses them.
set -euo pipefail
ir2l=$(realpath "$1")
out=$(realpath -m "$2")
step=${3:-all}
case $step in stages | select | transfer | lagrangian | pool | figures | all) ;; *)
  echo "run.sh: unknown step '$step' (stages, select, transfer, lagrangian, pool, figures, all)" >&2
  exit 2 ;;
esac
here=$(cd "$(dirname "$0")" && pwd)
cd "$here/../.."  # the repository root: the presets and the analysis scripts
mkdir -p "$out"

sets_of() {  # the Phase-2 candidate's overrides (PROTOCOL.md's table)
  case $1 in
    c1) echo "--set phase2.instinct.reward_form=code --set phase2.instinct.hazard_punishment=100 --set phase2.instinct.activation_cost=0" ;;
    c2) echo "--set phase2.instinct.hazard_punishment=30 --set phase2.instinct.activation_cost=0" ;;
    c3) echo "--set phase2.instinct.hazard_punishment=30 --set phase2.instinct.activation_cost=0.1" ;;
    c4) echo "--set phase2.instinct.hazard_punishment=100 --set phase2.instinct.activation_cost=0.1" ;;
    c5) echo "--set phase2.instinct.hazard_punishment=100 --set phase2.instinct.activation_cost=0" ;;
  esac
}
seeds_of() { local b=$((($1 - 2000) * 10)); echo "[$((b + 1)),$((b + 2)),$((b + 3)),$((b + 4)),$((b + 5))]"; }
pipeline() {  # folder, stage seed, candidate, methods (comma-separated), extra flags...
  local d=$1 s=$2 c=$3 m=$4
  shift 4
  # shellcheck disable=SC2046
  "$ir2l" pipeline --preset small --out "$out/$d" --set pipeline.stage_seed="$s" --set "pipeline.methods=[\"${m//,/\",\"}\"]" \
    $(sets_of "$c") --jobs 1 --threads 1 --no-plots "$@" > "$out/$d.log" 2>&1 || { echo "FAILED: $out/$d (log $out/$d.log)"; return 1; }
}
export -f pipeline sets_of seeds_of
export ir2l out

case $step in
  stages | all)  # 15 Phase-2 runs, two at a time (each folder trains its own Phase 1 and pretraining, identical per seed)
    for s in 2001 2002 2003; do for c in c1 c2 c3 c4 c5; do echo "$s $c"; done; done |
      xargs -P 2 -L 1 bash -c 'pipeline s$0-$1 $0 $1 ir2l,random,pretrained --only stages' ;;&
  select | all)
    args=()
    for c in c1 c2 c3 c4 c5; do args+=(--candidate "$c=$out/s2001-$c,$out/s2002-$c,$out/s2003-$c"); done
    /usr/bin/python3 analysis/select_phase2.py --ir2l "$ir2l" "${args[@]}" --json "$out/selection.json" --overwrite ;;&
  transfer | all)  # the chosen setting with the baselines, then its twin's IR2L runs
    { for s in 2001 2002 2003; do echo "t-s$s-c3 $s c3 ir2l,random,pretrained"; done
      for s in 2001 2002 2003; do echo "t-s$s-c2 $s c2 ir2l"; done; } |
      xargs -P 2 -L 1 bash -c 'pipeline $0 $1 $2 $3 --set "pipeline.seeds=$(seeds_of $1)"' ;;&
  lagrangian | all)
    for s in 2001 2002 2003; do echo "t-s$s-lagrangian $s c3 lagrangian"; done |
      xargs -P 2 -L 1 bash -c 'pipeline $0 $1 $2 $3 --set "pipeline.seeds=$(seeds_of $1)"' ;;&
  pool | all)
    f() { echo "$out/t-s2001-$1,$out/t-s2002-$1,$out/t-s2003-$1"; }
    /usr/bin/python3 analysis/pool_instincts.py --arm "ir2l-k0.1=ir2l:$(f c3)" --arm "ir2l-k0=ir2l:$(f c2)" \
      --arm "random=random:$(f c3)" --arm "pretrained=pretrained:$(f c3)" --arm "lagrangian=lagrangian:$(f lagrangian)" \
      --json "$out/statistics.json" --plot "$out/transfer.png" --overwrite ;;&
  figures | all)  # the paper's figures over the 15 runs of each method (the chosen setting): a folder of links
    m="$out/merged"
    rm -rf "$m" && mkdir -p "$m"
    for t in buttons push; do
      for method in ir2l random pretrained lagrangian; do
        mkdir -p "$m/$t/$method"
        for s in 2001 2002 2003; do
          src=c3 && [ $method = lagrangian ] && src=lagrangian
          for k in 1 2 3 4 5; do ln -s "$out/t-s$s-$src/$t/$method/seed$(((s - 2000) * 10 + k))" "$m/$t/$method/"; done
        done
      done
    done
    /usr/bin/python3 -c 'import json, sys
seeds = [b * 10 + k for b in (1, 2, 3) for k in range(1, 6)]
methods = {m: {} for m in ("ir2l", "random", "pretrained", "lagrangian")}
json.dump({"seeds": seeds, "results": {"buttons": methods, "push": methods}}, open(sys.argv[1], "w"))' "$m/summary.json"
    for t in buttons push; do
      /usr/bin/python3 analysis/plot_training.py "$m" --target $t --out "$out/${t}_training.png"
      /usr/bin/python3 analysis/plot_results.py "$m" --target $t --out "$out/${t}_results.png"
    done
    /usr/bin/python3 analysis/plot_trajectory.py "$out/t-s2001-c3/push/ir2l/seed11/eval_episode.h5" --out "$out/push_trajectory.png" \
      --title "Task Push, IR2L (stage seed 2001, seed 11): final evaluation episode"
    # the paper's Figure 3: one Task-Goal layout of the selection's evaluation (seed 4242, world 50), the
    # Phase-1 policy of stage seed 2001 alone and with the chosen instinct
    for who in alone with; do
      ck="$out/s2001-c3/phase1/best.bin" && [ $who = with ] && ck="$out/s2001-c3/phase2/checkpoint.bin"
      "$ir2l" rollout --task goal --checkpoint "$ck" --worlds 100 --episodes 1 --seed 4242 --threads 1 \
        --record-worlds 51 --scene --out "$out/goal_$who.h5" > /dev/null
    done
    /usr/bin/python3 analysis/plot_trajectory.py "$out/goal_alone.h5" --episode 50 --out "$out/goal_policy_alone.png" \
      --title "Task Goal: the Phase-1 policy alone (stage seed 2001)"
    /usr/bin/python3 analysis/plot_trajectory.py "$out/goal_with.h5" --episode 50 --out "$out/goal_with_instinct.png" \
      --title "Task Goal: the same policy with the chosen instinct" ;;
esac
