"""The PD strike of ``hammer simulate`` stepped in MuJoCo on the exported scene.

The scene is ``hammer_gym.export_mjcf`` (the project's own FR3, hammer and load-cell configs) and
the strike is ``hammer_gym.strike_plan`` (``configs/strike.toml``'s plan and the Table 1 gains at
1 kHz, zero-order hold), run through the same torque interface as ``hammer simulate``
(``sim.toml``: low-pass, rate limiter, torque limits on the PD command, then gravity
compensation g(q) of the arm and hammer, here MuJoCo's RNE at zero velocity). Not in MuJoCo: the
gearbox and the joint-torque sensors (``docs/benchmarks.md``). The gripped hammer starts at the
grip's static sag, the plate at rest on its spring.

Convergence: the strike is run at dt = 1e-4 s and at halved steps; the converged step is the
coarsest dt at which halving it changes the impact's peak load-cell force (the largest reading
within 5 ms of the first contact, sampled at every physics step) by less than 1 %. The peak over
the whole strike is reported too: a gripped hammer can strike the plate again later, and that
restrike's size is sensitive to the step. Then the strike
at that dt is timed (single thread, the 1 kHz controller in Python, ``mujoco.mj_step`` over the
substeps of each tick; min of ``--repeats``), beside ``hammer_gym.simulate`` on the same configs
(the min of ``--our-repeats``: its strike is some 40 times shorter, so it gets more samples of
the same machine).

    python scripts/mujoco_strike.py [--config DIR] [--repeats 3] [--our-repeats 30] [--json FILE]
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

import hammer_gym  # noqa: E402

TOL = 0.01
DT0 = 1e-4
MAX_HALVINGS = 6
PULSE_THRESHOLD_N = 0.5  # as the simulator's first-pulse impulse
IMPACT_WINDOW_S = 5e-3  # the impact's peak: within this long of the first contact


class Strike:
    """The scene at one dt, the plan, and the torque interface of ``sim.toml``."""

    def __init__(self, xml: str, plan: dict[str, Any], dt: float) -> None:
        self.m = mujoco.MjModel.from_xml_string(xml)
        self.m.opt.timestep = dt
        self.p = plan
        period = plan["control_period"]
        self.nsub = round(period / dt)
        if abs(self.nsub * dt - period) > 1e-12:
            raise ValueError(f"dt: expected a divisor of {period} s, found {dt}")
        fc = plan["lowpass_cutoff_hz"]
        g = 2 * np.pi * period * fc
        self.alpha = g / (g + 1) if 0 < fc < 1000 else 1.0
        j = mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_JOINT, "loadcell")
        self.iq, self.iv = self.m.jnt_qposadr[j], self.m.jnt_dofadr[j]
        self.k, self.c = self.m.jnt_stiffness[j], self.m.dof_damping[self.iv]
        self.scratch = mujoco.MjData(self.m)
        self.bias = np.zeros(self.m.nv)

    def gravity(self, qpos: np.ndarray) -> np.ndarray:
        """Generalized gravity force of the whole scene at ``qpos`` (zero velocity)."""
        d = self.scratch
        d.qpos[:] = qpos
        mujoco.mj_kinematics(self.m, d)
        mujoco.mj_comPos(self.m, d)
        mujoco.mj_rne(self.m, d, 0, self.bias)
        return self.bias

    def reset(self) -> mujoco.MjData:
        """Impact posture at rest; a gripped hammer at its static sag, the plate at rest."""
        d = mujoco.MjData(self.m)
        mujoco.mj_resetDataKeyframe(
            self.m, d, mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_KEY, "impact")
        )
        g = mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_JOINT, "grip")
        if g >= 0:
            ia, iv = self.m.jnt_qposadr[g], self.m.jnt_dofadr[g]
            for _ in range(50):  # k theta = -bias(theta): a contraction for a stiff grip
                d.qpos[ia] = -self.gravity(d.qpos)[iv] / self.m.jnt_stiffness[g]
        mujoco.mj_forward(self.m, d)
        return d

    def command(self, k: int, d: mujoco.MjData, last: np.ndarray) -> np.ndarray:
        """The motor torques of tick ``k``; updates ``last`` (the command without gravity)."""
        p = self.p
        q, qd = d.qpos[:7], d.qvel[:7]
        tau = p["kp"] * (p["q_des"][k] - q) + p["kd"] * (p["qd_des"][k] - qd)
        tau = self.alpha * tau + (1 - self.alpha) * last
        if p["rate_limiter"]:
            tau = np.clip(tau, last - p["max_delta"], last + p["max_delta"])
        if p["torque_limits"]:
            tau = np.clip(tau, -p["tau_max"], p["tau_max"])
        last[:] = tau
        if p["gravity_compensation"]:
            tau = tau + self.gravity(d.qpos)[:7]
        return tau

    def run(self) -> dict[str, Any]:
        """One strike, sampling the load-cell reading after every physics step."""
        m, d, n = self.m, self.reset(), len(self.p["t"])
        dt = m.opt.timestep
        force = np.empty(n * self.nsub)
        last = np.zeros(7)
        i = 0
        for k in range(n):
            d.ctrl[:] = self.command(k, d, last)
            for _ in range(self.nsub):
                mujoco.mj_step(m, d)
                force[i] = -self.k * d.qpos[self.iq] - self.c * d.qvel[self.iv]
                i += 1
        if not np.all(np.isfinite(force)):
            return {"dt": dt, "stable": False}
        above = np.flatnonzero(force > PULSE_THRESHOLD_N)
        pulse, impact_peak = 0.0, float("nan")
        if above.size:
            window = force[above[0] : above[0] + round(IMPACT_WINDOW_S / dt)]
            impact_peak = float(window.max())
            first = above[0]
            below = np.flatnonzero(force[first:] <= PULSE_THRESHOLD_N)
            end = first + (below[0] if below.size else force.size - first)
            pulse = float(force[first:end].sum() * dt)
        return {
            "dt": dt,
            "stable": True,
            "steps": int(force.size),
            "impact_peak_N": impact_peak,
            "peak_force_N": float(force.max()),
            "impulse_first_pulse_Ns": pulse,
            "contact_time_s": None if not above.size else float((above[0] + 1) * dt),
        }

    def time_strike(self) -> float:
        """Wall time (s) of one strike: controller per tick, ``mj_step`` over its substeps."""
        m, d, n = self.m, self.reset(), len(self.p["t"])
        last = np.zeros(7)
        start = time.perf_counter()
        for k in range(n):
            d.ctrl[:] = self.command(k, d, last)
            mujoco.mj_step(m, d, self.nsub)
        return time.perf_counter() - start


def converge(xml: str, plan: dict[str, Any]) -> tuple[list[dict[str, Any]], dict[str, Any] | None]:
    """Rows from dt = DT0, halving until that changes the peak force by < TOL; the converged row."""
    rows: list[dict[str, Any]] = []
    dt = DT0
    for _ in range(MAX_HALVINGS + 1):
        row = Strike(xml, plan, dt).run()
        rows.append(row)
        shown = "unstable"
        if row["stable"]:
            shown = f"impact peak {row['impact_peak_N']:.2f} N, "
            shown += f"strike peak {row['peak_force_N']:.2f} N, "
            shown += f"first pulse {row['impulse_first_pulse_Ns']:.5f} N s"
        print(f"dt {dt:.4g} s: {shown}", flush=True)
        if len(rows) >= 2 and rows[-2]["stable"] and row["stable"]:
            change = abs(row["impact_peak_N"] - rows[-2]["impact_peak_N"]) / row["impact_peak_N"]
            rows[-2]["peak_change_on_halving"] = change
            if change < TOL:
                return rows, rows[-2]
        dt /= 2
    return rows, None


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", type=Path, help="config directory (default: the embedded one)")
    ap.add_argument("--repeats", type=int, default=3, help="timed MuJoCo strikes (the min)")
    ap.add_argument(
        "--our-repeats",
        type=int,
        default=30,
        help="timed hammer_gym strikes (the min; each takes about 10 ms, so three would sample"
        " only 30 ms of a shared machine against MuJoCo's 1.5 s)",
    )
    ap.add_argument("--json", type=Path, help="also write the results here")
    a = ap.parse_args()
    xml = hammer_gym.export_mjcf(a.config)
    plan = hammer_gym.strike_plan(a.config)
    rows, best = converge(xml, plan)
    if best is None:
        raise SystemExit(f"the impact peak did not converge to {TOL:.0%} by dt {rows[-1]['dt']:g}")
    strike = Strike(xml, plan, best["dt"])
    wall = min(strike.time_strike() for _ in range(a.repeats))
    runs = (hammer_gym.simulate(a.config) for _ in range(a.our_repeats))
    ours = min(runs, key=lambda s: s["wall_s"])
    out = {
        "mujoco": mujoco.__version__,
        "python": platform.python_version(),
        "cpu": platform.processor() or platform.machine(),
        "tolerance": TOL,
        "rows": rows,
        "converged_dt": best["dt"],
        "mujoco_strike_ms": wall * 1e3,
        "mujoco_impact_peak_N": best["impact_peak_N"],
        "mujoco_peak_force_N": best["peak_force_N"],
        "hammer_gym_strike_ms": ours["wall_s"] * 1e3,
        "hammer_gym_peak_force_N": ours["peak_force_N"],
        "ratio_mujoco_over_hammer_gym": wall / ours["wall_s"],
    }
    print(
        f"MuJoCo {mujoco.__version__}: converged dt {best['dt']:.4g} s (halving changes the"
        f" impact peak by {best['peak_change_on_halving']:.2%}): impact peak"
        f" {best['impact_peak_N']:.2f} N, strike peak {best['peak_force_N']:.2f} N,"
        f" {wall * 1e3:.1f} ms per strike (min of {a.repeats})"
    )
    print(
        f"hammer_gym.simulate: peak {ours['peak_force_N']:.2f} N, {ours['wall_s'] * 1e3:.1f} ms"
        f" per strike (min of {a.our_repeats}); MuJoCo / hammer-gym ="
        f" {out['ratio_mujoco_over_hammer_gym']:.1f}"
    )
    if a.json:
        a.json.write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
