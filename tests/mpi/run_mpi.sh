#!/usr/bin/env bash
# A distributed run gives the serial run's bytes: final_state.csv of the frictional piles (2D, 3D)
# and the hoppers' discharge.csv, orientation.csv, final_state.csv, wall_forces.csv and
# contacts.csv, the sheared periodic boxes' files (contacts' VTK frames too), and periodic boxes
# with grown skins on 1, 2 and 3 processes (more than the cores: --oversubscribe), against the
# same binary run alone; their checkpoints are the same files, and continued on other numbers of
# processes end as the uninterrupted run; bad input under mpirun says one line, exits 2 on every
# process and writes nothing; a cut thinner than the contact reach is refused naming the process
# count the scene allows.
#   tests/mpi/run_mpi.sh RODEM MPIEXEC SOURCE_DIR WORK_DIR
set -euo pipefail
rodem=$1 mpiexec=$2 src=$3 work=$4
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
rm -rf "$work" && mkdir -p "$work"
fail() { echo "FAIL: $*" >&2; exit 1; }
for dim in 2 3; do
  scene=$src/tests/mpi/pile_${dim}d.toml
  "$rodem" run "$scene" --out "$work/serial_$dim" --quiet --threads 1 --set simulation.duration=0.12
  for np in 1 2 3; do
    threads=$(( np == 2 ? 2 : 1 ))  # (ranks x threads: the same bits)
    "$mpiexec" --oversubscribe -np $np "$rodem" run "$scene" --out "$work/np${np}_$dim" --quiet \
      --threads $threads --set simulation.duration=0.12
    cmp "$work/serial_$dim/final_state.csv" "$work/np${np}_$dim/final_state.csv" ||
      fail "${dim}D pile on $np processes differs from the serial run"
    echo "${dim}D pile, $np processes x $threads threads: final_state.csv byte-identical"
  done
done
# Hoppers: poured by a source, stats rows, (2D) the discharge through the sink, the forces on
# the walls and the contacts of the last step.
hopper_files="discharge.csv orientation.csv final_state.csv wall_forces.csv contacts.csv"
recorded=(--set output.wall_forces_every=40 --set output.contact_forces=true)
for case in "hopper_2d:0.5:$hopper_files" "hopper_3d:0.15:$hopper_files"; do
  IFS=: read -r name duration files <<< "$case"
  "$rodem" run "$src/tests/mpi/$name.toml" --out "$work/serial_$name" --quiet --threads 1 \
    --set simulation.duration=$duration "${recorded[@]}"
  [ "$(grep -vc ',0,0,0,0,0,0$' "$work/serial_$name/wall_forces.csv")" -gt 10 ] || fail "$name: too few wall forces"
  [ "$name" = hopper_2d ] || [ "$(wc -l < "$work/serial_$name/contacts.csv")" -gt 10 ] || fail "$name: too few contacts"
  for np in 2 3; do
    "$mpiexec" --oversubscribe -np $np "$rodem" run "$src/tests/mpi/$name.toml" --out "$work/np${np}_$name" --quiet \
      --threads 1 --set simulation.duration=$duration "${recorded[@]}"
    for f in $files; do
      cmp "$work/serial_$name/$f" "$work/np${np}_$name/$f" || fail "$name on $np processes: $f differs"
    done
    echo "$name, $np processes: $files byte-identical"
  done
done
# Ten times the 3D hopper's rods (11 000 spheres by the end): the serial run renumbers its bodies in
# cell order (from 4 096 spheres), a process's share is in id order; the same bits all the same.
"$rodem" run "$src/tests/mpi/hopper_3d.toml" --scale 10 --out "$work/serial_big" --quiet --threads 1 \
  --set simulation.duration=0.3
"$mpiexec" --oversubscribe -np 2 "$rodem" run "$src/tests/mpi/hopper_3d.toml" --scale 10 --out "$work/np2_big" --quiet \
  --threads 1 --set simulation.duration=0.3
for f in discharge.csv final_state.csv; do
  cmp "$work/serial_big/$f" "$work/np2_big/$f" || fail "the larger 3D hopper on 2 processes: $f differs"
