"""Callbacks: labelled progress bars, and the human's episode return for any algorithm."""

from collections import deque

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback, ProgressBarCallback

from sb3_rlhg.gain import weighted_human_reward


class LabelledProgressBar(ProgressBarCallback):
    """SB3's progress bar (tqdm and rich) with a label, so that the bars of a pipeline say which stage is running.

    :param description: the label shown before the bar
    """

    def __init__(self, description: str) -> None:
        super().__init__()
        self.description = description

    def _on_training_start(self) -> None:
        super()._on_training_start()
        self.pbar.set_description(self.description)


class HumanReturnCallback(BaseCallback):
    """
    Log ``human/ep_return_mean`` (the human's undiscounted return over the last 100 human-agent
    episodes, goals weighted as the model weights them, else summed) for any on-policy algorithm, as RLHG logs it itself.
    """

    def __init__(self, verbose: int = 0):
        super().__init__(verbose)
        self.returns: deque[float] = deque(maxlen=100)
        self._current = np.zeros(0)

    def _on_training_start(self) -> None:
        self._current = np.zeros(self.training_env.num_envs)

    def _on_step(self) -> bool:
        infos, dones = self.locals["infos"], self.locals["dones"]
        weights = getattr(self.model, "goal_weights", None)
        self._current += [float(weighted_human_reward(info.get("human_reward", 0.0), weights)) for info in infos]
        for idx in np.flatnonzero(dones):
            if infos[idx].get("human_present", True):
                self.returns.append(float(self._current[idx]))
            self._current[idx] = 0.0
        return True

    def _on_rollout_end(self) -> None:
        if self.returns:
            self.logger.record("human/ep_return_mean", float(np.mean(self.returns)))
