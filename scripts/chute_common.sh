# SPDX-License-Identifier: MIT
# Shell pieces of the chute benchmarks (scripts/bench.sh, scripts/bench_chute_kernel.sh), sourced.
# They read CHUTE_SRC (../shared/bench/lammps_chute) and CHUTE_STEPS.

# A temporary copy of LAMMPS's chute input with its run line set to CHUTE_STEPS: sets tmp, which
# is removed when the calling script exits.
chute_workdir() {
  tmp=$(mktemp -d)
  trap 'rm -rf "$tmp"' EXIT
  cp -r "$CHUTE_SRC"/. "$tmp/"
  sed -i "s/^run.*/run ${CHUTE_STEPS}/" "$tmp/in.chute"
}

# result_field LOG KEY: the value of KEY= on the RESULT line a bench program printed into LOG.
result_field() {
  grep '^RESULT' "$1" | sed "s/.* $2=\([^ ]*\).*/\1/"
}

# Runs Debian's LAMMPS on the chute copy (one rank) and sets loop (its "Loop time", s) and rate
# (sphere-steps/s); the log is $tmp/lammps.log.
lammps_chute() {
  (cd "$tmp" && OMP_NUM_THREADS=1 lmp -in in.chute -log lammps.log -screen none)
  loop=$(awk '/^Loop time of/ {print $4}' "$tmp/lammps.log")
  local natoms
  natoms=$(awk '/^Loop time of/ {print $12}' "$tmp/lammps.log")
  rate=$(python3 -c "print(f'{$natoms*$CHUTE_STEPS/$loop:.6g}')")
}
