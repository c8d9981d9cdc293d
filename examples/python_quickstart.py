"""brittle from Python: the reference run, its N_d(t) plotted with matplotlib, and a small
study as a pandas DataFrame.

    pip install ./python matplotlib pandas
    python examples/python_quickstart.py [OUTDIR]
"""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # no display needed
import matplotlib.pyplot as plt

import brittle

out = Path(sys.argv[1] if len(sys.argv) > 1 else "out-python")
out.mkdir(parents=True, exist_ok=True)

# The reference case of MODEL.md (Al2O3, 100 x 101, F_max = 0.375 N, 5000 steps).
run = brittle.run()
s = run.summary
print(f"N_d = {s['n_broken']}, first break at step {s['first_break_step']}")
run.crack_map(out / "crack.png")

ts = run.timeseries
fig, ax = plt.subplots(figsize=(5, 3.2))
ax.plot(ts["time_ns"], ts["n_broken"])
ax.set_xlabel("time (ns)")
ax.set_ylabel("broken bonds $N_d$")
ax.set_title("reference run, Al$_2$O$_3$ 100 x 101")
fig.tight_layout()
fig.savefig(out / "n_d_vs_time.png", dpi=150)

# A small study: two pulse heights, three seeds each, on 3% microcracks.
study = {
    "base": {"lattice": {"nx": 60, "ny": 61}, "run": {"steps": 2000},
             "microstructure": {"microcracks": {"fraction": 0.03}}},
    "grid": {"impact.f_max": [0.375, 0.75]},
    "seeds": 3,
    "seed": 1,
}
df = brittle.study_frame(study, out / "study")
print(df[["impact.f_max", "seed", "n_broken", "n_broken_total"]])
print(df.groupby("impact.f_max")["n_broken"].agg(["mean", "std"]))
