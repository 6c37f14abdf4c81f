import pytest
import torch as th
from stable_baselines3.common.env_util import make_vec_env

from sb3_rlhg import CoinShareEnv

# Small MLPs are fastest on one thread, and the suite may run on two workers.
th.set_num_threads(1)


@pytest.fixture
def coin_env():
    return make_vec_env(CoinShareEnv, n_envs=2, seed=0)
