"""Fly a slew plan's command table in Basilisk and report what Basilisk sees.

    python examples/python/fly_in_basilisk.py PLAN.json [--step-ms 1]

`make basilisk` runs it on case B's plan (`pip install bsk`, docs/python.md). A spacecraft hub
with the scenario's inertia starts at the scenario's initial attitude and rates; an external
torque effector is fed, step by step, the plan's command table (breakpoints in the scenario's
time unit, the torque linear between them, a repeated time a jump) as a zero-order hold: over
each Basilisk step the torque is the table's exact mean over that step, so the impulse the
hub receives is the table's. It prints the final attitude error against the scenario's target,
the final rate, and the worst clearance of every keep-out cone over the flown path.

Message timing: the torque message for the step [t_k, t_k+1] is written at t_k, before that
step runs, and the effector runs before the hub in the task (a higher priority), so the hub
integrates each step with that step's torque rather than the previous one's.

The plan's time unit is taken as seconds and its inertia and torques as SI (kg m^2, N m): true
of physical scenarios and of the normalised ones with unit inertia and torque (case B).
"""

import argparse
import json
import math
import sys

import numpy as np
from Basilisk.architecture import messaging
from Basilisk.simulation import extForceTorque, spacecraft
from Basilisk.utilities import RigidBodyKinematics as rbk
from Basilisk.utilities import SimulationBaseClass, macros


def quaternion_of(attitude):
    """A scenario attitude (`quaternion`, scalar last, or `axis` + `angle_deg`) as [x, y, z, w]."""
    if "quaternion" in attitude:
        q = np.asarray(attitude["quaternion"], dtype=float)
    else:
        axis = np.asarray(attitude["axis"], dtype=float)
        axis /= np.linalg.norm(axis)
        half = math.radians(attitude["angle_deg"]) / 2
        q = np.append(axis * math.sin(half), math.cos(half))
    return q / np.linalg.norm(q)


def mrp_of(q):
    """Basilisk's sigma_BN of our body-to-inertial quaternion (the same rotation), short set."""
    if q[3] < 0:
        q = -q
    return q[:3] / (1 + q[3])


def quaternion_of_mrp(sigma):
    beta = rbk.MRP2EP(np.asarray(sigma, dtype=float))  # scalar first
    return np.array([beta[1], beta[2], beta[3], beta[0]])


def table_integral(t, u):
    """The integral from t[0] of the piecewise-linear table, as a function of time."""
    t, u = np.asarray(t, float), np.asarray(u, float)
    steps = np.diff(t)[:, None] * (u[1:] + u[:-1]) / 2
    cumulative = np.vstack([np.zeros(3), np.cumsum(steps, axis=0)])

    def at(x):
        k = int(np.searchsorted(t, x, side="right")) - 1
        k = min(max(k, 0), len(t) - 2)
        while k + 1 < len(t) - 1 and t[k + 1] == t[k]:
            k += 1
        h = t[k + 1] - t[k]
        if h <= 0:
            return cumulative[k]
        s = min(max(x - t[k], 0.0), h)
        slope = (u[k + 1] - u[k]) / h
        return cumulative[k] + u[k] * s + slope * s * s / 2

    return at


def sensors_and_cones(scenario):
    """[(sensor axis in the body, [(name, unit direction, half-angle rad), ...]), ...]."""
    out = []
    if "sensors" in scenario:
        for s in scenario["sensors"]:
            out.append((s["axis"], s.get("keep_out", [])))
    else:
        out.append((scenario.get("sensor_axis", [1, 0, 0]), scenario.get("keep_out", [])))
    return [
        (
            np.asarray(axis, float) / np.linalg.norm(axis),
            [
                (c["name"], np.asarray(c["direction"], float) / np.linalg.norm(c["direction"]), math.radians(c["half_angle_deg"]))
                for c in cones
            ],
        )
        for axis, cones in out
    ]


