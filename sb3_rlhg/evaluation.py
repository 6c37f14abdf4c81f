"""Evaluation that reports the human's return beside the task return (SB3's ``evaluate_policy`` reports only the latter)."""

from typing import NamedTuple

import numpy as np
from sb3_contrib.common.recurrent.policies import RecurrentActorCriticPolicy
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv

from sb3_rlhg.gain import weighted_human_reward


class EpisodeReturns(NamedTuple):
    task: np.ndarray  # (n_episodes,) undiscounted task return
    human: np.ndarray  # (n_episodes,) undiscounted human return, goals combined with the weights
    human_per_goal: np.ndarray  # (n_episodes, K)
    human_present: np.ndarray  # (n_episodes,) bool
    length: np.ndarray  # (n_episodes,)


def evaluate_human_gain(
    model: BaseAlgorithm,
    env: VecEnv,
    n_eval_episodes: int = 50,
    deterministic: bool = True,
    goal_weights: np.ndarray | None = None,
    progress_bar: bool | str = False,
) -> EpisodeReturns:
    """
    Play ``n_eval_episodes`` episodes and return the task and human return of each.

    Episodes are split evenly over the env copies (as SB3's ``evaluate_policy`` does) so that the
    short ones do not crowd out the long ones. Works for any SB3 model, so stock PPO is evaluated the same way,
    and for recurrent ones (RecurrentPPO, RecurrentRLHG), whose LSTM states are carried and reset per episode.

    :param model: the agent
    :param env: a VecEnv whose infos carry ``human_reward`` (see the env contract)
    :param n_eval_episodes: number of episodes
    :param deterministic: whether to use deterministic actions
    :param goal_weights: weights of the human goals (default: the model's, else all ones)
    :param progress_bar: show a progress bar over the episodes (a string labels it)
    """
    if not isinstance(env, VecEnv):
        env = DummyVecEnv([lambda: env])  # type: ignore[list-item, return-value]
    n_envs = env.num_envs
    targets = np.array([(n_eval_episodes + i) // n_envs for i in range(n_envs)])
    counts = np.zeros(n_envs, dtype=int)
    task_sum = np.zeros(n_envs)
    human_sum: np.ndarray | None = None
    lengths = np.zeros(n_envs, dtype=int)
    present = np.ones(n_envs, dtype=bool)
    episodes: list[tuple[float, np.ndarray, bool, int]] = []
    bar = None
    if progress_bar:
        from tqdm.rich import tqdm

        bar = tqdm(total=n_eval_episodes, desc=progress_bar if isinstance(progress_bar, str) else "evaluation", unit="episode")
    obs = env.reset()
    # recurrent policies carry their LSTM states, reset where an episode starts; anything else with a predict() is
    # called as SB3's evaluate_policy calls it (the study's scripted teammates have no state argument)
    recurrent = isinstance(getattr(model, "policy", None), RecurrentActorCriticPolicy)
    states, episode_starts = None, np.ones(n_envs, dtype=bool)
    while (counts < targets).any():
        if recurrent:
            actions, states = model.predict(obs, state=states, episode_start=episode_starts, deterministic=deterministic)  # type: ignore[arg-type]
        else:
            actions, _ = model.predict(obs, deterministic=deterministic)  # type: ignore[arg-type]
        obs, rewards, dones, infos = env.step(actions)
        episode_starts = dones
        for idx, info in enumerate(infos):
            if "human_reward" not in info:
                raise KeyError("evaluate_human_gain needs info['human_reward'] on every step (see the env contract)")
            reward = np.asarray(info["human_reward"], dtype=np.float64).reshape(-1)
            if human_sum is None:
                human_sum = np.zeros((n_envs, reward.size))
            human_sum[idx] += reward
            present[idx] &= bool(info.get("human_present", True))
        task_sum += rewards
        lengths += 1
        assert human_sum is not None
        for idx in np.flatnonzero(dones):
            if counts[idx] < targets[idx]:
                episodes.append((float(task_sum[idx]), human_sum[idx].copy(), bool(present[idx]), int(lengths[idx])))
                counts[idx] += 1
                if bar is not None:
                    bar.update(1)
            task_sum[idx], human_sum[idx], lengths[idx], present[idx] = 0.0, 0.0, 0, True
    if bar is not None:
        bar.close()
    per_goal = np.stack([episode[1] for episode in episodes])
    if goal_weights is None:
        goal_weights = getattr(model, "goal_weights", None)
    return EpisodeReturns(
        task=np.array([episode[0] for episode in episodes]),
        human=weighted_human_reward(per_goal, goal_weights),
        human_per_goal=per_goal,
        human_present=np.array([episode[2] for episode in episodes]),
        length=np.array([episode[3] for episode in episodes]),
    )
