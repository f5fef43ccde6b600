"""Shared pieces of the cost-at-equal-error benchmark (bench/error_cost/README.md): running the
three codes and reading their timings, the closed forms of the linear dashpot, the error
statistics."""
import json
import math
import os
import re
import statistics
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from atomic_write import write_atomic  # noqa: E402,F401  (re-exported for the cases)


def zeta_unclipped(e):
    """Damping ratio of an unclipped linear spring-dashpot (LAMMPS's gran/hooke, LIGGGHTS's
    hooke/stiffness): the contact ends when the overlap returns to zero, e = exp(-pi zeta / w)."""
    le = math.log(e)
    return -le / math.sqrt(math.pi ** 2 + le ** 2)


def contact_time_unclipped(k, m_eff, e):
    """Its contact time, pi / (w0 sqrt(1 - zeta^2))."""
    z = zeta_unclipped(e)
    return math.pi / (math.sqrt(k / m_eff) * math.sqrt(1.0 - z * z))


def gamma_per_mass(k, m_eff, e):
    """LAMMPS's gamma_n (1/time, damping force m_eff gamma_n v_n) that gives e unclipped."""
    return 2.0 * zeta_unclipped(e) * math.sqrt(k / m_eff)


def run_timed(cmd, cwd, log):
    """Runs cmd on one thread (OMP_NUM_THREADS=1: bench_chute and LAMMPS would otherwise take every
    core), output to log; returns the process wall seconds. Raises with the log's tail."""
    env = dict(os.environ, OMP_NUM_THREADS="1")
    t0 = time.perf_counter()
    with open(log, "w") as f:
        rc = subprocess.call(cmd, cwd=cwd, stdout=f, stderr=subprocess.STDOUT, env=env)
    wall = time.perf_counter() - t0
    if rc != 0:
        tail = Path(log).read_text(errors="replace").strip().splitlines()[-5:]
        raise RuntimeError(f"{' '.join(map(str, cmd))} (in {cwd}): rc {rc}: {' | '.join(tail)}")
    return wall


def loop_time(log):
    """LAMMPS's and LIGGGHTS's 'Loop time of X' of the last run in a log."""
    hits = re.findall(r"Loop time of ([0-9.eE+-]+) on", Path(log).read_text(errors="replace"))
    if not hits:
        raise RuntimeError(f"{log}: no 'Loop time' line")
    return float(hits[-1])


def rodem_run(rodem, scene, out, log, threads=1, extra=()):
    """rodem run: returns (loop seconds from summary.json, process seconds, summary)."""
    wall = run_timed([rodem, "run", str(scene), "--out", str(out), "--quiet", "--overwrite", "--threads", str(threads),
                      *extra], Path(scene).parent, log)
    summ = json.loads((Path(out) / "summary.json").read_text())
    return summ["wall_seconds"], wall, summ


def read_rodem_state(path):
    """final_state.csv rows by id: {id: {column: float}}."""
    lines = Path(path).read_text().split("\n")
    cols = lines[0].split(",")
    out = {}
    for ln in lines[1:]:
        if ln:
            v = ln.split(",")
            out[int(v[0])] = dict(zip(cols[1:], map(float, v[1:])))
    return out


def read_dump(path):
    """The last frame of a LAMMPS/LIGGGHTS custom dump: {id: {column: float}}."""
    lines = Path(path).read_text().split("\n")
    start = max(i for i, ln in enumerate(lines) if ln.startswith("ITEM: ATOMS"))
    cols = lines[start].split()[2:]
    out = {}
    for ln in lines[start + 1:]:
        if ln.strip():
            v = ln.split()
            row = dict(zip(cols, map(float, v)))
            out[int(row["id"])] = row
    return out


def rms(xs):
    return math.sqrt(sum(x * x for x in xs) / len(xs)) if xs else float("nan")


def env_list(name, default, conv=float):
    return [conv(x) for x in os.environ.get(name, default).replace(",", " ").split()]


def median(xs):
    return statistics.median(xs)


CSV_HEADER = ("case,variant,code,steps_per_contact,dt,steps,bodies,error_rms,error_max,loop_s,loop_s_repeats,"
              "process_s,reference")


def csv_row(case, variant, code, spc, dt, steps, bodies, err_rms, err_max, loops, procs, reference):
    return ",".join([case, variant, code, f"{spc:g}", f"{dt:.6g}", str(steps), str(bodies), f"{err_rms:.6g}",
                     f"{err_max:.6g}", f"{median(loops):.6g}", " ".join(f"{x:.4g}" for x in loops),
                     f"{median(procs):.4g}", reference])
