#!/usr/bin/env bash
# A run killed with SIGKILL at a random moment leaves every output file complete or absent (only
# temporary files may be partial), and --restart from its last checkpoint reproduces the
# uninterrupted run's final state bit for bit (issue 5). Usage: kill_restart.sh RODEM SOURCE_DIR
set -euo pipefail
rodem=$1
src=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
args=(run "$src/data/hopper_2d.toml" --quiet --scale 0.25 --set simulation.duration=1.0
      --set output.checkpoint_every=0.05 --set output.vtk_every=0.05)
t0=$(date +%s.%N)
"$rodem" "${args[@]}" --out "$work/full"
t1=$(date +%s.%N)
"$rodem" "${args[@]}" --out "$work/killed" &
pid=$!
# A random moment between 30 % and 80 % of the uninterrupted run's wall time.
delay=$(python3 -c "import random; print(round(random.uniform(0.3, 0.8) * ($t1 - $t0), 2))")
sleep "$delay"
kill -KILL "$pid" 2> /dev/null || { echo "run ended before the kill at ${delay} s: rerun with a larger scene"; exit 1; }
wait "$pid" 2> /dev/null || true
echo "killed after ${delay} s"
# Every file under its final name is whole.
bad=0
while IFS= read -r -d '' f; do
  case "$f" in *.tmp.*) continue ;; esac
  case "$f" in
    *.csv) [ "$(tail -c1 "$f" | od -An -c | tr -d ' ')" = '\n' ] || { echo "truncated: $f"; bad=1; } ;;
    *.vtp | *.pvd) tail -c 40 "$f" | grep -q '</VTKFile>' || { echo "truncated: $f"; bad=1; } ;;
  esac
done < <(find "$work/killed" -type f -print0)
[ "$bad" = 0 ] || exit 1
last=$(ls "$work/killed/checkpoints"/*.ckpt | sort | tail -n 1)
echo "restarting from $(basename "$last")"
"$rodem" "${args[@]}" --out "$work/killed" --restart "$last"
cmp "$work/full/final_state.csv" "$work/killed/final_state.csv"
cmp "$work/full/discharge.csv" "$work/killed/discharge.csv"
echo "restart after SIGKILL: final_state.csv and discharge.csv identical to the uninterrupted run"
