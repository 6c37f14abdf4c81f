"""Carroll et al. 2019's PPO network for Overcooked's lossless masks, as an SB3 features extractor.

human_aware_rl's ``conv_and_mlp`` (``baselines_utils.py``, with ``ppo/ppo.py``'s ``NUM_CONV_LAYERS`` 3, ``NUM_FILTERS``
25, ``NUM_HIDDEN_LAYERS`` 3, ``SIZE_HIDDEN_LAYERS`` 64): a 5x5 convolution and a 3x3 one with "same" padding, a 3x3
one with "valid" padding, then three dense layers of 64, every layer with TensorFlow's leaky ReLU (slope 0.2). Policy
and value share it (baselines' ppo2 default) and read their logits and value linearly from its last layer
(``net_arch=[]``). Written here because no maintained library ships it for SB3.
"""

from __future__ import annotations

from typing import Any

import torch as th
from gymnasium import spaces
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn


class Conv2019(BaseFeaturesExtractor):
    """2019's ``conv_and_mlp`` over the (width, height, layers) masks of ``lossless_state_encoding``.

    :param observation_space: a Box of shape (width, height, layers), width and height at least 3
    :param filters: filters of each convolution (2019: 25)
    :param hidden: units of each dense layer, and the features' size (2019: 64)
    :param hidden_layers: dense layers (2019: 3)
    :param negative_slope: the leaky ReLU's slope (``tf.nn.leaky_relu``'s default, 0.2)
    """

    def __init__(
        self,
        observation_space: spaces.Box,
        filters: int = 25,
        hidden: int = 64,
        hidden_layers: int = 3,
        negative_slope: float = 0.2,
    ) -> None:
        shape = observation_space.shape
        if len(shape) != 3 or min(shape[:2]) < 3:
            raise ValueError(
                f"Conv2019 reads (width, height, layers) masks of at least 3x3 cells, got an observation of shape {shape}: "
                "make the Overcooked env with observation='lossless'"
            )
        super().__init__(observation_space, features_dim=hidden)
        width, height, layers = shape
        act = nn.LeakyReLU(negative_slope)
        convolutions = [nn.Conv2d(layers, filters, 5, padding="same"), act]
        convolutions += [nn.Conv2d(filters, filters, 3, padding="same"), act, nn.Conv2d(filters, filters, 3), act]
        dense: list[nn.Module] = [nn.Flatten()]
        size = filters * (width - 2) * (height - 2)
        for _ in range(hidden_layers):
            dense += [nn.Linear(size, hidden), act]
            size = hidden
        self.net = nn.Sequential(*convolutions, *dense)

    def forward(self, observations: th.Tensor) -> th.Tensor:
        return self.net(observations.permute(0, 3, 1, 2))  # the masks are channels-last


def policy_kwargs(observation: str) -> dict[str, Any]:
    """The PPO ``policy_kwargs`` of an Overcooked observation: SB3's default MLP for ``"featurized"``, 2019's
    network for ``"lossless"``."""
    if observation == "featurized":
        return {}
    if observation == "lossless":
        return {"features_extractor_class": Conv2019, "net_arch": []}
    raise ValueError(f"Unknown Overcooked observation {observation!r}: expected 'featurized' or 'lossless'")
