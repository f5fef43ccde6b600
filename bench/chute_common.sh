# SPDX-License-Identifier: MIT
# Shell pieces of the chute benchmarks (bench/bench.sh, bench/bench_chute_kernel.sh), sourced.
# They read RODEM_CHUTE_DIR and CHUTE_STEPS.

# The LAMMPS chute benchmark's folder: RODEM_CHUTE_DIR, a folder holding LAMMPS's in.chute and
# data.chute, else this repository's copy, bench/lammps_chute/ (its data.chute.gz unpacked
# into a folder of the user's temporary directory, once). Sets CHUTE_SRC, or stops with what to do.
chute_source() {
  if [ -z "${RODEM_CHUTE_DIR:-}" ]; then
    local copy
    copy=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/lammps_chute
    CHUTE_SRC=${TMPDIR:-/tmp}/rodem_lammps_chute
    if [ ! -f "$CHUTE_SRC/data.chute" ] || [ "$copy/data.chute.gz" -nt "$CHUTE_SRC/data.chute" ]; then
      mkdir -p "$CHUTE_SRC" && cp "$copy/in.chute" "$CHUTE_SRC/" &&
        gzip -dc "$copy/data.chute.gz" > "$CHUTE_SRC/data.chute.tmp" && mv "$CHUTE_SRC/data.chute.tmp" "$CHUTE_SRC/data.chute"
    fi
  else
    CHUTE_SRC=$RODEM_CHUTE_DIR
  fi
  if [ -z "$CHUTE_SRC" ] || [ ! -f "$CHUTE_SRC/data.chute" ] || [ ! -f "$CHUTE_SRC/in.chute" ]; then
    echo "chute benchmark: no LAMMPS chute data${CHUTE_SRC:+ in $CHUTE_SRC}." >&2
    echo "  Set RODEM_CHUTE_DIR to a folder holding LAMMPS's in.chute and data.chute (bench/lammps_chute/" >&2
    echo "  of the rodem source tree, or the bench/ folder of a LAMMPS source tree)." >&2
    return 1
  fi
}

# A temporary copy of LAMMPS's chute input with its run line set to CHUTE_STEPS: sets tmp, which
# is removed when the calling script exits.
chute_workdir() {
  chute_source || exit 1
  tmp=$(mktemp -d)
  trap 'rm -rf "$tmp"' EXIT
  cp "$CHUTE_SRC/in.chute" "$CHUTE_SRC/data.chute" "$tmp/"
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
