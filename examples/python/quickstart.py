"""dynsurf from Python: generate code, evaluate the input-output linearization at many
points in one call, verify a model, and plot G over an airspeed sweep (when matplotlib is
installed). Run: python examples/python/quickstart.py [OUT.png]"""

import sys

import numpy as np

import dynsurf

# Generated Rust for a model file, as `dynsurf generate` writes it.
code = dynsurf.generate("generated/models/two_link_arm.rs")
print(code.splitlines()[0])

# The winged cone, built in: f and G of y''' = f(x) + G(x) u over an airspeed sweep.
wc = dynsurf.Model.builtin("winged_cone")
x = np.tile(wc.x_nominal, (200, 1))
x[:, wc.state_names.index("V")] = np.linspace(14000.0, 16000.0, 200)
out = wc.eval("f_g", x)
print("G at trim:", wc.eval("f_g", wc.x_nominal)["G"].tolist())
print("G over the sweep:", out["G"].shape)

# A model file of the user's is evaluated through its compiled C, and verified.
arm = dynsurf.Model.load("generated/models/two_link_arm.rs")
print(arm, arm.eval("f_g", arm.x_nominal)["G"].tolist())
report = dynsurf.verify("generated/models/two_link_arm.rs", points=100)
print("arm verified:", report["passed"])

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    print("matplotlib is not installed: no plot")
else:
    fig, ax = plt.subplots()
    for i in range(2):
        for j in range(2):
            ax.plot(x[:, 0], out["G"][:, i, j], label=f"G[{i}][{j}]")
    ax.set_xlabel("V (ft/s)")
    ax.set_ylabel("G entries")
    ax.legend()
    fig.savefig(sys.argv[1] if len(sys.argv) > 1 else "quickstart.png")
