# SPDX-License-Identifier: MIT
# Sourced by the silo scripts (ab_silo.sh, bench_threads.sh): the discharge settings of
# bench/bench_silo.sh at its defaults (3000 rods, 24 000 fill steps of 5e-6 s), and the cached
# fill they restart from.
# 24 000 x 5e-6 s as bench_silo.sh computes it (a restart compares the walls' remove_at exactly).
SILO_FILL_T=$(python3 -c "print(repr(24000 * 5e-6))")
SILO_SETS=(--set source.0.rate=60000.0 --set source.0.stop=0.05
           --set "source.0.region_min=[-0.0145, -0.0145, 0.0285]" --set "source.0.region_max=[0.0145, 0.0145, 0.0915]"
           --set wall.8.remove_at=$SILO_FILL_T --set output.checkpoint_every=0)
# silo_fill RODEM: sets SILO_CKPT to the cached fill's checkpoint, pouring it first (rodem only,
# one thread) when there is none that RODEM can continue.
silo_fill() {
  SILO_CKPT=$(ls results/bench/silo_fill/*-r3000-f24000-e0.5/rodem/checkpoints/t_0000.120000.ckpt 2>/dev/null | head -1 || true)
  if [ -n "$SILO_CKPT" ]; then  # one step from it: a checkpoint this binary cannot continue is poured again
    local probe; probe=$(mktemp -d)
    "$1" run bench/silo/silo.toml --out "$probe/run" --quiet --threads 1 --restart "$SILO_CKPT" --allow-unstable \
      "${SILO_SETS[@]}" --set simulation.duration=0.120005 >/dev/null 2>&1 && { rm -rf "$probe"; return 0; }
    rm -rf "$probe"
  fi
  local d=results/bench/silo_fill/rodemfill-r3000-f24000-e0.5/rodem
  echo "silo: pouring the fill into $d (one thread)"
  rm -rf "$d"
  "$1" run bench/silo/silo.toml --out "$d" --quiet --threads 1 --allow-unstable "${SILO_SETS[@]}" \
    --set simulation.duration=$SILO_FILL_T --set output.checkpoint_every=$SILO_FILL_T
  SILO_CKPT="$d/checkpoints/t_0000.120000.ckpt"
}
