"""α under a task budget (``task_retention``): the reference task return, the controller's step before each Stage II
advantage, its logs and its saved state. The controller itself is :class:`sb3_rlhg.budget.TaskBudget`."""

from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces

from sb3_rlhg.budget import TaskBudget
from sb3_rlhg.human.stage_one import Stage
from sb3_rlhg.monitor import episode_human_present


def task_returns_of_present_episodes(infos: list[dict[str, Any]]) -> list[float]:
    """The task return (Monitor's ``r``) of each human-present episode that ended at this step."""
    return [float(info["episode"]["r"]) for info in infos if "episode" in info and episode_human_present(info)]


class TaskBudgetControl:
    """
    With ``task_retention`` set, α is the controller's: the reference is π_0's task return in the human-present episodes
    of Stage I (RLHG) or of a warm-up of ``task_reference_timesteps`` steps with the frozen policy (HRE, which has no
    Stage I), unless given as ``task_reference``; each Stage II rollout's human-present episodes then step the
    controller before the combined advantage is computed. Without a budget, nothing here changes the training.
    """

    task_budget: TaskBudget | None
    task_reference_timesteps: int
    alpha: float
    stage: Stage
    _budget_task_returns: list[float]

    def _init_task_budget(
        self,
        task_retention: float | None,
        task_reference: float | None,
        task_reference_timesteps: int,
        budget_kwargs: dict[str, Any] | None,
    ) -> None:
        self.task_reference_timesteps = int(task_reference_timesteps)
        if self.task_reference_timesteps < 0:
            raise ValueError(f"task_reference_timesteps must be >= 0, got {task_reference_timesteps!r}")
        if task_retention is None:
            if task_reference is not None or budget_kwargs:
                raise ValueError("task_reference and budget_kwargs belong to a task budget: give task_retention too")
            self.task_budget = None
        else:
            self.task_budget = TaskBudget(task_retention, reference=task_reference, **(budget_kwargs or {}))
            self.alpha = self.task_budget.alpha
        self._budget_task_returns = []

    def _update_info_buffer(self, infos: list[dict[str, Any]], dones: np.ndarray | None = None) -> None:
        super()._update_info_buffer(infos, dones)  # type: ignore[misc]
        if self.task_budget is not None:
            self._budget_task_returns.extend(task_returns_of_present_episodes(infos))

    def _compute_human_targets(self, dones: np.ndarray) -> None:
        """Stage II with a budget: the controller sets α from this rollout's episodes, then the human targets."""
        if self.task_budget is not None and self.stage is Stage.ENHANCE:
            self.alpha = self.task_budget.update(self._budget_task_returns)
            self._budget_task_returns = []
            logger = self.logger  # type: ignore[attr-defined]
            logger.record("human/alpha", self.alpha)
            logger.record("human/task_reference", self.task_budget.reference)
            if self.task_budget.smoothed_retention is not None:
                logger.record("human/task_retention", self.task_budget.smoothed_retention)
            if self.task_budget.smoothed_variance is not None:
                logger.record("human/task_retention_se", self.task_budget.smoothed_variance**0.5)
            if self.task_budget.last_weight is not None:
                logger.record("human/task_measurement_weight", self.task_budget.last_weight)
        super()._compute_human_targets(dones)  # type: ignore[misc]

    def _report_task_budget(self) -> None:
        """After ``learn``, with ``verbose >= 1``: where the budget stands (:meth:`TaskBudget.verdict`), and what to do
        when it is clearly unspent or overspent."""
        budget = self.task_budget
        if budget is None or self.verbose < 1 or budget.smoothed_retention is None:  # type: ignore[attr-defined]
            return
        verdict = budget.verdict()
        se = "" if budget.smoothed_variance is None else f" ± {budget.smoothed_variance**0.5:.3f}"
        advice = {
            "unspent": ": the task has room left; train longer, or start nearer the bound (budget_kwargs alpha_init)",
            "overspent": ": the task is below the bound; train longer, or start lower (budget_kwargs alpha_init)",
        }.get(verdict, "")
        print(
            f"Task budget {budget.task_retention:g} {verdict}: smoothed retention {budget.smoothed_retention:.3f}{se} "
            f"of the reference {budget.reference:.4g}, alpha {budget.alpha:.3g} after {budget.updates} steps{advice}"
        )

    def _set_task_reference(self, where: str) -> None:
        """The reference from the episodes just collected with the frozen policy; none: a clear error."""
        assert self.task_budget is not None
        returns, self._budget_task_returns = self._budget_task_returns, []
        if not returns:
            raise RuntimeError(
                f"task_retention needs pi_0's task return with the human, but no human-present episode ended in {where} "
                "(or the env has no Monitor to report episode returns): run it longer, or pass task_reference; "
                "the policy and alpha are unchanged"
            )
        self.task_budget.set_reference(float(np.mean(returns)), returns)

    def _stage_one_before_learn(self, progress_bar: bool) -> None:
        """Stage I if pending (RLHG, which measures the reference on the way); then, with a budget still without a
        reference (HRE), a warm-up with the frozen policy."""
        if self.task_budget is not None and self.task_budget.reference is None:
            self._budget_task_returns = []
        super()._stage_one_before_learn(progress_bar)  # type: ignore[misc]
        if self.task_budget is not None and self.task_budget.reference is None:
            self._warm_up_for_task_reference()

    def _after_stage_one_rollouts(self) -> None:
        """Stage I's episodes were pi_0's with the human: they give the reference, if the budget has none yet."""
        if self.task_budget is not None and self.task_budget.reference is None:
            self._set_task_reference("Stage I")

    def _warm_up_for_task_reference(self) -> None:
        """
        Play the frozen policy for ``task_reference_timesteps`` steps, sampling as training does, from torch and env
        streams of its own (the env is seeded again after, and Stage II starts from a fresh reset), and take the mean
        task return of the human-present episodes as the reference. Nothing is stored or trained.
        """
        model: Any = self
        env = model.env
        assert env is not None
        with th.random.fork_rng(devices=[]):
            th.manual_seed(model._human_seed(stream=2))
            observations = env.reset()
            state, episode_start = None, np.ones(env.num_envs, dtype=bool)
            for _ in range(-(-self.task_reference_timesteps // env.num_envs)):
                actions, state = model.policy.predict(observations, state, episode_start, deterministic=False)
                if isinstance(model.action_space, spaces.Box):
                    actions = np.clip(actions, model.action_space.low, model.action_space.high)
                observations, _, episode_start, infos = env.step(actions)
                self._budget_task_returns.extend(task_returns_of_present_episodes(infos))
        if model.seed is not None:
            env.seed(model.seed)
        model._last_obs = None
        self._set_task_reference(f"the warm-up of task_reference_timesteps={self.task_reference_timesteps} steps")

    def save(self, path: Any, exclude: Any = None, include: Any = None) -> None:
        """The controller is saved as plain numbers, and resumed exactly."""
        self._saved_task_budget = None if self.task_budget is None else self.task_budget.state_dict()
        super().save(path, exclude=exclude, include=include)  # type: ignore[misc]

    def _restore_human_state(self) -> None:
        super()._restore_human_state()  # type: ignore[misc]
        saved = getattr(self, "_saved_task_budget", None)
        if saved is not None:
            self.task_budget = TaskBudget.from_state_dict(saved)
        self._budget_task_returns = []

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "task_budget", "_budget_task_returns"]  # type: ignore[misc]
