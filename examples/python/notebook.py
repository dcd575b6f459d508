# %% [markdown]
# # Tendril from a notebook
# A Jupyter-friendly script (cells marked `# %%`: VS Code, Jupyter's jupytext, or plain
# `python3 notebook.py`). It loads the SoftRobots Diamond, solves its inverse task toward two goals,
# looks at the constraint-space compliance W (thesis 3.16-3.19) and draws the deformed body.
# Run it with the module on the path: `PYTHONPATH=build/python python3 examples/python/notebook.py`.

# %%
import os

import numpy as np

import tendril

here = os.path.dirname(os.path.abspath(__file__)) if "__file__" in globals() else os.getcwd()
scene = tendril.Scene.load(os.path.join(here, "..", "..", "scenes", "diamond", "diamond.yaml"))
model = tendril.Model(scene)
print(f"{model.n_nodes} nodes, {model.n_tets} tetrahedra, actuators {model.actuator_names}, "
      f"effectors {model.effector_names}, total mass {model.total_mass} kg")

# %% The scene's own task: inverse, one equilibrium per goal of its trajectory
state = model.make_state()
result = tendril.solve(state)
print(result.status)
for k, sample in enumerate(result):
    print(f"goal {k}: {sample.goals[0]} -> tip {np.round(sample.effector[0], 4)}, "
          f"tensions {np.round(sample.lambda_, 1)} mN, error {sample.goal_error:.2e} mm")

# %% The compliance of the last step: W_ea maps actuator forces to tip motion, W_aa to cable motion
np.set_printoptions(precision=4, suppress=False)
print("W_ea (mm/mN):\n", result.w_ea)
print("W_aa (mm/mN):\n", result.w_aa)
print("kinematic Jacobian W_ea W_aa^-1 (mm of tip per mm of cable):\n", tendril.kinematic_jacobian(state))

# %% A new goal from code, warm-started from the answer above
r = tendril.solve_inverse(state, [[1.0, -1.0, 99.0]])
print(r.status, "tip", r.last.effector[0], "tensions", r.last.lambda_)

# %% Draw the rest and deformed nodes (displacement is a view of the engine's array: no copy)
import matplotlib

if not hasattr(__builtins__, "__IPYTHON__") and "ipykernel" not in str(type(globals().get("get_ipython", lambda: 0)())):
    matplotlib.use("Agg")
import matplotlib.pyplot as plt

rest, moved = model.rest_positions, model.rest_positions + state.displacement
fig = plt.figure(figsize=(6, 5))
ax = fig.add_subplot(projection="3d")
ax.scatter(*rest.T, s=1, c="0.7", label="rest")
ax.scatter(*moved.T, s=1, c="tab:blue", label="deformed")
ax.scatter(*r.last.effector[0], s=40, c="r", label="tip")
ax.set_xlabel("x (mm)")
ax.set_ylabel("y (mm)")
ax.set_zlabel("z (mm)")
ax.legend()
out = os.environ.get("TENDRIL_NOTEBOOK_PNG", "diamond.png")
fig.savefig(out, dpi=110)
print("wrote", out)