def fly(plan, step_s):
    scenario = plan["scenario"]
    table = plan["command"]
    t_table = np.asarray(table["t"], float)
    tf = float(t_table[-1])
    # Whole steps to tf exactly: the step nearest the one asked that divides tf (to the ns).
    steps = max(1, int(round(tf / step_s)))
    step_ns = int(round(tf / steps * 1e9))
    step_s = step_ns / 1e9
    inertia = np.asarray(scenario["inertia"], dtype=float)
    inertia = np.diag(inertia) if inertia.ndim == 1 else inertia
    initial = scenario["initial"]
    rates0 = initial.get("rates", [0, 0, 0])
    if "roll" in plan and plan["roll"].get("target_quaternion"):
        target = np.asarray(plan["roll"]["target_quaternion"], float)
    else:
        target = quaternion_of(scenario["target"])
    integral = table_integral(t_table, table["torque"])

    sim = SimulationBaseClass.SimBaseClass()
    process = sim.CreateNewProcess("dynamics")
    process.addTask(sim.CreateNewTask("step", step_ns))
    hub = spacecraft.Spacecraft()
    hub.ModelTag = "spacecraft"
    hub.hub.mHub = 1.0
    hub.hub.IHubPntBc_B = inertia.tolist()
    hub.hub.sigma_BNInit = [[x] for x in mrp_of(quaternion_of(initial))]
    hub.hub.omega_BN_BInit = [[float(x)] for x in rates0]
    torque = extForceTorque.ExtForceTorque()
    torque.ModelTag = "table"
    hub.addDynamicEffector(torque)
    command = messaging.CmdTorqueBodyMsg()
    torque.cmdTorqueInMsg.subscribeTo(command)
    # The effector first (priority 200 > 100), then the hub: each step's torque is read before
    # the hub integrates that step.
    sim.AddModelToTask("step", torque, None, 200)
    sim.AddModelToTask("step", hub, None, 100)

    payload = messaging.CmdTorqueBodyMsgPayload()
    payload.torqueRequestBody = [0.0, 0.0, 0.0]
    command.write(payload)
    sim.InitializeSimulation()

    cones = sensors_and_cones(scenario)
    worst = {name: math.inf for _, cs in cones for name, _, _ in cs}
    for k in range(steps + 1):
        state = hub.scStateOutMsg.read()
        dcm_bn = rbk.MRP2C(np.asarray(state.sigma_BN, float))
        for axis, cs in cones:
            s = dcm_bn.T @ axis
            for name, d, half in cs:
                clearance = math.acos(max(-1.0, min(1.0, float(s @ d)))) - half
                worst[name] = min(worst[name], math.degrees(clearance))
        if k == steps:
            break
        a, b = k * step_s, (k + 1) * step_s
        mean = (integral(min(b, tf)) - integral(a)) / (b - a)
        payload = messaging.CmdTorqueBodyMsgPayload()
        payload.torqueRequestBody = [float(x) for x in mean]
        command.write(payload, k * step_ns)
        sim.ConfigureStopTime((k + 1) * step_ns)
        sim.ExecuteSimulation()
    state = hub.scStateOutMsg.read()
    q = quaternion_of_mrp(state.sigma_BN)
    error_deg = math.degrees(2 * math.acos(min(1.0, abs(float(q @ target)))))
    final_rates = np.asarray(state.omega_BN_B, float)
    target_rates = np.asarray(scenario["target"].get("rates", [0, 0, 0]), float)
    return error_deg, float(np.max(np.abs(final_rates - target_rates))), worst, steps


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("plan")
    p.add_argument("--step-ms", type=float, default=1.0, help="Basilisk's step (default 1 ms)")
    a = p.parse_args()
    with open(a.plan) as f:
        plan = json.load(f)
    if plan.get("stage") != "lgl" or not plan.get("command", {}).get("t"):
        print(f"{a.plan}: expected a plan with a command table (slew refine or slew pipeline)", file=sys.stderr)
        return 2
    error_deg, rate_error, worst, steps = fly(plan, a.step_ms / 1e3)
    print(f"{a.plan}: flown in Basilisk, {steps} steps of {plan['tf'] / steps * 1e3:.4f} ms to tf {plan['tf']:.6f}")
    print(f"  final attitude error {error_deg:.3e} deg, final rate error {rate_error:.3e}")
    for name, c in worst.items():
        print(f"  cone {name}: worst clearance {c:.4f} deg ({'clear' if c >= 0 else 'ENTERED'})")
    ok = error_deg <= 0.01 and all(c >= 0 for c in worst.values())
    print("  within 0.01 deg of the target and clear of every cone" if ok else "  NOT within 0.01 deg and clear")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
