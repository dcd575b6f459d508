"""The Python module `tendril` (python/tendril_module.cpp) against the command line and the C++
engine: the same scene gives the command line's numbers to the last digit; arrays are views where
promised; the GIL is released during solves; bad input raises tendril errors naming the input."""
import csv
import gc
import json
import os
import subprocess
import threading
import time

import numpy as np
import pytest

import tendril

SOURCE = os.environ.get("TENDRIL_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
CLI = os.environ.get("TENDRIL_CLI", os.path.join(SOURCE, "build", "tendril"))
FINGER = os.path.join(SOURCE, "scenes", "finger", "finger.yaml")
FINGER_INVERSE = os.path.join(SOURCE, "scenes", "finger", "inverse-test.yaml")


def cli_run(scene, out):
    subprocess.run([CLI, "run", scene, "--out", str(out)], check=True, capture_output=True)
    with open(os.path.join(out, "displacements.csv")) as f:
        rows = list(csv.reader(f))[1:]
    u = np.array([[float(v) for v in r[1:]] for r in rows])
    with open(os.path.join(out, "result.json")) as f:
        result = json.load(f)
    return u, result


def trajectory(out):
    with open(os.path.join(out, "trajectory.csv")) as f:
        return list(csv.DictReader(f))


def finger_dict():
    """scenes/finger/finger.yaml as a dict (the scene document), the mesh path absolute."""
    return {
        "units": "mm-kg-s",
        "mesh": os.path.join(SOURCE, "scenes", "finger", "finger.vtk"),
        "material": {"youngModulus": 600, "poissonRatio": 0.45, "totalMass": 0.075},
        "gravity": [0, -9810, 0],
        "fixed": [{"box": [-15, 0, 0, 5, 10, 15]}],
        "formulation": "corotational",
        "method": "large",
        "actuators": [{
            "name": "cable", "type": "cable", "pullPoint": [0, 12.5, 2.5], "minForce": 0,
            "points": [[-17.5, 12.5, 2.5], [-32.5, 12.5, 2.5], [-47.5, 12.5, 2.5], [-62.5, 12.5, 2.5],
                       [-77.5, 12.5, 2.5], [-85.5, 12.5, 6.5], [-85.5, 12.5, 8.5], [-83.5, 12.5, 4.5],
                       [-83.5, 12.5, 10.5], [-77.5, 12.5, 12.5], [-62.5, 12.5, 12.5], [-47.5, 12.5, 12.5],
                       [-32.5, 12.5, 12.5], [-17.5, 12.5, 12.5]],
            "valueType": "displacement", "value": 10}],
        "effectors": [{"name": "tip", "point": [-103, 7.5, 7.5]}],
        "task": "forward",
        "mode": "converged",
        "solver": {"linear": "cholmod", "tolerance": 1.0e-10, "maxIterations": 100},
    }


def box_mesh(nx, ny, nz, size):
    """A box of nx x ny x nz cubes, each split into 6 tetrahedra (Kuhn), as numpy arrays."""
    xs = [np.linspace(0, s, n + 1) for s, n in zip(size, (nx, ny, nz))]
    nodes = np.array([[x, y, z] for x in xs[0] for y in xs[1] for z in xs[2]])
    idx = lambda i, j, k: (i * (ny + 1) + j) * (nz + 1) + k
    tets = []
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                c = [idx(i + a, j + b, k + d) for a in (0, 1) for b in (0, 1) for d in (0, 1)]
                for p in ((0, 4, 6, 7), (0, 4, 5, 7), (0, 1, 5, 7), (0, 1, 3, 7), (0, 2, 3, 7), (0, 2, 6, 7)):
                    tets.append([c[q] for q in p])
    return nodes, np.array(tets, dtype=np.int64)


def write_msh22(path, nodes, tets):
    with open(path, "w") as f:
        f.write("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n%d\n" % len(nodes))
        for i, p in enumerate(nodes):
            f.write("%d %.17g %.17g %.17g\n" % (i + 1, *p))
        f.write("$EndNodes\n$Elements\n%d\n" % len(tets))
        for i, t in enumerate(tets):
            f.write("%d 4 2 0 0 %d %d %d %d\n" % (i + 1, *(t + 1)))
        f.write("$EndElements\n")


# ---- the module's results are the command line's, to the last digit ----

def test_forward_scene_equals_the_command_line(tmp_path):
    u_cli, result = cli_run(FINGER, tmp_path / "cli")
    model = tendril.Model(tendril.Scene.load(FINGER))
    state = model.make_state()
    r = tendril.solve(state)
    assert r.converged and r.status.startswith("converged")
    assert r.iterations == result["iterations"]
    np.testing.assert_array_equal(state.displacement, u_cli)  # exact: %.17g round-trips a double
    assert np.abs(u_cli).max() > 5  # the finger bent by millimetres


def test_inverse_scene_equals_the_command_line(tmp_path):
    u_cli, _ = cli_run(FINGER_INVERSE, tmp_path / "cli")
    rows = trajectory(tmp_path / "cli")
    state = tendril.Model(tendril.Scene.load(FINGER_INVERSE)).make_state()
    r = tendril.solve(state)
    assert r.goals_reached and len(r) == len(rows) == 3
    np.testing.assert_array_equal(state.displacement, u_cli)
    for sample, row in zip(r, rows):
        assert sample.lambda_[0] == float(row["cable.lambda"])
        assert sample.delta[0] == float(row["cable.delta"])
        assert list(sample.effector[0]) == [float(row["tip.x"]), float(row["tip.y"]), float(row["tip.z"])]


def test_dict_scene_equals_the_file():
    a = tendril.Model(tendril.Scene.load(FINGER)).make_state()
    b = tendril.Model(tendril.Scene.from_dict(finger_dict())).make_state()
    tendril.solve(a)
    tendril.solve(b)
    np.testing.assert_array_equal(a.displacement, b.displacement)


def test_mesh_from_arrays_equals_the_mesh_file(tmp_path):
    nodes, tets = box_mesh(8, 2, 2, (40.0, 10.0, 10.0))
    write_msh22(tmp_path / "beam.msh", nodes, tets)
    scene = {"material": {"youngModulus": 1000.0, "poissonRatio": 0.3, "massDensity": 1e-6},
             "gravity": [0, 0, -9810], "fixed": [{"box": [-1, -1, -1, 1e-9, 11, 11]}]}
    from_arrays = tendril.Model(tendril.Scene.from_dict(scene, nodes=nodes, tets=tets))
    from_file = tendril.Model(tendril.Scene.from_dict(dict(scene, mesh=str(tmp_path / "beam.msh"))))
    a, b = from_arrays.make_state(), from_file.make_state()
    ra, rb = tendril.solve(a), tendril.solve(b)
    assert ra.converged and rb.converged
    np.testing.assert_array_equal(a.displacement, b.displacement)
    assert a.displacement[:, 2].min() < -1e-3  # it sagged


# ---- views, not copies ----

def test_arrays_are_views_of_the_engine():
    state = tendril.Model(tendril.Scene.load(FINGER)).make_state()
    before = state.displacement
    ptr = before.__array_interface__["data"][0]
    lam = state.lambda_
    lam_ptr = lam.__array_interface__["data"][0]
    assert not before.flags.writeable and not before.flags.owndata
    r = tendril.solve(state)
    after = state.displacement
    assert after.__array_interface__["data"][0] == ptr
    assert np.abs(before).max() > 5  # the view taken before the solve sees the new displacement
    with pytest.raises(ValueError):
        before[0, 0] = 1.0
    r_lambda = r.last.lambda_[0]
    # a result's arrays keep the result alive
    eff = r.last.effector
    w = r.compliance
    del r
    gc.collect()
    assert eff.shape == (1, 3) and np.isfinite(eff).all()
    assert w.shape == (4, 4) and w[3, 3] > 0
    # the multipliers' view taken before the solve is the same storage and shows the tension it found
    assert state.lambda_.__array_interface__["data"][0] == lam_ptr
    assert lam[0] == r_lambda and lam[0] > 100


def test_compliance_blocks():
    state = tendril.Model(tendril.Scene.load(FINGER_INVERSE)).make_state()
    r = tendril.solve(state)
    w = r.compliance
    assert r.w_ea.shape == (3, 1) and r.w_aa.shape == (1, 1) and r.w_sa.shape == (0, 1)
    np.testing.assert_array_equal(r.w_ea, w[0:3, 3:4])
    np.testing.assert_array_equal(r.w_aa, w[3:4, 3:4])
    # the blocks are views of W, not copies
    assert r.w_ea.__array_interface__["data"][0] == w[0:3, 3:4].__array_interface__["data"][0]
    assert np.shares_memory(r.w_aa, w)
    j = tendril.kinematic_jacobian(state)
    np.testing.assert_allclose(j, r.w_ea / r.w_aa[0, 0], rtol=1e-12)


# ---- batches ----

def test_batch_equals_sequential_solves():
    model = tendril.Model(tendril.Scene.load(FINGER))
    values = np.array([[2.0], [4.0], [6.0], [8.0]])
    cold = tendril.run_batch(model, "forward", [0], values, chain_length=1, threads=2)
    warm = tendril.run_batch(model, "forward", [0], values, chain_length=4, threads=1)
    assert cold["converged"].all() and warm["converged"].all()
    for s, v in enumerate(values[:, 0]):
        st = model.make_state()
        r = tendril.solve_forward(st, [v])
        np.testing.assert_array_equal(cold["effector"][s], r.last.effector[0])
        assert cold["lambda"][s, 0] == r.last.lambda_[0]
    np.testing.assert_allclose(warm["effector"], cold["effector"], atol=1e-6)


def test_solves_release_the_gil():
    model = tendril.Model(tendril.Scene.load(FINGER))
    values = np.linspace(0.5, 12, 120).reshape(-1, 1)
    span = {}

    def work():
        span["start"] = time.perf_counter()
        tendril.run_batch(model, "forward", [0], values, chain_length=1, threads=1)
        span["end"] = time.perf_counter()

    t = threading.Thread(target=work)
    ticks = []
    t.start()
    while t.is_alive():
        ticks.append(time.perf_counter())
    t.join()
    duration = span["end"] - span["start"]
    assert duration > 0.05
    middle = [x for x in ticks if span["start"] + 0.25 * duration < x < span["start"] + 0.75 * duration]
    # with the GIL held by the batch this thread could not run at all in its middle half
    assert len(middle) > 100, (len(ticks), duration)


# ---- bad input ----

def test_bad_input_raises_tendril_errors_naming_the_input():
    model = tendril.Model(tendril.Scene.load(FINGER_INVERSE))
    state = model.make_state()
    with pytest.raises(tendril.InputError, match="2 goals for 1 effectors"):
        tendril.solve_inverse(state, np.zeros((2, 3)))
    with pytest.raises(tendril.InputError, match=r"expected shape \(n, 3\)"):
        tendril.solve_inverse(state, np.zeros((1, 4)))
    with pytest.raises(tendril.InputError, match="expected numbers"):
        tendril.solve_inverse(state, np.array([["a", "b", "c"]]))
    with pytest.raises(tendril.InputError, match="not finite"):
        tendril.solve_inverse(state, [[np.nan, 0, 0]])
    with pytest.raises(tendril.InputError, match="non-finite"):
        state.set_displacement(np.full((model.n_nodes, 3), np.inf))
    with pytest.raises(tendril.InputError, match="1 values|expected shape"):
        tendril.solve_forward(state, [1.0, 2.0])
    with pytest.raises(tendril.UsageError, match="no actuator named 'cabel'"):
        state.set_actuation("cabel", 1.0)
    with pytest.raises(tendril.InputError, match="task"):
        tendril.solve(state, "inversе")  # a Cyrillic e
    with pytest.raises(tendril.InputError, match="goals is 3 x 2"):
        tendril.run_batch(model, "inverse", [], None, np.zeros((3, 2)))
    # an unknown option name in a scene dict: the loader names it
    bad = finger_dict()
    bad["solver"]["tolerence"] = 1e-9
    with pytest.raises(tendril.InputError, match="tolerence"):
        tendril.Scene.from_dict(bad)
    bad = finger_dict()
    bad["material"]["poissonRatio"] = float("nan")
    with pytest.raises(tendril.InputError, match="not JSON compliant"):  # never handed over as a silent value
        tendril.Scene.from_dict(bad)
    nodes, tets = box_mesh(1, 1, 1, (1, 1, 1))
    with pytest.raises(tendril.InputError, match="tets"):
        tendril.Scene.from_dict({"material": {"youngModulus": 1, "poissonRatio": 0.3}, "fixed": [{"nodes": [0]}]},
                                nodes=nodes, tets=tets.astype(float))
    tets[0, 0] = 99
    with pytest.raises(tendril.InputError, match=r"tets\[0\]\[0\] = 99"):
        tendril.Scene.from_dict({"material": {"youngModulus": 1, "poissonRatio": 0.3}, "fixed": [{"nodes": [0]}]},
                                nodes=nodes, tets=tets)
    assert issubclass(tendril.InputError, tendril.Error) and issubclass(tendril.Error, RuntimeError)
    # an index of the wrong type, a value for an actuator the inverse task finds, an empty batch
    with pytest.raises(tendril.InputError, match="name .str. or index .int."):
        state.set_goal(0.5, [0, 0, 0])
    with pytest.raises(tendril.UsageError, match="out of range"):
        state.set_goal(3, [0, 0, 0])
    with pytest.raises(tendril.UsageError, match="out of range"):
        state.set_goal(2**70, [0, 0, 0])
    nodes, tets = box_mesh(1, 1, 1, (1, 1, 1))
    small = {"material": {"youngModulus": 1, "poissonRatio": 0.3}, "fixed": [{"nodes": [0, 1, 2, 3]}]}
    with pytest.raises(tendril.InputError, match="integer tags"):
        tendril.Scene.from_dict(small, nodes=nodes, tets=tets, regions=[0.5] * len(tets))
    with pytest.raises(tendril.InputError, match="give those too"):
        tendril.Scene.from_dict(finger_dict(), regions=[1])
    with pytest.raises(tendril.InputError, match="no valueType"):
        state.set_actuation("cable", 2.0)
    with pytest.raises(tendril.InputError, match="no samples"):
        tendril.run_batch(tendril.Model(tendril.Scene.load(FINGER)), "forward", [0])
    with pytest.raises(tendril.UsageError, match="no constrained solve"):
        tendril.kinematic_jacobian(model.make_state())
    # numpy values in a scene dict are taken as numbers; an object that is not a value is refused
    d = finger_dict()
    d["gravity"] = np.array([0.0, -9810.0, 0.0])
    d["material"]["youngModulus"] = np.float64(600)
    a = tendril.Model(tendril.Scene.from_dict(d)).make_state()
    b = tendril.Model(tendril.Scene.load(FINGER)).make_state()
    tendril.solve(a)
    tendril.solve(b)
    np.testing.assert_array_equal(a.displacement, b.displacement)
    d["material"]["youngModulus"] = object()
    with pytest.raises(tendril.InputError, match="not a scene value"):
        tendril.Scene.from_dict(d)


def test_a_state_serves_one_thread_at_a_time():
    """Solves release the GIL: a second thread's call on a State in use is refused, never a race."""
    model = tendril.Model(tendril.Scene.load(FINGER))
    state = model.make_state()
    errors, solved, done = [], [], threading.Event()

    def solve_many():
        try:
            for v in np.linspace(0.5, 12, 200):
                try:
                    solved.append(tendril.solve_forward(state, [v]).converged)
                except tendril.UsageError:
                    pass  # the other thread held the State at that moment: refused too, not raced
        finally:
            done.set()

    t = threading.Thread(target=solve_many)
    t.start()
    deadline = time.perf_counter() + 120
    while not done.is_set() and time.perf_counter() < deadline:
        try:
            state.clear_inputs()
        except tendril.UsageError as e:
            errors.append(str(e))
    t.join(timeout=10)
    assert done.is_set()
    assert errors and "in use by another call" in errors[0]
    assert solved and all(solved)


def test_state_keeps_its_model_alive():
    model = tendril.Model(tendril.Scene.load(FINGER))
    state = model.make_state()
    del model
    gc.collect()
    r = tendril.solve(state)
    assert r.converged
    assert state.model.n_nodes == state.displacement.shape[0]


def test_batch_equals_the_command_lines_sweep(tmp_path):
    """scenes/finger/workspace.yaml: tendril sweep's rows against run_batch with the sweep's chains
    (1,000 samples, grid, chains of 100), every tip position and tension to the last digit."""
    scene = os.path.join(SOURCE, "scenes", "finger", "workspace.yaml")
    subprocess.run([CLI, "sweep", scene, "--out", str(tmp_path / "sw"), "-q"], check=True, capture_output=True)
    with open(tmp_path / "sw" / "results.csv") as f:
        rows = list(csv.DictReader(f))
    model = tendril.Model(tendril.Scene.load(scene))
    values = np.array([[float(r["cable.input"])] for r in rows])
    np.testing.assert_allclose(values[:, 0], np.linspace(0, 15, 1000), atol=1e-12)  # the grid, as the CLI wrote it
    out = tendril.run_batch(model, "forward", [0], values, chains=[list(range(c, c + 100)) for c in range(0, 1000, 100)])
    tip = np.array([[float(r["tip.x"]), float(r["tip.y"]), float(r["tip.z"])] for r in rows])
    np.testing.assert_array_equal(out["effector"], tip)
    np.testing.assert_array_equal(out["lambda"][:, 0], [float(r["cable.lambda"]) for r in rows])
    np.testing.assert_array_equal(out["iterations"], [int(r["iterations"]) for r in rows])


def test_stages_in_order_are_the_steps_modes_steps():
    text = open(FINGER_INVERSE).read().replace("stepsPerGoal: 10", "stepsPerGoal: 3")
    model = tendril.Model(tendril.Scene.parse(text, os.path.dirname(FINGER_INVERSE)))
    a, b = model.make_state(), model.make_state()
    r = tendril.solve_inverse(a, [[-110, 14, 7.5]], "steps")
    assert len(r) == 3 and not r.diverged, r.status
    b.set_goal("tip", [-110, 14, 7.5])
    with pytest.raises(tendril.UsageError):
        tendril.stages.factorize(b)
    tendril.stages.begin(b, "inverse")
    for k in range(3):
        tendril.stages.evaluate(b)
        for stage in ("factorize", "free_motion", "constraint_rows", "compliance", "qp", "correction"):
            getattr(tendril.stages, stage)(b)
        assert tendril.stages.evaluate(b) == r[k].residual
    np.testing.assert_array_equal(a.displacement, b.displacement)
    np.testing.assert_array_equal(a.lambda_, b.lambda_)


def test_dynamic_scene_equals_the_command_line(tmp_path):
    """scenes/finger/finger-dynamic.yaml (1,000 semi-implicit steps): every step's time, tip and
    tension against trajectory.csv, the final displacement against displacements.csv."""
    scene = os.path.join(SOURCE, "scenes", "finger", "finger-dynamic.yaml")
    u_cli, _ = cli_run(scene, tmp_path / "cli")
    rows = trajectory(tmp_path / "cli")
    state = tendril.Model(tendril.Scene.load(scene)).make_state()
    r = tendril.solve(state)
    assert r.task == "dynamic" and len(r) == len(rows) == 1000
    np.testing.assert_array_equal(state.displacement, u_cli)
    for sample, row in zip(r, rows):
        assert sample.time == float(row["time"])
        assert sample.effector[0, 1] == float(row["tip.y"])
        assert sample.lambda_[0] == float(row["cable.lambda"])


def test_run_sweep_writes_what_the_command_line_writes(tmp_path):
    scene = os.path.join(SOURCE, "scenes", "finger", "workspace.yaml")
    subprocess.run([CLI, "sweep", scene, "--out", str(tmp_path / "cli"), "-q"], check=True, capture_output=True)
    summary = tendril.run_sweep(scene, str(tmp_path / "py"), threads=2)
    assert (summary.samples, summary.computed, summary.resumed, summary.converged) == (1000, 1000, 0, 1000)
    assert (tmp_path / "py" / "results.csv").read_bytes() == (tmp_path / "cli" / "results.csv").read_bytes()
    # run again into the same folder: everything is resumed, nothing recomputed
    again = tendril.run_sweep(scene, str(tmp_path / "py"))
    assert (again.computed, again.resumed) == (0, 1000)


def test_type_stubs_cover_the_module():
    """python/tendril.pyi (copied beside the module) declares every public name and member."""
    import ast
    stub_path = os.path.join(os.path.dirname(tendril.__file__), "tendril.pyi")
    tree = ast.parse(open(stub_path).read())
    classes = {n.name: {b.name for b in n.body if isinstance(b, ast.FunctionDef)} for n in tree.body
               if isinstance(n, ast.ClassDef)}
    functions = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
    missing = []
    for name in (n for n in dir(tendril) if not n.startswith("_")):
        obj = getattr(tendril, name)
        if name in classes:
            if isinstance(obj, type) and issubclass(obj, BaseException):
                continue
            missing += [f"{name}.{a}" for a in dir(obj) if not a.startswith("_") and a not in classes[name]]
        elif name not in functions:
            missing.append(name)
    assert not missing, missing
