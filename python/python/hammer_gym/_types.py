"""Pure-Python types shared by the stubs and the public modules."""

from typing import TypedDict


class StrikeSummary(TypedDict):
    """What :func:`hammer_gym.simulate` returns (the keys of ``hammer simulate``'s summary.json).

    Attributes:
        peak_force_N: largest load-cell reading (N).
        impulse_Ns: impulse of the first load pulse, from the first reading above 0.5 N to the
            first return below it (N s).
        impulse_total_Ns: impulse of the positive reading over the whole strike (N s).
        peak_tau_Nm: per joint (7 values), the peak of ``|tau_J - g(q)|`` from the strike phase
            on (N m).
        contact_time_s: time of the first reading above 0.5 N (s), or None without contact.
        coarse_steps: coarse physics steps taken.
        fine_steps: fine physics steps taken.
        contact_steps: resting-contact physics steps taken.
        flight_steps: free-flight (RK4) steps of the analytic model.
        wall_s: wall-clock time of the strike (s); the only figure that varies between runs.
    """

    peak_force_N: float
    impulse_Ns: float
    impulse_total_Ns: float
    peak_tau_Nm: list[float]
    contact_time_s: float | None
    coarse_steps: int
    fine_steps: int
    contact_steps: int
    flight_steps: int
    wall_s: float
