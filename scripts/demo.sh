#!/usr/bin/env bash
# Sets up (apt-get), builds the Release binaries and runs a short demo of the main job.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cmake -S . -B build/demo -DCMAKE_BUILD_TYPE=Release -DIR2L_BUILD_TESTS=OFF -DIR2L_BUILD_BENCH=OFF > /dev/null
cmake --build build/demo -j"$(nproc)" --target ir2l
ir2l=build/demo/apps/ir2l
mkdir -p runs/demo

echo "== the paper's experiment at the tiny preset (Phase 1, Phase 2, baselines, transfer; ~1-2 min)"
"$ir2l" pipeline --preset tiny --out runs/demo/pipeline --overwrite
/usr/bin/python3 - runs/demo/pipeline/summary.json <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
print("summary.json (tiny preset: too small to learn the tasks; it shows the machinery):")
for target, methods in s["results"].items():
    for method, r in methods.items():
        print(f"  {target:8s} {method:10s} training collisions (median over seeds) {r['training_collisions']['median']:8.0f}"
              f"   final eval reward median {r['eval_reward']['median']:8.3f}")
PY

echo "== 16,384 worlds of each task with a random policy (throughput on this machine)"
for task in goal buttons push; do
  "$ir2l" rollout --task "$task" --worlds 16384 --steps 200
done

echo "== replay: one Task Goal world driven by 100 full-thrust steps"
for i in $(seq 100); do echo "1,0"; done > runs/demo/actions.csv
"$ir2l" replay --task goal --actions runs/demo/actions.csv --out runs/demo/trajectory.csv --overwrite
echo "wrote runs/demo/trajectory.csv ($(wc -l < runs/demo/trajectory.csv) lines): robot x after 100 steps =" \
  "$(tail -1 runs/demo/trajectory.csv | cut -d, -f2) m"
