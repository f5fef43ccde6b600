# SPDX-License-Identifier: MIT
"""The 2D hopper of data/hopper_2d.toml (Fig. 8): rods poured, settled, discharged through the
outlet; the discharged mass plotted live every 0.05 s of simulated time.

With an interactive matplotlib backend the figure updates on screen; with Agg (no display, as in
the tests) it is rewritten as OUT/discharge.png at each update. --quick: a short pour and an early
outlet, 0.2 s."""
import argparse, pathlib, time
import matplotlib
import matplotlib.pyplot as plt
import rodem

ap = argparse.ArgumentParser(); ap.add_argument("--out", default="out/hopper_live"); ap.add_argument("--quick", action="store_true")
args = ap.parse_args(); out = pathlib.Path(args.out); out.mkdir(parents=True, exist_ok=True)
quick = {"simulation.duration": 0.2, "source.0.rate": 3000.0, "source.0.stop": 0.08, "wall.4.remove_at": 0.12}
scene = rodem.load_scene(pathlib.Path(__file__).parents[2] / "data" / "hopper_2d.toml", overrides=quick if args.quick else {})
sim = rodem.Simulation(scene)
live = matplotlib.get_backend().lower() != "agg"
if live: plt.ion()
fig, ax = plt.subplots(figsize=(6, 3.5))
line, = ax.plot([], [], "o-", ms=3)
ax.set_xlabel("t [s]"); ax.set_ylabel("discharged mass [g]"); ax.set_xlim(0, scene.duration)
t, mass, start = [], [], time.perf_counter()


def update(s):
    c = s.counters
    t.append(s.time); mass.append(1e3 * c["discharged_mass"])
    line.set_data(t, mass); ax.set_ylim(0, max(1e-3, 1.1 * max(mass)))
    ax.set_title(f"t = {s.time:.2f} s: {s.n_bodies} rods, {c['discharged_count']} discharged")
    fig.canvas.draw_idle(); plt.pause(0.001) if live else fig.savefig(out / "discharge.png", dpi=100)


sim.run(every=0.05, callback=update)
c = sim.counters
print(f"hopper_live: {c['inserted']} rods poured, {c['discharged_count']} discharged ({1e3 * c['discharged_mass']:.3g} g) "
      f"in {time.perf_counter() - start:.1f} s; wrote {out}/discharge.png")
fig.savefig(out / "discharge.png", dpi=100)
raise SystemExit(0 if c["discharged_count"] > 0 and len(t) >= round(scene.duration / 0.05) else 1)