done
echo "3D hopper x 10 ($(($(wc -l < "$work/serial_big/final_state.csv") - 1)) rods), 2 processes: discharge.csv, final_state.csv byte-identical"
# Sheared periodic boxes under a pressure control (Lees-Edwards images across the faces), with
# every series on: every file but summary.json (which holds run times) byte for byte.
series=(--set output.stress_every=20 --set output.every=200 --set output.vtk_every=0.01 --set "output.snapshots=[0.02]"
        --set output.contact_forces=true)
files() { (cd "$1" && find . -type f ! -name summary.json | sort | xargs md5sum); }
for dim in 2 3; do
  scene=$src/tests/mpi/shear_${dim}d.toml
  "$rodem" run "$scene" --out "$work/serial_shear_$dim" --quiet --threads 1 "${series[@]}"
  for np in 2 3; do
    "$mpiexec" --oversubscribe -np $np "$rodem" run "$scene" --out "$work/np${np}_shear_$dim" --quiet --threads 1 \
      "${series[@]}"
    diff <(files "$work/serial_shear_$dim") <(files "$work/np${np}_shear_$dim") ||
      fail "${dim}D sheared box on $np processes differs from the serial run"
    echo "${dim}D sheared box, $np processes: $(files "$work/serial_shear_$dim" | wc -l) files byte-identical" \
         "(bodies.csv, stress.csv, VTK frames, snapshots, final_state.csv, ...)"
  done
done
# Periodic boxes of rods in free flight, a few fast (the skins grow, simulation.skin_growth =
# 16): the rebuilds, and so the wraps across the faces, follow the skins each body's owner sets.
for dim in 2 3; do
  scene=$src/tests/mpi/gas_${dim}d.toml
  "$rodem" run "$scene" --out "$work/serial_gas_$dim" --quiet --threads 1 --set output.every=500
  for np in 2 3; do
    "$mpiexec" --oversubscribe -np $np "$rodem" run "$scene" --out "$work/np${np}_gas_$dim" --quiet --threads 1 \
      --set output.every=500
    for f in bodies.csv final_state.csv; do
      cmp "$work/serial_gas_$dim/$f" "$work/np${np}_gas_$dim/$f" || fail "${dim}D periodic gas on $np processes: $f differs"
    done
    echo "${dim}D periodic box, grown skins, $np processes: bodies.csv, final_state.csv byte-identical"
  done
