"""The held-out evaluations of a training run: one episode of the tick or closed-loop env, one
strike of a pulse env, their mean figures, and the closed loop's comparison with B and its table."""

from __future__ import annotations

from typing import Any

import numpy as np


def evaluate(env: Any, policy: Any | None, seed: int) -> tuple[float, dict[str, Any]]:
    """One episode of the tick env ``env`` (seed ``seed``) with ``policy.predict(obs,
    deterministic=True)``, or with zero extra torque if ``policy`` is None; returns the episode
    return and the final info (peaks, force, impulse)."""
    obs, _ = env.reset(seed=seed)
    total = 0.0
    while True:
        if policy is None:
            action = np.zeros(env.action_space.shape, dtype=np.float32)
        else:
            action, _ = policy.predict(obs, deterministic=True)
        obs, reward, terminated, truncated, info = env.step(action)
        total += reward
        if terminated or truncated:
            return total, info


def evaluate_pulse(env: Any, policy: Any | None, seed: int) -> tuple[float, dict[str, Any]]:
    """One strike of the pulse env ``env`` (seed ``seed``) with the deterministic policy, or the
    base preset (action 0) if ``policy`` is None; returns (reward, info) with ``info["action"]``."""
    obs, _ = env.reset(seed=seed)
    if policy is None:
        action = np.zeros(env.action_space.shape, dtype=np.float32)
    else:
        action, _ = policy.predict(obs, deterministic=True)
    _, reward, _, _, info = env.step(action)
    info["action"] = [float(a) for a in np.asarray(action).ravel()]
    return float(reward), info


def figures(runs: list[tuple[float, dict[str, Any]]]) -> dict[str, Any]:
    """The mean figures of the evaluation strikes (and each strike's)."""
    rets = [r for r, _ in runs]
    tau = np.array([i["peak_tau_Nm"] for _, i in runs], dtype=np.float64)
    force = np.array([float(i["peak_force_N"]) for _, i in runs])
    out: dict[str, Any] = {
        "return": float(np.mean(rets)),
        "returns": rets,
        "peak_tau_Nm": tau.mean(axis=0).tolist(),
        "peak_force_N": float(force.mean()),
        "impulse_Ns": float(np.mean([float(i["impulse_Ns"]) for _, i in runs])),
    }
    if "peak_tau_reaction_Nm" in runs[0][1]:
        reaction = np.array([i["peak_tau_reaction_Nm"] for _, i in runs], dtype=np.float64)
        out["peak_tau_reaction_Nm"] = reaction.mean(axis=0).tolist()
        out["peak_force_N_each"] = force.tolist()
    first = runs[0][1]
    if "action" in first:
        out["action"] = first["action"]
        out["speed_m_s"] = float(first["speed_m_s"])
        out["force_error"] = [float(i["force_error"]) for _, i in runs]
    return out


def closed_loop_comparison(baseline: dict[str, Any], best: dict[str, Any]) -> dict[str, Any]:
    """B (zero actions) against the best closed-loop policy on the held-out strikes: the mean
    peaks of joints 4 and 7 over the reaction window and over M2 and M3 (N m), the mean force
    (N), each relative to B's, and whether the force is within 2 % of B's."""

    def row(f: dict[str, Any]) -> dict[str, Any]:
        return {
            "tau4_reaction_Nm": f["peak_tau_reaction_Nm"][3],
            "tau7_reaction_Nm": f["peak_tau_reaction_Nm"][6],
            "tau4_m2m3_Nm": f["peak_tau_Nm"][3],
            "tau7_m2m3_Nm": f["peak_tau_Nm"][6],
            "peak_force_N": f["peak_force_N"],
            "return": f["return"],
        }

    rows = {"B": row(baseline), "learned": row(best)}
    for k in ("tau4_reaction_Nm", "tau7_reaction_Nm", "tau4_m2m3_Nm", "tau7_m2m3_Nm"):
        rows["learned"][f"{k}_vs_B"] = rows["learned"][k] / rows["B"][k] - 1.0
    force_vs_b = rows["learned"]["peak_force_N"] / rows["B"]["peak_force_N"] - 1.0
    rows["learned"]["peak_force_N_vs_B"] = force_vs_b
    rows["learned"]["force_within_2pct"] = abs(force_vs_b) <= 0.02
    rows["learned"]["timesteps"] = best["timesteps"]
    return rows


def closed_loop_table(c: dict[str, Any]) -> str:
    """The comparison of :func:`closed_loop_comparison` as a text table."""
    keys = ("tau4_reaction_Nm", "tau7_reaction_Nm", "tau4_m2m3_Nm", "tau7_m2m3_Nm")
    head = "ctrl     | tau4 react | tau7 react | tau4 M2+M3 | tau7 M2+M3 | force N\n"
    lines = [head]
    for name in ("B", "learned"):
        r = c[name]
        cells = []
        for k in keys:
            rel = f" ({100 * r[k + '_vs_B']:+.1f} %)" if name != "B" else ""
            cells.append(f"{r[k]:.2f}{rel}")
        force = f"{r['peak_force_N']:.1f}"
        if name != "B":
            force += f" ({100 * r['peak_force_N_vs_B']:+.2f} %)"
        lines.append(f"{name:<8} | " + " | ".join(cells) + f" | {force}\n")
    return "".join(lines)
