"""Case (c): a dense flow observable, the LAMMPS chute's translational kinetic energy averaged over
a window, rodem (bench_chute, the mapping of bench/README.md) against LAMMPS (its own in.chute).

Both start from LAMMPS's data.chute (32 000 spheres flowing down a rough base at 26 deg) and run
`chute_time` (LJ units) at each step of the sweep; the observable is the mean of the kinetic
energy sampled every `chute_sample` (LAMMPS's thermo `ke`, `norm no`; rodem's the same sum). No
closed form: each code's reference is its own dt -> 0 limit, Richardson-extrapolated from two runs
`ref_factor`/2 and `ref_factor` times finer than the sweep's finest step, with the order the last
three levels show (clamped to [1, 2]; the formal order where they are not monotonic)."""
import math
import re
import shutil
from pathlib import Path

from common import contact_time_unclipped, csv_row, loop_time, run_timed

# The chute's mobile-mobile contact (bench/README.md): k_n 2e5, m_eff = m / 2, e = 0.9155.
T_CONTACT = contact_time_unclipped(2.0e5, math.pi / 12.0, 0.9155)
# Observables: thermo columns of in.chute (Step Atoms KinEng c_1 Volume) and of bench_chute's
# ke_csv (step,ke,erot), counted from 0 in LAMMPS's row.
QUANTITIES = {"ke": 2, "erot": 3}


def mean_ke_lammps(log, col):
    """Mean of thermo column col (2: `KinEng`, 3: `c_1`, the rotational energy) over the rows
    after step 0 of the last run."""
    text = Path(log).read_text(errors="replace")
    block = text[text.rindex("Step "):]
    rows = []
    for ln in block.split("\n")[1:]:
        v = ln.split()
        if len(v) >= 3 and re.fullmatch(r"\d+", v[0]):
            rows.append((int(v[0]), float(v[col])))
        elif rows:
            break
    return sum(ke for s, ke in rows if s > 0) / sum(1 for s, _ in rows if s > 0)


def mean_ke_rodem(csv, col):
    rows = [ln.split(",") for ln in Path(csv).read_text().split("\n")[1:] if ln]
    kes = [float(r[col - 1]) for r in rows if int(r[0]) > 0]
    return sum(kes) / len(kes)


def limit(f1, f2, f3, formal):
    """Richardson limit from three levels halving the step; returns (limit, order used)."""
    p = formal
    if (f1 - f2) * (f2 - f3) > 0:
        p = min(2.0, max(1.0, math.log2(abs(f1 - f2) / abs(f2 - f3))))
    return f3 + (f3 - f2) / (2.0 ** p - 1.0), p


def run(a, work, rows, log):
    src = Path(a.chute_dir)
    if not (src / "data.chute").is_file() or not (src / "in.chute").is_file():
        raise RuntimeError(f"chute: no data.chute and in.chute in {src!s} (--chute-dir; bench/README.md)")
    per = sorted(a.chute_per_sample)
    levels = per + [int(per[-1] * a.ref_factor / 2), int(per[-1] * a.ref_factor)]
    n_samples = round(a.chute_time / a.chute_sample)
    ke = {(code, q): {} for code in ("rodem", "lammps") for q in QUANTITIES}
    timing = {}
    for n in levels:
        dt = a.chute_sample / n
        steps = n * n_samples
        d = Path(work) / f"chute_n{n}"
        d.mkdir(parents=True, exist_ok=True)
        shutil.copy(src / "data.chute", d / "data.chute")
        text = (src / "in.chute").read_text()
        text = re.sub(r"(?m)^timestep.*$", f"timestep\t{dt!r}", text)
        text = re.sub(r"(?m)^thermo\s+\d+.*$", f"thermo\t\t{n}", text)
        text = re.sub(r"(?m)^run.*$", f"run\t\t{steps}", text)
        (d / "in.chute").write_text(text)
        reps = a.repeats if n in per else 1
        loops = {"rodem": [], "lammps": []}
        procs = {"rodem": [], "lammps": []}
        for rep in range(reps):
            proc = run_timed([a.bench_chute, f"data={d / 'data.chute'}", f"steps={steps}", f"dt={dt!r}",
                              f"ke_every={n}", f"ke_csv={d / 'rodem_ke.csv'}"], d, d / "rodem.log")
            loops["rodem"].append(float(re.search(r"loop_s=([0-9.eE+-]+)", (d / "rodem.log").read_text()).group(1)))
            procs["rodem"].append(proc)
            proc = run_timed([a.lmp, "-in", "in.chute", "-log", "log.lammps", "-screen", "none"], d, d / "lmp.out")
            loops["lammps"].append(loop_time(d / "log.lammps"))
            procs["lammps"].append(proc)
        for q, col in QUANTITIES.items():
            ke["rodem", q][n] = mean_ke_rodem(d / "rodem_ke.csv", col)
            ke["lammps", q][n] = mean_ke_lammps(d / "log.lammps", col)
        timing[n] = (dt, steps, loops, procs)
        log(f"  chute dt={dt:.4g} ({steps} steps): <ke> rodem {ke['rodem', 'ke'][n]:.8g}, lammps "
            f"{ke['lammps', 'ke'][n]:.8g}; <erot> rodem {ke['rodem', 'erot'][n]:.8g}, lammps {ke['lammps', 'erot'][n]:.8g}; "
            f"loop rodem {min(loops['rodem']):.3g} s, lammps {min(loops['lammps']):.3g} s")
    for q in QUANTITIES:
        for code, formal in (("rodem", 2.0), ("lammps", 1.0)):
            ref, p = limit(*(ke[code, q][n] for n in levels[-3:]), formal)
            log(f"  chute {code}: limit <{q}> = {ref:.8g} (order {p:.2f})")
            for n in per:
                dt, steps, loops, procs = timing[n]
                err = abs(ke[code, q][n] / ref - 1.0)
                rows.append(csv_row("chute", f"<{q}> over t = {a.chute_time:g}", code, T_CONTACT / dt, dt, steps, 32000,
                                    err, err, loops[code], procs[code],
                                    f"own dt->0 limit (Richardson order {p:.2f}) {ref:.8g}"))
