"""From a friction log to the adaptive loop, and how much b0 matters.

The README's tutorial in Python: identify a friction model from the IDENT-1
log, put it in the compensated loop (PI + NFFCS), fit the general
controlled process of Eq. (19) on a log of that loop, build the PA-MRAC
loop with the fit's b0 and s0(0), and sweep b0 around it.

Run it from the repository's root as a script, or paste it into a notebook:

    pip install ./crates/ispkit-py matplotlib    # matplotlib only for the plot
    python crates/ispkit-py/examples/friction_b0_sweep.py
"""

import tempfile
from pathlib import Path

import numpy as np

import ispkit

# 1. The friction fit: a rigid body with the Stribeck curve, from the
#    voltage (times the motor constant, 0.6 N m/V) and the rate.
log = np.genfromtxt("crates/ispkit-ident/data/ident1.csv", delimiter=",", names=True)
work = Path(tempfile.mkdtemp(prefix="ispkit-tutorial-"))
(work / "friction").mkdir()
fit = ispkit.identify(
    model="rigid-body", input=log["v"], output=log["w"], ts=0.001, input_gain=0.6,
    friction="stribeck", objective="segmented", segment=50,
    model_file=work / "friction" / "model.toml",
)
for name, value in fit["parameters"].items():
    lo, hi = fit["ci95"][name]
    print(f"{name:20} {value:12.6e}  95 % [{lo:.6e}, {hi:.6e}]")
print(f"RMSE {fit['rmse']:.6f}")

# 2. The compensated loop, its compensator the model just written (the
#    tutorial scenarios name `friction/model.toml` beside them).
def tutorial(name):
    text = Path("scenarios", name).read_text()
    return ispkit.Scenario.from_toml(text, base_dir=work)

nffcs = ispkit.run(tutorial("tutorial-nffcs.toml"))
print(f"PI + NFFCS: isolation {nffcs.isolation_percent:.4f} %")

# 3. Eq. (19) on the compensated loop following a multisine: u -> w2_hat.
signals = ispkit.simulate(tutorial("tutorial-nffcs-ident.toml"))
eq19 = ispkit.identify(model="first-order-pm", input=signals["u"], output=signals["w2_hat"])
b0, s0 = eq19["parameters"]["b0"], eq19["parameters"]["s0"]
print(f"Eq. (19): b0 = {b0:.4f}, s0(0) = {s0:.4f}")

# 4. The adaptive loop with the fit, and b0 swept around it.
mrac = tutorial("tutorial-mrac.toml")
mrac["controller.mrac.b0"] = b0
mrac["controller.law.projection.s0_init"] = s0
values = np.geomspace(0.15, 1.0, 6)
rows = ispkit.sweep(mrac, {"controller.mrac.b0": values}, experiments=3)
for r in rows:
    print(f"b0 = {r['controller.mrac.b0']:.3f}: isolation {r['isolation_percent']:.4f} %")

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    print("matplotlib is not installed (pip install matplotlib): no plot")
else:
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.semilogx([r["controller.mrac.b0"] for r in rows], [r["isolation_percent"] for r in rows], "o-")
    ax.axvline(b0, color="grey", linestyle="--", label=f"fit: b0 = {b0:.3f}")
    ax.set_xlabel("b0")
    ax.set_ylabel("isolation (%), Eq. (1)")
    ax.set_title("PA-MRAC: isolation against b0")
    ax.legend()
    fig.tight_layout()
    out = work / "isolation-vs-b0.png"
    fig.savefig(out, dpi=120)
    print(f"wrote {out}")
