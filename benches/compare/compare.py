#!/usr/bin/env python3
"""How close `arm plan` comes to the time-optimal references: ruckig for joint moves, toppra
for lines. A comparison for docs/planning.md, never part of the product or of `cargo test`.

    python3 -m venv /tmp/venv && /tmp/venv/bin/pip install ruckig toppra numpy scipy
    cargo build --release
    /tmp/venv/bin/python benches/compare/compare.py [--cases 200] [--seed 1] [--only fly]

Joint moves: random rest-to-rest moves within the joint limits, planned by `arm plan` and by
ruckig under the same per-joint speed, acceleration and jerk limits. Ruckig's time
synchronization (every joint finishes together, each on its own curve) is the true optimum;
its phase synchronization keeps the straight joint-space line, as `moveJ` does.

Lines: random `moveL`s in the workspace with the linear caps lifted so that the joints bind.
`arm plan --csv` gives the joint path each line follows; toppra times the same path under the
joints' speed and acceleration limits, without jerk. With a jerk limit so high it never binds,
the two solve the same problem; with the default jerk the gap is the cost of smoothness.

Fly chains: random chains of 3 to 5 `moveJ`s with `fly` on every intermediate point, from
rest to rest. The reference times each piece with ruckig (time-synchronized) from (point,
velocity, acceleration 0) to the next, the passing velocities chosen by derivative-free
optimizers (Powell from rest and from a guess, then Nelder-Mead from the better) over the
chain's total time. Also the same chain without `fly` (stop and go); reported: the ratio to
the reference and how many chains were slower than stop and go.

The arm's limits and the default jerk are read from the sources (src/robot/zju1.rs,
src/lang/mission.rs), their one home, not copied here.
"""

import argparse
import csv
import json
import math
import pathlib
import random
import re
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[2]
# The binary compared, `--arm` to use another (a copy, so that a build cannot change it mid-run).
ARM_PATH = [ROOT / "target" / "release" / "arm"]


def constant(path, name):
    """A `const NAME: f64 = value;` of a Rust source file."""
    text = (ROOT / path).read_text()
    match = re.search(rf"const {name}: f64 = ([0-9.eE+-]+);", text)
    if not match:
        sys.exit(f"{path}: no constant {name}")
    return float(match.group(1))


def position_limits():
    """The joints' symmetric position ranges (+-deg), from the robot model."""
    text = (ROOT / "src/robot/zju1.rs").read_text()
    match = re.search(r"const RANGE_DEG: \[f64; DOF\] = \[(.*?)\];", text, re.S)
    if not match:
        sys.exit("src/robot/zju1.rs: no RANGE_DEG")
    return [(-float(v), float(v)) for v in match.group(1).split(",")]


V = constant("src/robot/zju1.rs", "MAX_SPEED_DEG")
A = constant("src/robot/zju1.rs", "MAX_ACCEL_DEG")
J = constant("src/lang/mission.rs", "DEFAULT_JOINT_JERK_DEG")
RANGES = position_limits()


def plan(script, csv_path=None):
    """`arm plan --json` of a script: the parsed report."""
    with tempfile.NamedTemporaryFile("w", suffix=".arm", delete=False) as f:
        f.write(script)
        name = f.name
    args = [str(ARM_PATH[0]), "plan", name, "--json"]
    if csv_path:
        args += ["--csv", csv_path]
    out = subprocess.run(args, capture_output=True, text=True)
    pathlib.Path(name).unlink()
    if out.returncode not in (0, 1):
        sys.exit(f"arm plan failed: {out.stderr}")
    return json.loads(out.stdout)


def joints(q):
    return "j(" + ", ".join(f"{v:.3f}" for v in q) + ")"


def ruckig_duration(start, end, jerk, phase):
    from ruckig import InputParameter, Result, Ruckig, Synchronization, Trajectory

    otg = Ruckig(6)
    inp = InputParameter(6)
    inp.current_position = [math.radians(v) for v in start]
    inp.target_position = [math.radians(v) for v in end]
    inp.current_velocity = inp.current_acceleration = [0.0] * 6
    inp.target_velocity = inp.target_acceleration = [0.0] * 6
    inp.max_velocity = [math.radians(V)] * 6
    inp.max_acceleration = [math.radians(A)] * 6
    inp.max_jerk = [math.radians(jerk)] * 6
    if phase:
        inp.synchronization = Synchronization.Phase
    trajectory = Trajectory(6)
    result = otg.calculate(inp, trajectory)
    if result not in (Result.Working, Result.Finished):
        sys.exit(f"ruckig: {result}")
    return trajectory.duration


