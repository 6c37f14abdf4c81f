"""
A task budget instead of a fixed α: a PID controller that sets α, the weight of the human-centred advantage, so that the
agent keeps ``task_retention`` of its own task return with the human.

The paper's aim is to help the human *while keeping the agent's original ability*: maximise the human's return ``J_H``
subject to ``J_T >= b``, with ``b = task_retention * reference`` and ``reference`` π_0's own task return in
human-present episodes. Its Lagrangian ``J_H + λ (J_T - b)`` is ascended along ``Â_H + λ A``, i.e. along RLHG's
``A + α Â_H`` with ``α = 1 / λ``: a constraint with slack wants a small λ (a large α), a violated one a large λ (a small
α). Plain gradient steps on the multiplier oscillate (Stooke, Achiam and Abbeel 2020, "Responsive Safety in
Reinforcement Learning by PID Lagrangian Methods", ICML); their remedy is a PID controller on the constraint error. We
apply it to α, on the scale ``z = log(1 + α)``, with the error the *slack* ``e = retention - task_retention`` (> 0: the
task has room):

- the scale: ``z`` is α itself near 0 and ``log α`` for large α, so a step of the controller adds to a small α and
  multiplies a large one. One set of gains then serves games whose α at the bound differ by orders of magnitude
  (``docs/discussion/budget.md`` measures two); on α itself, gains fast enough for the one overshoot on the other;
- the integral ``I <- clip(I + k_i e, 0, log(1 + alpha_max))`` is the dual ascent of Stooke et al.'s Eq. 5 on ``z``
  in place of λ, clamped so that it cannot wind up beyond what α may take;
- the proportional term acts on an exponential moving average of the slack (their ``delta_p`` EMA), since one
  rollout's episodes are a noisy measure;
- the derivative term acts only against a *falling* smoothed retention (their ``max(0, dJ_C)`` on a rising cost): it
  lowers α before the budget is crossed, which damps the overshoot;
- ``α = exp(clip(k_p ē + I - k_d max(0, -Δr̄), 0, log(1 + alpha_max))) - 1``;
- each rollout counts by how precisely it measures the retention: its integral step and its move of the moving
  averages are weighted by ``w = tol² / (tol² + s²)``, with ``s = σ / sqrt(n)`` the standard error of the mean of its
  ``n`` episodes, ``σ`` the episodes' spread pooled within every measurement so far (the reference's included), and
  ``tol`` the ``measurement_tolerance``. A rollout of a few episodes of a noisy game then moves α a little, where one
  full step per rollout makes α a random walk (``docs/discussion/budget.md`` measures one that ended at alpha_max);
  a precise one (``s`` ≪ ``tol``) counts fully, as in Stooke et al.

After training, :meth:`TaskBudget.verdict` says whether the budget is spent: the smoothed retention's sampling variance
is carried beside it (``smoothed_variance``: the moving average's weights, squared, on each measurement's ``σ² / n``),
and a retention more than two standard errors above the target is ``"unspent"``. ``learn`` prints the verdict with
``verbose >= 1``, and ``human/task_retention_se`` logs the standard error.

At ``task_retention = 1`` the slack is never positive on average (every α > 0 trades some task for the human), so the
integral stays at 0 and α near 0: the agent stays π_0, which is PPO continued. The controller is written by hand here
because the libraries that have one (OmniSafe's ``PIDLagrangian``) bring their own training stack and a cost, not a
reward-weight, convention; it is 50 lines of arithmetic.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import asdict, dataclass, field
from typing import Any


def _checked(name: str, value: Any, low: float, high: float, low_open: bool = False) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    too_low = number <= low if low_open else number < low
    if not math.isfinite(number) or too_low or number > high:
        bracket = "(" if low_open else "["
        raise ValueError(f"{name} must be a finite number in {bracket}{low}, {high}], got {value!r}")
    return number


@dataclass
class TaskBudget:
    """
    The α controller of a task budget (see the module docstring for the equations).

    :param task_retention: the share of the reference task return to keep, in (0, 1] (e.g. 0.95)
    :param reference: π_0's task return with the human; None until measured (RLHG's Stage I measures it, HRE a warm-up)
    :param k_p: proportional gain, on the smoothed slack (in ``log(1 + α)``, as every gain)
    :param k_i: integral gain: how fast ``log(1 + α)`` grows per rollout per unit of slack
    :param k_d: derivative gain, against a falling smoothed retention
    :param ema: weight of the past in the exponential moving average of the measured retention, in [0, 1)
    :param alpha_init: α before the first measurement
    :param alpha_max: the largest α the controller may set
    :param measurement_tolerance: the standard error of a rollout's mean retention at which the rollout's step counts
        half; None: every rollout counts fully, however few its episodes
    """

    task_retention: float
    reference: float | None = None
    k_p: float = 2.0
    k_i: float = 3.0
    k_d: float = 4.0
    ema: float = 0.5
    alpha_init: float = 0.0
    alpha_max: float = 1000.0
    measurement_tolerance: float | None = 0.05
    # the controller's state, saved and resumed with the model; ``integral`` is on the scale log(1 + α)
    alpha: float = field(default=math.nan)
    integral: float = field(default=math.nan)
    scale: str = "log1p"
    smoothed_retention: float | None = None
    smoothed_slack: float = 0.0
    last_retention: float | None = None
    updates: int = 0
    # the episodes' squared deviations of retention from their own measurement's mean, and their degrees of freedom
    noise_sum_squares: float = 0.0
    noise_dof: int = 0
    last_weight: float | None = None
    # the sampling variance of ``smoothed_retention`` (a weighted mean of independent measurements); None: unknown
    smoothed_variance: float | None = None

    def __post_init__(self) -> None:
        self.task_retention = _checked("task_retention", self.task_retention, 0.0, 1.0, low_open=True)
        for name in ("k_p", "k_i", "k_d"):
            setattr(self, name, _checked(name, getattr(self, name), 0.0, math.inf))
        self.ema = _checked("ema", self.ema, 0.0, 0.999999)
        self.alpha_max = _checked("alpha_max", self.alpha_max, 0.0, math.inf, low_open=True)
        self.alpha_init = _checked("alpha_init", self.alpha_init, 0.0, self.alpha_max)
        if self.measurement_tolerance is not None:
            self.measurement_tolerance = _checked(
                "measurement_tolerance", self.measurement_tolerance, 0.0, math.inf, low_open=True
            )
        if self.reference is not None:
            self.set_reference(self.reference)
        if math.isnan(self.alpha):
            self.alpha = self.alpha_init
        if math.isnan(self.integral):
            self.integral = math.log1p(self.alpha_init)
        if self.scale != "log1p":
            raise ValueError(f"TaskBudget scale must be 'log1p', got {self.scale!r}")

    def set_reference(self, reference: float, episode_returns: Iterable[float] = ()) -> None:
        """
        Set π_0's task return with the human; it must be positive for a retention ratio to mean anything.

        :param reference: the mean task return
        :param episode_returns: the episodes it is the mean of, if measured here: their spread is the controller's
            first estimate of a measurement's noise
        """
        value = float(reference)
        if not math.isfinite(value) or value <= 0.0:
            raise ValueError(
                f"task_retention needs a positive reference task return (π_0's own, with the human), got {reference!r}: "
                "a budget is a share of it, so pass a fixed alpha instead, or a task_reference measured elsewhere"
            )
        self.reference = value
        self._add_noise([float(r) / value for r in episode_returns])

    def _add_noise(self, retentions: list[float]) -> None:
        """Pool the episodes' spread around their own measurement's mean (not across measurements, where α moved)."""
        if len(retentions) >= 2:
            mean = sum(retentions) / len(retentions)
            self.noise_sum_squares += sum((r - mean) ** 2 for r in retentions)
            self.noise_dof += len(retentions) - 1

    def variance_of_mean(self, episodes: int) -> float | None:
        """``σ² / n``: the sampling variance of the mean retention of ``episodes`` episodes; None before any spread."""
        return None if self.noise_dof == 0 else self.noise_sum_squares / self.noise_dof / episodes

    def measurement_weight(self, episodes: int) -> float:
        """How much a measurement of ``episodes`` episodes counts, in (0, 1]: ``tol² / (tol² + σ² / n)``; 1 with no
        tolerance or no estimate of the spread yet."""
        variance = self.variance_of_mean(episodes)
        if self.measurement_tolerance is None or variance is None:
            return 1.0
        return self.measurement_tolerance**2 / (self.measurement_tolerance**2 + variance)

    def update(self, task_returns: Iterable[float]) -> float:
        """
        One controller step, after a rollout.

        :param task_returns: the agent's task returns of the human-present episodes that ended since the last step;
            none: α is held
        :return: the new α
        """
        returns = [float(r) for r in task_returns]
        if not returns:
            return self.alpha
        if self.reference is None:
            raise RuntimeError("TaskBudget.update before its reference task return was measured (set_reference)")
        retentions = [r / self.reference for r in returns]
        self._add_noise(retentions)
        weight = self.last_weight = self.measurement_weight(len(retentions))
        retention = self.last_retention = sum(retentions) / len(retentions)
        previous = self.smoothed_retention
        step = (1 - self.ema) * weight  # of the moving averages toward this measurement
        self.smoothed_retention = retention if previous is None else previous + step * (retention - previous)
        variance = self.variance_of_mean(len(retentions))
        if variance is not None:
            if previous is None or self.smoothed_variance is None:  # (as precise as this measurement: no less)
                self.smoothed_variance = variance
            else:
                self.smoothed_variance = (1 - step) ** 2 * self.smoothed_variance + step**2 * variance
        slack = retention - self.task_retention
        self.smoothed_slack += step * (slack - self.smoothed_slack)
        top = math.log1p(self.alpha_max)
        self.integral = min(max(self.integral + self.k_i * weight * slack, 0.0), top)
        falling = 0.0 if previous is None else max(0.0, previous - self.smoothed_retention)
        raw = self.k_p * self.smoothed_slack + self.integral - self.k_d * falling
        self.alpha = min(math.expm1(min(max(raw, 0.0), top)), self.alpha_max)
        self.updates += 1
        return self.alpha

    def verdict(self, z: float = 2.0) -> str:
        """
        Where the budget stands after the steps so far, judged on the smoothed retention and its sampling error
        ``se``: ``"unspent"`` (above the target by more than ``z·se``: train longer, or start nearer the bound with
        ``alpha_init``; ``docs/discussion/budget.md`` measures a game that needs it), ``"overspent"`` (below it by more
        than ``z·se``), ``"at the bound"`` (within ``z·se``, where ``z·se`` is no wider than ``measurement_tolerance``,
        or 0.05 without one), ``"too noisy to tell"`` (within a wider ``z·se``), or ``"unmeasured"`` (no Stage II
        measurement yet, or no estimate of the episodes' spread).
        """
        if self.smoothed_retention is None or self.smoothed_variance is None:
            return "unmeasured"
        gap = self.smoothed_retention - self.task_retention
        margin = z * math.sqrt(self.smoothed_variance)
        if abs(gap) > margin:
            return "unspent" if gap > 0 else "overspent"
        resolution = 0.05 if self.measurement_tolerance is None else self.measurement_tolerance
        return "at the bound" if margin <= resolution else "too noisy to tell"

    def state_dict(self) -> dict[str, Any]:
        """Everything, settings and state, as plain numbers (what a model zip stores)."""
        return asdict(self)

    @classmethod
    def from_state_dict(cls, state: dict[str, Any]) -> TaskBudget:
        """The controller as saved. One saved before rollouts were weighted by their precision (no
        ``measurement_tolerance`` key) resumes without the weighting, as it ran; one saved by the controller on α itself
        (no ``scale`` key) also has its integral moved to log(1 + α)."""
        state = dict(state)
        state.setdefault("measurement_tolerance", None)
        if "scale" not in state:
            state["integral"] = math.log1p(max(float(state["integral"]), 0.0))
        return cls(**state)
