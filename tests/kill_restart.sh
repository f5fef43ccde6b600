#!/usr/bin/env bash
# A run killed with SIGKILL at a random moment leaves every output file complete or absent (only
# temporary files may be partial), and --restart from its last checkpoint reproduces the
# uninterrupted run's outputs byte for byte: every file, bodies.csv and the checkpoints included
# (summary.json but for its wall time and peak memory, its records of the thread team and the
# force pass's paths since the start of this process, its count of neighbour builds, which a
# restart counts afresh, and the checkpoint it restarted from), and no temporary file
# is left. Usage: kill_restart.sh RODEM SOURCE_DIR
set -euo pipefail
rodem=$1
src=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
args=(run "$src/data/hopper_2d.toml" --quiet --scale 0.25 --set simulation.duration=1.0
      --set output.checkpoint_every=0.05 --set output.vtk_every=0.05 --set output.every=2000
      --set output.snapshots=[0.2,0.9])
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
  case "$f" in *.tmp.* | *.partial) continue ;; esac
  case "$f" in
    *.csv) [ "$(tail -c1 "$f" | od -An -c | tr -d ' ')" = '\n' ] || { echo "truncated: $f"; bad=1; } ;;
    *.vtp | *.pvd) tail -c 40 "$f" | grep -q '</VTKFile>' || { echo "truncated: $f"; bad=1; } ;;
  esac
done < <(find "$work/killed" -type f -print0)
[ "$bad" = 0 ] || exit 1
last=$(ls "$work/killed/checkpoints"/*.ckpt | sort | tail -n 1)
echo "restarting from $(basename "$last")"
"$rodem" "${args[@]}" --out "$work/killed" --restart "$last"
# The same files, byte for byte; no temporary left.
(cd "$work/full" && find . -type f | sort) > "$work/full.list"
(cd "$work/killed" && find . -type f | sort) > "$work/killed.list"
diff "$work/full.list" "$work/killed.list"
while read -r f; do
  case "$f" in
    ./summary.json)
      cmp <(grep -v -e wall_seconds -e peak_memory_bytes -e restarted_from -e '"team"' -e '"path"' -e neighbor_builds "$work/full/$f") \
          <(grep -v -e wall_seconds -e peak_memory_bytes -e restarted_from -e '"team"' -e '"path"' -e neighbor_builds "$work/killed/$f") ;;
    *) cmp "$work/full/$f" "$work/killed/$f" ;;
  esac
done < "$work/full.list"
echo "restart after SIGKILL: all $(wc -l < "$work/full.list") files identical to the uninterrupted run's"