def joint_moves(rng, cases, jerk):
    ratios_time, ratios_phase = [], []
    for _ in range(cases):
        # Rounded as the script writes them, so both planners get the same move.
        start = [round(rng.uniform(lo * 0.9, hi * 0.9), 3) for lo, hi in RANGES]
        end = [round(rng.uniform(lo * 0.9, hi * 0.9), 3) for lo, hi in RANGES]
        script = f"jerk joint {jerk}deg/s^3\nmoveJ {joints(start)}\nmoveJ {joints(end)}\n"
        report = plan(script)
        ours = report["segments"][-1]["duration_s"]
        ratios_time.append(ours / ruckig_duration(start, end, jerk, phase=False))
        ratios_phase.append(ours / ruckig_duration(start, end, jerk, phase=True))
    return ratios_time, ratios_phase


def line_samples(path):
    """Joint positions (rad) and tool positions (mm) of the moveL rows of a plan's CSV."""
    with open(path) as f:
        rows = list(csv.DictReader(f))
    # The line is the last statement of the script.
    last = max(int(r["line"]) for r in rows)
    rows = [r for r in rows if int(r["line"]) == last]
    q = [[math.radians(float(r[f"q{k}"])) for k in range(1, 7)] for r in rows]
    p = [[float(r[c]) for c in ("x", "y", "z")] for r in rows]
    return q, p


def toppra_duration(q, p):
    import numpy as np
    import toppra as ta
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    ta.setup_logging("CRITICAL")
    # Arc length along the tool line as the path parameter, the joint path resampled evenly
    # along it (the 1 ms samples crowd where the line is slow).
    s = [0.0]
    for k in range(1, len(p)):
        s.append(s[-1] + math.dist(p[k], p[k - 1]))
    q = np.array(q)
    even = np.linspace(0.0, s[-1], 301)
    path = ta.SplineInterpolator(even, np.column_stack([np.interp(even, s, q[:, j]) for j in range(6)]))
    vlim = np.array([[-math.radians(V), math.radians(V)]] * 6)
    alim = np.array([[-math.radians(A), math.radians(A)]] * 6)
    instance = algo.TOPPRA(
        [constraint.JointVelocityConstraint(vlim), constraint.JointAccelerationConstraint(alim)],
        path,
        gridpoints=np.linspace(0.0, s[-1], 1001),
        parametrizer="ParametrizeConstAccel",
    )
    trajectory = instance.compute_trajectory(0, 0)
    return None if trajectory is None else trajectory.duration


def lines(rng, cases, jerk):
    """Ratios to toppra's duration, and to toppra's duration plus the ramp a/j a jerk limit
    adds to a speed change (what a jerk-limited optimum is near)."""
    ratios, ramped, spans, failed = [], [], [], 0
    with tempfile.TemporaryDirectory() as tmp:
        samples = str(pathlib.Path(tmp) / "line.csv")
        for _ in range(50 * cases):
            if len(ratios) == cases:
                break
            a = [rng.uniform(200, 380), rng.uniform(-200, 200), rng.uniform(80, 300)]
            b = [rng.uniform(200, 380), rng.uniform(-200, 200), rng.uniform(80, 300)]
            if math.dist(a, b) < 50:
                continue
            pose = lambda c: f"p({c[0]:.1f}, {c[1]:.1f}, {c[2]:.1f}, 180, 0, 0)"
            script = (
                f"moveJ {pose(a)}\nspeed linear 100000mm/s\naccel linear 10000000mm/s^2\n"
                f"jerk joint {jerk}deg/s^3\nmoveL {pose(b)}\n"
            )
            report = plan(script, samples)
            if not report["ok"]:
                continue
            ours = report["segments"][-1]["duration_s"]
            q, p = line_samples(samples)
            reference = toppra_duration(q, p)
            if reference:
                ratios.append(ours / reference)
                ramped.append(ours / (reference + A / jerk))
                spans.append((math.dist(a, b), ours))
            else:
                failed += 1
    lengths, durations = [x for x, _ in spans], [t for _, t in spans]
    print(
        f"  lines of {min(lengths):.0f} to {max(lengths):.0f} mm taking {min(durations):.2f} to "
        f"{max(durations):.2f} s; toppra could not time {failed} more (left out)"
    )
    return ratios, ramped


def ruckig_piece(start, end, v0, v1):
    """ruckig's time-synchronized duration from (start, v0, 0) to (end, v1, 0) (rad, rad/s), or
    None when it finds none."""
    from ruckig import InputParameter, Result, Ruckig, Trajectory

    otg = Ruckig(6)
    inp = InputParameter(6)
    inp.current_position = list(start)
    inp.target_position = list(end)
    inp.current_velocity = list(v0)
    inp.target_velocity = list(v1)
    inp.current_acceleration = inp.target_acceleration = [0.0] * 6
    inp.max_velocity = [math.radians(V)] * 6
    inp.max_acceleration = [math.radians(A)] * 6
    inp.max_jerk = [math.radians(J)] * 6
    trajectory = Trajectory(6)
    try:
        result = otg.calculate(inp, trajectory)
    except RuntimeError:
        return None
    if result not in (Result.Working, Result.Finished):
        return None
    return trajectory.duration