done
# Restarts across process counts (the discharging 2D hopper, checkpoints every 0.1 s): the serial
# run's checkpoint at 0.3 s continued on 2 and 3 processes, and a 3-process run's checkpoint
# continued alone and on 2, all end with the uninterrupted run's discharge.csv and final_state.csv.
hop=$src/tests/mpi/hopper_2d.toml
ck=(--set output.checkpoint_every=0.1)
"$rodem" run "$hop" --out "$work/ck_serial" --quiet --threads 1 "${ck[@]}"
"$mpiexec" --oversubscribe -np 3 "$rodem" run "$hop" --out "$work/ck_np3" --quiet --threads 1 "${ck[@]}"
# One file whatever the number of processes: the checkpoints themselves byte for byte.
for f in "$work"/ck_serial/checkpoints/*.ckpt; do
  cmp "$f" "$work/ck_np3/checkpoints/$(basename "$f")" || fail "checkpoint $(basename "$f") of 3 processes differs"
done
echo "2D hopper: $(ls "$work"/ck_serial/checkpoints/*.ckpt | wc -l) checkpoints of 3 processes byte-identical to one process's"
for case in "1:ck_np3" "2:ck_np3" "2:ck_serial" "3:ck_serial"; do
  IFS=: read -r np from <<< "$case"
  "$mpiexec" --oversubscribe -np "$np" "$rodem" run "$hop" --out "$work/restart_${np}_$from" --quiet --threads 1 \
    "${ck[@]}" --restart "$work/$from/checkpoints/t_0000.300000.ckpt"
  for f in discharge.csv final_state.csv; do
    cmp "$work/ck_serial/$f" "$work/restart_${np}_$from/$f" || fail "restart of $from on $np processes: $f differs"
  done
  echo "restart of $from's checkpoint on $np process(es): discharge.csv, final_state.csv as the uninterrupted run"
done
# Process 0 alone restores the checkpoint's bodies: the others never hold more than their share.
python3 - "$work/restart_3_ck_serial/summary.json" <<'PY' || fail "a restart on 3 processes: another process held every body"
import json, sys
held = [p["held_max"] for p in json.load(open(sys.argv[1]))["processes"]]
print(f"restart on 3 processes: the most bodies each process held at once: {held}")
sys.exit(0 if held[0] > 0 and max(held[1:]) < held[0] else 1)
PY
# Periodic boxes continued across process counts: a restart builds its lists again as the last
# build made them (NeighborList::springs_only), so its rebuilds and wraps come at the
# uninterrupted run's steps. The sheared 2D box (a pressure control moves its height) and the
# 3D gas (grown skins), checkpointed at 0.01 s by one process and by three.
for name in shear_2d gas_3d; do
  scene=$src/tests/mpi/$name.toml
  ck=(--set output.checkpoint_every=0.01)
  "$rodem" run "$scene" --out "$work/ck_serial_$name" --quiet --threads 1 "${ck[@]}"
  "$mpiexec" --oversubscribe -np 3 "$rodem" run "$scene" --out "$work/ck_np3_$name" --quiet --threads 1 "${ck[@]}"
  cmp "$work/ck_serial_$name/final_state.csv" "$work/ck_np3_$name/final_state.csv" || fail "$name on 3 processes differs"
  for f in "$work/ck_serial_$name"/checkpoints/*.ckpt; do
    cmp "$f" "$work/ck_np3_$name/checkpoints/$(basename "$f")" || fail "$name: checkpoint $(basename "$f") differs"
  done
  for case in "0:ck_np3" "2:ck_np3" "2:ck_serial" "3:ck_serial"; do
    IFS=: read -r np from <<< "$case"
    launch=("$mpiexec" --oversubscribe -np "$np")
    [ "$np" = 0 ] && launch=()  # (alone, without the launcher)
    "${launch[@]}" "$rodem" run "$scene" --out "$work/restart_${np}_${from}_$name" --quiet --threads 1 "${ck[@]}" \
      --restart "$work/${from}_$name/checkpoints/t_0000.010000.ckpt"
    cmp "$work/ck_serial_$name/final_state.csv" "$work/restart_${np}_${from}_$name/final_state.csv" ||
      fail "$name: restart of $from on $np processes differs"
    echo "$name: restart of $from's checkpoint on $np process(es) (0: without mpirun): final_state.csv as the uninterrupted run"
  done
done
# Bad input: one line, exit 2, nothing written (mpirun --quiet: without it mpirun adds its own
# notice of a process that exited non-zero).
set +e
err=$("$mpiexec" --quiet --oversubscribe -np 2 "$rodem" run "$src/tests/mpi/pile_3d.toml" --out "$work/bad" \
      --set simulation.duration=-1 2>&1 >/dev/null)
rc=$?
set -e
[ $rc -eq 2 ] || fail "bad input exited $rc, not 2"
[ "$(printf '%s\n' "$err" | grep -c .)" -eq 1 ] || fail "bad input said more than one line: $err"
[ ! -e "$work/bad" ] || fail "bad input wrote $work/bad"
echo "bad input: $err"
# A thin cut: four rods a few millimetres apart on three processes.
set +e
err=$("$mpiexec" --quiet --oversubscribe -np 3 "$rodem" run "$src/tests/mpi/thin_3d.toml" --out "$work/thin" 2>&1 >/dev/null)
rc=$?
set -e
[ $rc -eq 2 ] || fail "thin cut exited $rc, not 2"
case "$err" in *"allows at most"*) ;; *) fail "thin cut: $err" ;; esac
[ "$(printf '%s\n' "$err" | grep -c .)" -eq 1 ] || fail "thin cut said more than one line: $err"
[ ! -e "$work/thin" ] || fail "thin cut wrote $work/thin"
echo "thin cut: $err"
