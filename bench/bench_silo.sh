#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Rod silo side-by-side with LIGGGHTS (bench/silo/README.md): 3000 rods of 11
# spheres poured into a 36 mm square silo (18 mm outlet), settled, then a timed discharge of
# STEPS steps in each code from its own settled fill. Alternates, REPEATS times: LIGGGHTS 1 rank,
# rodem 1 thread, rodem 2 threads, LIGGGHTS 2 ranks (if mpirun exists). Writes
# results/bench/silo.csv, silo_cpu.csv, silo_physics.csv and silo.md, and prints the table.
#
#   bench/bench_silo.sh                          # ~10 min on 2 idle cores + the build (fills ~6 min, reused later)
#   STEPS=5000 REPEATS=5 bench/bench_silo.sh
#   RODS=6000 bench/bench_silo.sh                # taller bed; the fill gets longer
# Environment: REPEATS (3), STEPS (2000), RODS (3000), FILL_STEPS (24000 at 3000 rods, more for
# more rods), BUILD (build-bench), FRESH_FILL (0: reuse a fill made with the same inputs;
# 1: always refill), NICE (5: niceness of every run; the machine is shared), LIGGGHTS_E (0.5:
# the restitution given to LIGGGHTS; 0.4363 gives it rodem's Hertz damping constant, see README),
# YIELD (0: each code's default waiting; 1: waits bounded for a shared machine, where unbounded
# spinning makes 2-way runs several times slower than 1-way ones: rodem's waiting threads spin
# at most GOMP_SPINCOUNT (30000, about 2 ms here) and then sleep, LIGGGHTS's ranks poll with
# --mca mpi_yield_when_idle 1; SPINCOUNT=0 makes rodem's threads sleep at once, which costs
# 40-80 us of CPU per wait on this VM, several per step),
# FILL_THREADS (1: rodem's threads for the untimed fill; 2 is faster on an idle machine only).
# rodem runs with --allow-unstable (LIGGGHTS's dt, 5e-6 s, is 0.084 of the stiffest compound
# contact's duration, just above rodem's Hertz limit of 0.08) and --fixed-threads (the counts
# compared are the ones named; bench/bench_threads.sh times the run-time team sizing).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
REPEATS=${REPEATS:-3}
STEPS=${STEPS:-2000}
RODS=${RODS:-3000}
BUILD=${BUILD:-build-bench}
FRESH_FILL=${FRESH_FILL:-0}
NICE=${NICE:-5}
LIGGGHTS_E=${LIGGGHTS_E:-0.5}
YIELD=${YIELD:-0}
FILL_THREADS=${FILL_THREADS:-1}
DT=5e-6
# Pour rate 60 000 rods/s (the fill in both codes): pouring takes RODS/60000 s; then 0.07 s to
# fall and settle. The insertion region (70 mm tall) starts above the bed: 25 mm for 3000 rods.
read -r FILL_DEFAULT POUR_STOP ZINS < <(python3 -c "
r = $RODS
stop = r / 60000.0
print(round((stop + 0.07) / $DT), repr(stop), repr(0.025 * max(1.0, r / 3000.0)))")
FILL_STEPS=${FILL_STEPS:-$FILL_DEFAULT}
SPHERES=$((RODS * 11))
out=results/bench
mkdir -p "$out"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
tmp_time="$tmp/time.txt"
run_nice() { nice -n "$NICE" "$@"; }
# The whole process's wall and CPU seconds (set-up included) of each timed run, to show how much
# the machine was shared: a 1-thread run with CPU << wall waited for a core.
timed=()
[ -x /usr/bin/time ] && timed=(/usr/bin/time -f "%e %U %S" -o "$tmp_time")

# 1. Tools (idempotent).
need=()
command -v liggghts >/dev/null || need+=(liggghts)
command -v mpirun >/dev/null || need+=(openmpi-bin)
if ((${#need[@]})); then
  sudo_=""; [ "$(id -u)" -ne 0 ] && sudo_=sudo
  $sudo_ apt-get install -y "${need[@]}"
fi
mpi=()
if command -v mpirun >/dev/null; then
  mpi=(mpirun -np 2 --bind-to none)
  [ "$(id -u)" -eq 0 ] && mpi+=(--allow-run-as-root)
  "${mpi[@]}" true >/dev/null 2>&1 || mpi+=(--oversubscribe)
  "${mpi[@]}" true >/dev/null 2>&1 || { echo "bench_silo: mpirun -np 2 does not work; LIGGGHTS 2 ranks skipped"; mpi=(); }
  [ "$YIELD" = 1 ] && ((${#mpi[@]})) && mpi+=(--mca mpi_yield_when_idle 1)
fi
rodem_env=()
SPINCOUNT=${SPINCOUNT:-30000}
[ "$YIELD" = 1 ] && rodem_env=(-u OMP_WAIT_POLICY GOMP_SPINCOUNT="$SPINCOUNT")

# 2. Build rodem (Release, at most 2 jobs).
cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=Release -DRODEM_BUILD_PERF=ON >/dev/null
run_nice cmake --build "$BUILD" -j2 --target rodem >/dev/null
rodem="$root/$BUILD/rodem"

# 3. Inputs. Fills are kept in results/bench/silo_fill/KEY, KEY = hash of the inputs that shape
# them (not of the rodem binary: a settled state is a settled state; a checkpoint the binary no
# longer reads is refilled).
scene="$root/bench/silo/silo.toml"
rate=$(python3 -c "print(repr($RODS / $POUR_STOP))")
zlo=$(python3 -c "print(repr($ZINS + 0.0035))"); zhi=$(python3 -c "print(repr($ZINS + 0.0665))")
fill_t=$(python3 -c "print(repr($FILL_STEPS * $DT))")
end_t=$(python3 -c "print(repr(($FILL_STEPS + $STEPS) * $DT))")
sets=(--set "source.0.rate=$rate" --set "source.0.stop=$POUR_STOP"
      --set "source.0.region_min=[-0.0145, -0.0145, $zlo]" --set "source.0.region_max=[0.0145, 0.0145, $zhi]"
      --set "wall.8.remove_at=$fill_t")
key=$(cat bench/silo/silo.toml bench/silo/in.silo bench/silo/make_silo.py | sha1sum | cut -c1-10)-r$RODS-f$FILL_STEPS-e$LIGGGHTS_E
fill="$out/silo_fill/$key"
lg="$fill/liggghts"
mkdir -p "$lg"
python3 bench/silo/make_silo.py "$lg"
cp bench/silo/in.silo "$lg/in.silo"
lvars=(-var rods "$RODS" -var fillsteps "$FILL_STEPS" -var zins "$ZINS" -var e "$LIGGGHTS_E" -var restart silo.restart)

# 4. Fills (not timed here; each code's own pour of the same protocol).
ckpt="$fill/rodem/checkpoints/$(python3 -c "print(f't_{$fill_t:011.6f}.ckpt')")"
rodem_fill() {
  echo "bench_silo: rodem fill, $FILL_STEPS steps ($RODS rods)"
  rm -rf "$fill/rodem"
  env "${rodem_env[@]}" nice -n "$NICE" "$rodem" run "$scene" --out "$fill/rodem" --quiet --threads "$FILL_THREADS" --allow-unstable "${sets[@]}" \
    --set "simulation.duration=$fill_t" --set "output.checkpoint_every=$fill_t"
  echo "$FILL_THREADS" > "$fill/rodem/fill_threads"  # (the fill's timing below names it)
}
if [ "$FRESH_FILL" = 1 ] || [ ! -f "$ckpt" ]; then rodem_fill; fi
if [ "$FRESH_FILL" = 1 ] || [ ! -f "$lg/silo.restart" ]; then
  echo "bench_silo: LIGGGHTS fill, $FILL_STEPS steps ($RODS rods)"
  rm -f "$lg/silo.restart"
  (cd "$lg" && OMP_NUM_THREADS=1 run_nice liggghts -in in.silo -var phase fill "${lvars[@]}" \
     -log fill.log -screen /dev/null >/dev/null)
  [ -f "$lg/silo.restart" ] || { echo "bench_silo: LIGGGHTS fill failed, see $lg/fill.log"; exit 1; }
fi
lg_inserted=$(grep -o 'a total of [0-9]* particle templates' "$lg/fill.log" | tail -1 | awk '{print $4}')
rodem_inserted=$(sed -n 's/.*"inserted": \([0-9]*\).*/\1/p' "$fill/rodem/summary.json")
echo "bench_silo: fills in $fill: LIGGGHTS poured $lg_inserted rods, rodem $rodem_inserted"

# 5. Timed discharges, alternating.
csv_tmp="$tmp/silo.csv"
echo "repeat,code,threads_or_ranks,rods,spheres,steps,loop_s,sphere_steps_per_s" > "$csv_tmp"
cpu_tmp="$tmp/silo_cpu.csv"
echo "repeat,code,threads_or_ranks,process_wall_s,process_cpu_s" > "$cpu_tmp"
note_cpu() {  # code n
  [ -s "$tmp_time" ] || return 0
  read -r w u s < "$tmp_time"
  python3 -c "print('$rep,$1,$2,$w,' + repr(round($u + $s, 2)))" >> "$cpu_tmp"
  rm -f "$tmp_time"
}
run_rodem() {  # threads -> appends a row
  local th=$1 d="$tmp/rodem$1"
  rm -rf "$d"
  if ! env "${rodem_env[@]}" nice -n "$NICE" "${timed[@]}" "$rodem" run "$scene" --out "$d" --quiet --threads "$th" --fixed-threads --restart "$ckpt" --allow-unstable "${sets[@]}" \
      --set "simulation.duration=$end_t" --set "output.checkpoint_every=0" 2> "$tmp/rodem.err"; then
    cat "$tmp/rodem.err"; return 1
  fi
  python3 - "$d/summary.json" "$th" <<PY >> "$csv_tmp"
import json, sys
s = json.load(open(sys.argv[1]))
steps = s["steps"] - $FILL_STEPS
print(f"$rep,rodem,{sys.argv[2]},$RODS,$SPHERES,{steps},{s['wall_seconds']:.6f},{$SPHERES * steps / s['wall_seconds']:.6g}")
PY
  note_cpu rodem "$th"
}
run_liggghts() {  # ranks -> appends a row
  local np=$1 launch=()
  [ "$np" -eq 2 ] && launch=("${mpi[@]}")
  (cd "$lg" && OMP_NUM_THREADS=1 run_nice "${timed[@]}" "${launch[@]}" liggghts -in in.silo -var phase discharge "${lvars[@]}" \
     -var steps "$STEPS" -var px "$np" -log "$tmp/lg$np.log" -screen /dev/null >/dev/null)
  read -r loop steps atoms < <(python3 bench/silo/silo_report.py loop "$tmp/lg$np.log")
  python3 -c "print(f'$rep,liggghts,$np,$RODS,$SPHERES,$steps,$loop,{$SPHERES * $steps / $loop:.6g}')" >> "$csv_tmp"
  note_cpu liggghts "$np"
}
for rep in $(seq 1 "$REPEATS"); do
  for who in liggghts1 rodem1 rodem2 liggghts2; do
    case $who in
      rodem*) run_rodem "${who#rodem}" || { echo "bench_silo: rodem restart failed; refill with FRESH_FILL=1"; exit 1; } ;;
      liggghts1) run_liggghts 1 ;;
      liggghts2) ((${#mpi[@]})) || continue; run_liggghts 2 ;;
    esac
    echo "silo repeat $rep $who: $(tail -1 "$csv_tmp")"
  done
done
mv "$csv_tmp" "$out/silo.csv.tmp" && mv "$out/silo.csv.tmp" "$out/silo.csv"
mv "$cpu_tmp" "$out/silo_cpu.csv.tmp" && mv "$out/silo_cpu.csv.tmp" "$out/silo_cpu.csv"

# 6. Same work? Sphere statistics at the start and the end of the timed discharge.
phys="$tmp/silo_physics.csv"
echo "code,when,step,spheres,spheres_below_bottom,mean_z_mm,max_z_mm,rms_speed" > "$phys"
echo "rodem,start,$FILL_STEPS,$(python3 bench/silo/silo_report.py rodem-stats "$fill/rodem/final_state.csv" 11 0.0005)" >> "$phys"
echo "liggghts,start,$FILL_STEPS,$(python3 bench/silo/silo_report.py liggghts-stats "$tmp/lg1.log" first)" >> "$phys"
echo "rodem,end,$((FILL_STEPS + STEPS)),$(python3 bench/silo/silo_report.py rodem-stats "$tmp/rodem1/final_state.csv" 11 0.0005)" >> "$phys"
echo "liggghts,end,$((FILL_STEPS + STEPS)),$(python3 bench/silo/silo_report.py liggghts-stats "$tmp/lg1.log" last)" >> "$phys"
mv "$phys" "$out/silo_physics.csv.tmp" && mv "$out/silo_physics.csv.tmp" "$out/silo_physics.csv"
cp "$tmp/lg1.log" "$fill/discharge_liggghts1.log"

# 7. Summary.
waits=spinning; [ "$YIELD" = 1 ] && waits="rodem spins at most GOMP_SPINCOUNT=$SPINCOUNT then sleeps, LIGGGHTS ranks yield when idle"
SILO_WAITS="$waits (YIELD=$YIELD)" python3 bench/silo/silo_report.py summary "$out/silo.csv" "$out/silo_physics.csv" "$out/silo.md" "$out/silo_cpu.csv"
# The fills' own cost, from their logs (made by the binaries of their time: FRESH_FILL=1 redoes them).
read -r r_fill_s r_fill_builds < <(python3 -c "import json; s = json.load(open('$fill/rodem/summary.json')); print(round(s['wall_seconds'], 1), s['neighbor_builds'])")
r_fill_threads=$(cat "$fill/rodem/fill_threads" 2>/dev/null || echo "an unrecorded number of")
read -r l_fill_s l_fill_builds < <(awk '/^Loop time of/ {t += $4} /^Neighbor list builds/ {b += $5} END {print t, b}' "$lg/fill.log")
{ cat "$out/silo.md"
  echo
  echo "Fills ($FILL_STEPS steps, pouring $RODS rods during the first $(python3 -c "print(round($POUR_STOP / $DT))")): rodem $r_fill_s s and $r_fill_builds neighbour builds at $r_fill_threads thread(s); LIGGGHTS $l_fill_s s (loop times) and $l_fill_builds builds at 1 rank. Fills are cached in results/bench/silo_fill/ and timed when they were made (FRESH_FILL=1 redoes both)."
} > "$out/silo.md.tmp" && mv "$out/silo.md.tmp" "$out/silo.md"