def reference_chain(points):
    """The reference's best total over passing velocities (rad/s), each piece ruckig's."""
    import numpy as np
    from scipy.optimize import minimize

    q = [[math.radians(v) for v in p] for p in points]
    inner = len(q) - 2
    vmax = math.radians(V)

    def total(x):
        x = np.clip(x, -vmax, vmax)
        vs = [[0.0] * 6] + [list(x[6 * k : 6 * k + 6]) for k in range(inner)] + [[0.0] * 6]
        t = 0.0
        for k in range(len(q) - 1):
            d = ruckig_piece(q[k], q[k + 1], vs[k], vs[k + 1])
            if d is None:
                return 1e6
            t += d
        return t

    # A guess: joints moving the same way on both sides pass at half their speed limit.
    guess = []
    for k in range(1, len(q) - 1):
        for j in range(6):
            a, b = q[k][j] - q[k - 1][j], q[k + 1][j] - q[k][j]
            guess.append(0.5 * vmax * math.copysign(1.0, a) if a * b > 0 else 0.0)
    bounds = [(-vmax, vmax)] * (6 * inner)
    best = None
    for x0 in (np.zeros(6 * inner), np.array(guess)):
        r = minimize(total, x0, method="Powell", bounds=bounds, options={"maxfev": 4000, "xtol": 1e-4})
        if best is None or r.fun < best.fun:
            best = r
    polish = minimize(total, best.x, method="Nelder-Mead", options={"maxfev": 4000, "xatol": 1e-5, "fatol": 1e-7})
    return min(best.fun, polish.fun, total(np.zeros(6 * inner)))


def chain_duration(points, fly):
    """`arm plan`'s duration of the chain through `points`, from rest at the first."""
    tail = " fly" if fly else ""
    script = f"jerk joint {J}deg/s^3\nmoveJ {joints(points[0])}\n"
    for k, p in enumerate(points[1:], start=1):
        script += f"moveJ {joints(p)}{tail if k + 1 < len(points) else ''}\n"
    report = plan(script)
    segments = [s for s in report.get("segments", []) if s["kind"] == "moveJ"]
    if len(segments) != len(points):
        return None
    return sum(s["duration_s"] for s in segments[1:])


def fly_chains(rng, cases):
    ratios, slower, skipped, vs_stop = [], 0, 0, []
    while len(ratios) < cases:
        moves = rng.randint(3, 5)
        points = [[round(rng.uniform(lo * 0.9, hi * 0.9), 3) for lo, hi in RANGES] for _ in range(moves + 1)]
        ours, stop = chain_duration(points, True), chain_duration(points, False)
        if ours is None or stop is None:
            skipped += 1
            continue
        reference = reference_chain(points)
        ratios.append(ours / reference)
        vs_stop.append(ours / stop)
        if ours > stop * (1 + 1e-9):
            slower += 1
    print(f"  chains slower than stop and go: {slower} of {len(ratios)}; not planned (left out): {skipped}")
    summary("fly chains vs stop and go (arm's own)", vs_stop)
    return ratios


def summary(name, ratios):
    ratios = sorted(ratios)
    median = ratios[len(ratios) // 2]
    print(
        f"{name:58} n={len(ratios):4}  min {ratios[0]:.6f}  median {median:.6f}  "
        f"max {ratios[-1]:.6f}"
    )


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=200)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--only", choices=["joints", "lines", "fly"], help="one comparison only")
    parser.add_argument("--arm", default=str(ARM_PATH[0]), help="the arm binary (a copy, while building)")
    args = parser.parse_args()
    ARM_PATH[0] = pathlib.Path(args.arm)
    if not ARM_PATH[0].exists():
        sys.exit("build first: cargo build --release")
    rng = random.Random(args.seed)
    print(f"limits: {V} deg/s, {A} deg/s^2, default jerk {J} deg/s^3; ratio = arm / reference")
    if args.only in (None, "joints"):
        time_sync, phase_sync = joint_moves(rng, args.cases, J)
        summary("moveJ vs ruckig, time-synchronized (the optimum)", time_sync)
        summary("moveJ vs ruckig, phase-synchronized (straight in joints)", phase_sync)
    if args.only in (None, "lines"):
        free = 1e9
        print()
        summary("moveL, jerk not binding, vs toppra (same problem)", lines(rng, args.cases, free)[0])
        jerked, ramped = lines(rng, args.cases, J)
        summary(f"moveL, jerk {J:g} deg/s^3, vs toppra (no jerk limit)", jerked)
        summary(f"moveL, jerk {J:g} deg/s^3, vs toppra + a/j ({A / J:g} s)", ramped)
    if args.only in (None, "fly"):
        print()
        # Its own generator, so that the chains do not depend on which comparisons ran before.
        summary("fly chains of 3-5 moveJ vs ruckig per piece, best passing velocities", fly_chains(random.Random(args.seed), args.cases))


if __name__ == "__main__":
    main()
