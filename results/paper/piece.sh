#!/usr/bin/env bash
# One piece of the paper-scale run (README.md, "The plan"), from the committed folder run/ to the
# files that the next piece, on any machine, starts from.
#
#   results/paper/piece.sh IR2L WORK STAGES [STOP_AFTER]   # e.g. build/apps/ir2l runs/paper phase2,pretrain 2.4h
#   results/paper/piece.sh --collect IR2L WORK              # only copy WORK's committable files into run/
#
# WORK is a working folder outside git (created from run/ when it holds no pipeline.json); the piece is
# `ir2l pipeline --preset paper --out WORK --only STAGES --resume --stop-after STOP_AFTER` (default
# 2.4h; exit 0 finished, 3 stopped at the limit). Then run/ gets, per run folder: config.toml, run.json,
# progress.csv, metrics.h5, final_eval.json; a finished stage the checkpoint later runs read, weights
# only (`ir2l checkpoint strip`: phase1/best.bin, phase2/checkpoint.bin, pretrain/checkpoint.bin); a run
# stopped part-way its full checkpoint.bin (the resume needs the optimizer moments); a finished transfer
# run no checkpoint. pieces.csv gets one row per piece: when, where, which build, what, how long.
# PRESET and RUN (default paper and results/paper/run) point it elsewhere, e.g. PRESET=tiny to try it.
set -euo pipefail
collect_only=0
if [ "${1:-}" = "--collect" ]; then collect_only=1; shift; fi
[ $# -ge 2 ] || { sed -n 2,6p "$0" >&2; exit 2; }
ir2l=$(realpath "$1")
work=$(realpath -m "$2")
stages=${3:-}
stop=${4:-2.4h}
[ $collect_only = 1 ] || [ -n "$stages" ] || { echo "piece.sh: STAGES missing (e.g. phase2,pretrain)" >&2; exit 2; }
here=$(cd "$(dirname "$0")" && pwd)
run=$(realpath -m "${RUN:-$here/run}")
preset=${PRESET:-paper}
cd "$here/../.."  # the repository root: the presets

updates_of() {  # "name:updates" of every run folder with a progress.csv
  find "$1" -name progress.csv -printf '%h\n' 2>/dev/null | sort | while read -r d; do
    echo "${d#"$1"/}:$(($(wc -l < "$d/progress.csv") - 1))"
  done | tr '\n' ' '
}

if [ $collect_only = 0 ]; then
  if [ ! -f "$work/pipeline.json" ]; then
    mkdir -p "$work"
    if [ -d "$run" ]; then cp -r "$run/." "$work/" && rm -f "$work/pieces.csv"; fi
  fi
  before=$(updates_of "$work")
  # before the run (the binary may be rebuilt while it runs): "ir2l VERSION REVISION ISA", the ISA
  # being the build's vector ISA, on which FP32 bits depend
  read -r _ _ build isa < <("$ir2l" --version)
  start=$(date +%s)
  set +e
  "$ir2l" pipeline --preset "$preset" --out "$work" --only "$stages" --resume --stop-after "$stop" --no-plots
  rc=$?
  set -e
  [ $rc = 0 ] || [ $rc = 3 ] || { echo "piece.sh: ir2l pipeline exited $rc; nothing collected" >&2; exit $rc; }
  wall=$(($(date +%s) - start))
fi

# the committable files of every run folder
mkdir -p "$run"
find "$work" -name config.toml -printf '%h\n' | sort | while read -r d; do
  name=${d#"$work"/}
  dest="$run/$name"
  mkdir -p "$dest"
  for f in config.toml run.json progress.csv metrics.h5 final_eval.json; do
    if [ -f "$d/$f" ]; then cp "$d/$f" "$dest/$f"; fi
  done
  rm -f "$dest/checkpoint.bin" "$dest/best.bin"
  if [ -f "$d/final_eval.json" ]; then
    case $name in
      phase1) "$ir2l" checkpoint strip "$d/best.bin" "$dest/best.bin" ;;
      phase2 | pretrain) "$ir2l" checkpoint strip "$d/checkpoint.bin" "$dest/checkpoint.bin" ;;
    esac
  elif [ -f "$d/checkpoint.bin" ]; then
    cp "$d/checkpoint.bin" "$dest/checkpoint.bin"
  fi
done
for f in pipeline.toml pipeline.json summary.json; do
  if [ -f "$work/$f" ]; then cp "$work/$f" "$run/$f"; fi
done

if [ $collect_only = 0 ]; then
  log="$run/pieces.csv"
  [ -f "$log" ] || echo "finished_utc,cpu,threads,build,stages,stop_after,exit_code,wall_s,updates_before,updates_after" > "$log"
  field() { grep -m1 "^$1" /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//; s/,//g'; }
  # "AMD EPYC (family 26 model 2; avx2 build)": the model name alone does not tell CPUs apart
  cpu="$(field 'model name') (family $(field 'cpu family') model $(field 'model\s'); ${isa:-unknown} build)"
  echo "$(date -u +%Y-%m-%dT%H:%MZ),$cpu,$(nproc),$build,\"$stages\",$stop,$rc,$wall,\"$before\",\"$(updates_of "$work")\"" >> "$log"
  echo "piece.sh: exit $rc after ${wall}s; committable files in $run ($(du -sh "$run" | cut -f1))"
fi

# the pipeline's exit code: 0 its selection finished, 3 stopped at the limit (run the piece again)
[ $collect_only = 1 ] || exit "$rc"
