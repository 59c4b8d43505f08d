"""Pure-Python types shared by the stubs and the public modules."""

from typing import Any, TypedDict


class _NoContactWarning(TypedDict, total=False):
    warning: str


class Contact(TypedDict):
    """One head-plate contact, counted by the head's gap to the plate.

    Attributes:
        touch_s: time of the touch (s).
        separation_s: time of the separation (s), or None while the head rests on the plate.
        peak_force_N: largest load-cell reading from the touch to the next touch (N).
    """

    touch_s: float
    separation_s: float | None
    peak_force_N: float


class JointPeaks(TypedDict):
    """Per joint (7 values), a peak of ``|tau_J - g(q)|`` (N m) and its time (s)."""

    peak_tau_Nm: list[float]
    time_s: list[float]


class StrikeSummary(_NoContactWarning):
    """What :func:`hammer_gym.simulate` returns (the keys of ``hammer simulate``'s summary.json).

    Attributes:
        peak_force_N: largest load-cell reading (N).
        impulse_first_pulse_Ns: impulse of the first load pulse, from the first reading above
            0.5 N to the first return below it (N s); experiments and the environments report
            ``impulse_Ns``, the impulse over the 5 ms from the first contact tick.
        impulse_total_Ns: impulse of the positive reading over the whole strike (N s).
        peak_tau_Nm: per joint (7 values), the peak of ``|tau_J - g(q)|`` from the strike phase
            on (N m).
        contact_time_s: time of the first reading above 0.5 N (s), or None without contact.
        coarse_steps: coarse physics steps taken.
        fine_steps: fine physics steps taken.
        contact_steps: resting-contact physics steps taken.
        flight_steps: free-flight (RK4) steps of the analytic model.
        contacts: the head-plate contacts in order (:class:`Contact`).
        first_contact: per joint the peak over the first contact, touch to separation.
        first_hit: per joint the peak over the first hit, the first touch to the next.
        wall_s: wall-clock time of the strike (s); the only figure that varies between runs.
        contact: whether the hammer touched the load cell.
        warning: present only when it never did (the figures are then zero and mean nothing);
            :func:`hammer_gym.simulate` also warns (UserWarning).
    """

    peak_force_N: float
    impulse_first_pulse_Ns: float
    impulse_total_Ns: float
    peak_tau_Nm: list[float]
    contact_time_s: float | None
    coarse_steps: int
    fine_steps: int
    contact_steps: int
    flight_steps: int
    contacts: list[Contact]
    first_contact: JointPeaks
    first_hit: JointPeaks
    wall_s: float
    contact: bool


class TuneCandidate(TypedDict, total=False):
    """One tuned controller in a :class:`TuneReport`.

    Attributes:
        params: the decision variables (``speed_m_s``, ``alpha_Nm``, ``gamma_1_s``,
            ``t_margin_s``, ``beta_N``, ``zeta_1_s``).
        pulse_table: the free-form joint-7 pulse (``t0``, ``dt`` in s, ``values`` in N m), if the
            QP refinement produced it.
        peak_force_N: delivered peak load-cell force (N).
        impulse_Ns: delivered impulse over the 5 ms after contact (N s).
        peak_tau_Nm: per joint (7 values), peak ``|tau_J - g|`` over M2 and M3 (N m).
        objective: weighted peak torque plus the penalty outside the tolerance.
        feasible: whether the delivered figure is within the tolerance of the target.
    """

    params: dict[str, float]
    pulse_table: dict[str, Any]
    peak_force_N: float
    impulse_Ns: float
    peak_tau_Nm: list[float]
    objective: float
    feasible: bool


class TuneReport(TypedDict, total=False):
    """What :func:`hammer_gym.tune` returns (``hammer tune``'s report.json).

    Attributes:
        target_force_N: the target peak force (N), for a force target.
        target_impulse_Ns: the target impulse (N s), for an impulse target.
        feasible: whether ``best`` delivers the target within the tolerance (if not,
            ``tuned.toml`` and ``controllers.toml`` are not written).
        best: the best controller (the QP-refined pulse if it beat CMA-ES).
        baseline: the base preset (P1).
        baseline_scaled_speed: the base preset at the speed scaled to the target (where the
            search starts: the fair comparison for a target far from the preset's own force).
        base_preset: the base preset's name (``tune.toml``'s ``search.base``).
        experiment: the setting (``tune.toml``'s ``search.experiment``).
        evaluations: strikes simulated (CMA-ES plus refinement).
        wall_s: wall-clock time (s).
        history: best objective after each generation and refinement step.
        cmaes: the search's result (``best``, ``evaluations``, ``wall_s``).
        refine: the refinement's result (``exponential``, ``start``, ``best``, ``strikes``,
            ``iterations``, ``history``), or None.
        tau7_change_vs_baseline_pct: joint-7 peak of ``best`` against the baseline (%).
        figure_error_pct: delivered figure of ``best`` against the target (%).
    """

    target_force_N: float
    target_impulse_Ns: float
    feasible: bool
    best: TuneCandidate
    baseline: TuneCandidate
    baseline_scaled_speed: TuneCandidate
    base_preset: str
    experiment: str
    evaluations: int
    wall_s: float
    history: list[dict[str, Any]]
    cmaes: dict[str, Any]
    refine: dict[str, Any] | None
    tau7_change_vs_baseline_pct: float
    figure_error_pct: float
