"""Build a Stable-Baselines3 ``VecEnv`` from a PettingZoo ParallelEnv: one slot per agent per copy, parameters shared."""

from collections.abc import Callable
from typing import Any

from pettingzoo.utils.env import ParallelEnv
from stable_baselines3.common.vec_env import VecEnv, VecMonitor
from supersuit import pad_action_space_v0, pad_observations_v0
from supersuit.vector import ConcatVecEnv

from wrappers.vec.supersuit_adapter import FinalInfoMarkovVectorEnv, SB3VecEnvAdapter, corrected_black_death_v0


def spaces_differ(env: ParallelEnv, space_fn: Callable[[Any], Any]) -> bool:
    """Whether the agents of ``env`` have different spaces (``space_fn``: ``env.observation_space`` or ``action_space``)."""
    first, *others = [space_fn(agent) for agent in env.possible_agents]
    return any(space != first for space in others)


def make_vec_env(
    parallel_env_fn: Callable[..., ParallelEnv],
    n_envs: int = 1,
    seed: int | None = None,
    env_kwargs: dict[str, Any] | None = None,
    black_death: bool = False,
    pad_observations: bool | None = None,
    pad_actions: bool | None = None,
    monitor: bool = True,
    monitor_kwargs: dict[str, Any] | None = None,
    num_cpus: int = 0,
) -> VecEnv:
    """
    Create ``n_envs`` copies of a PettingZoo ParallelEnv as one SB3 ``VecEnv`` with one slot per agent
    (``n_envs * len(possible_agents)`` slots; slot ``i`` is agent ``i % n_agents`` of copy
    ``i // n_agents``), through SuperSuit's padding and ``MarkovVectorEnv``/``ConcatVecEnv`` and
    :class:`~wrappers.vec.supersuit_adapter.SB3VecEnvAdapter`, which makes it honour SB3's contract
    (seeding, boolean dones, ``TimeLimit.truncated``, ``terminal_observation``, final-step infos such
    as ``human_reward`` kept, ``get_attr``/``env_method``...).

    Each copy is built by calling ``parallel_env_fn`` (SuperSuit's ``concat_vec_envs_v1`` clones one
    env with cloudpickle instead; building each copy keeps pygame surfaces and partner policies
    out of pickling and gives each copy its own unseeded RNG).

    :param parallel_env_fn: function that returns a new PettingZoo ParallelEnv (e.g.
        ``mpe2.simple_spread_v4.parallel_env``); with the partner embedding, its agents are the AI seats
    :param n_envs: number of copies of the game
    :param seed: seed for the first reset (copy ``c`` gets ``seed + c * n_agents``); None for random
    :param env_kwargs: keyword arguments for ``parallel_env_fn``
    :param black_death: wrap each copy in :func:`~wrappers.vec.supersuit_adapter.corrected_black_death_v0`,
        needed when agents can leave before the episode ends (e.g. KAZ, where zombies kill them)
    :param pad_observations: pad observations to a common space with SuperSuit's ``pad_observations_v0``;
        None pads only if the agents' observation spaces differ (e.g. ``simple_tag``)
    :param pad_actions: the same for action spaces, with ``pad_action_space_v0``
    :param monitor: wrap the result in SB3's ``VecMonitor`` (episode returns and lengths per slot)
    :param monitor_kwargs: keyword arguments for ``VecMonitor`` (``filename``, ``info_keywords``)
    :param num_cpus: only 0 or 1 (in-process) is supported; SuperSuit's multiprocessing breaks the
        VecEnv contract (see :mod:`wrappers.vec.supersuit_adapter`)
    :return: the vectorized environment
    """
    if num_cpus > 1:
        raise ValueError(
            f"num_cpus={num_cpus}: SuperSuit's multiprocessing vec env is not supported (its seeds collide between "
            "processes, its infos are malformed and its close() fails, see wrappers/vec/supersuit_adapter.py). "
            "Use num_cpus=0, and run several training processes to use more cores."
        )
    if n_envs < 1:
        raise ValueError(f"n_envs must be at least 1, got {n_envs}")
    env_kwargs = env_kwargs or {}

    def make_copy() -> FinalInfoMarkovVectorEnv:
        env = parallel_env_fn(**env_kwargs)
        if pad_observations or (pad_observations is None and spaces_differ(env, env.observation_space)):
            env = pad_observations_v0(env)
        if pad_actions or (pad_actions is None and spaces_differ(env, env.action_space)):
            env = pad_action_space_v0(env)
        if black_death:
            env = corrected_black_death_v0(env)
        return FinalInfoMarkovVectorEnv(env)

    vec_env: VecEnv = SB3VecEnvAdapter(ConcatVecEnv([make_copy] * n_envs))
    # As SB3's make_vec_env: the seeds are used at the first reset.
    vec_env.seed(seed)
    if monitor:
        vec_env = VecMonitor(vec_env, **(monitor_kwargs or {}))
    return vec_env


def make_team_vec_env(
    game: str = "kaz",
    n_envs: int = 1,
    seed: int | None = None,
    partner: Any = "expert",
    beta: float = 1.0,
    filler: Any = None,
    task_gate: bool | None = None,
    human_seat: str | None = None,
    monitor_kwargs: dict[str, Any] | None = None,
    **game_kwargs: Any,
) -> VecEnv:
    """
    Several AI teammates and one embedded human partner, as one parameter-shared SB3 ``VecEnv``
    (one slot per AI seat per copy). The showcase: ``make_team_vec_env("kaz", num_archers=4)``,
    a human archer and three AI archers.

    :param game: ``"kaz"``, ``"tag"`` or ``"spread"``
    :param n_envs: copies of the game
    :param seed: seed of the copies (copy ``i`` gets ``seed + i``)
    :param partner: the human seat's partner: a level name, or a partner object (deep-copied per
        copy, since partners keep per-episode state such as reaction delays)
    :param beta: probability that an episode is human-agent
    :param filler: the agent-only seat filler (required when ``beta < 1``; deep-copied per copy)
    :param task_gate: append the human-present flag to the AI observations (default: ``beta < 1``)
    :param human_seat: the human's seat (default: the game's)
    :param monitor_kwargs: arguments of the ``VecMonitor`` (e.g. ``filename``)
    :param game_kwargs: game settings, e.g. ``num_archers``, ``max_cycles``
    """
    from copy import deepcopy

    from wrappers.embed import embed_partner

    def make_copy() -> ParallelEnv:
        return embed_partner(
            game,
            partner if isinstance(partner, str) else deepcopy(partner),
            beta=beta,
            filler=filler if filler is None or isinstance(filler, str) else deepcopy(filler),
            task_gate=task_gate,
            human_seat=human_seat,
            **game_kwargs,
        )

    # KAZ archers can die before the game ends: their slots then see black death (zeros, no reward).
    return make_vec_env(make_copy, n_envs=n_envs, seed=seed, black_death=game == "kaz", monitor_kwargs=monitor_kwargs)
