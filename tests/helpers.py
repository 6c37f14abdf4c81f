"""Shared by the tests (pytest puts tests/ on sys.path)."""

import numpy as np
import torch as th

FAST_PPO = {"n_steps": 64, "batch_size": 64, "n_epochs": 2, "learning_rate": 3e-4}


def policy_probs(model, obs: np.ndarray) -> np.ndarray:
    """Action probabilities of a discrete-action model at a batch of observations."""
    with th.no_grad():
        return model.policy.get_distribution(th.as_tensor(obs, dtype=th.float32)).distribution.probs.numpy()
