"""
Files that survive crashes and strangers: atomic writes, and SB3 model zips read without unpickling anything.

This module imports nothing else of the project, so both sides use it: the algorithm (``RLHG.from_pretrained``,
checkpoints) and the game side (``wrappers.PolicyPartner.load``, demonstrations, clones) — see ``docs/architecture.md``.

**Atomic writes** (:func:`atomic_open`, :func:`save_model_atomic`, :func:`write_json_atomic`): the file is written
beside its target, synced and renamed over it (``os.replace`` is atomic), so a crash never leaves half a file.

**Safe zip reading** (:func:`read_model_zip`, :func:`load_policy`): an SB3 zip holds the weights in ``*.pth`` files
(read with ``torch.load(weights_only=True)``) and the hyperparameters in the ``data`` JSON, where objects JSON
cannot hold (spaces, schedules, the policy class, ``policy_kwargs`` with e.g. ``activation_fn``) are cloudpickled.
Unpickling a file from elsewhere can run arbitrary code, so every pickled entry is replaced through SB3's
``custom_objects`` (``cloudpickle.loads`` is never called) and rebuilt from the readable fields SB3 writes beside
the pickle: spaces from ``_shape``/``n``/``dtype``, SB3's schedules (``ConstantSchedule``, ``LinearSchedule`` and
``FloatSchedule`` around either) from their fields or their text, the policy class from its name. What exists only as
a pickle (a custom schedule function or policy class, ``policy_kwargs`` with classes or functions) must be passed.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import tempfile
import zipfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

import numpy as np
import torch as th
from gymnasium import spaces
from sb3_contrib.common.recurrent.policies import (
    RecurrentActorCriticCnnPolicy,
    RecurrentActorCriticPolicy,
    RecurrentMultiInputActorCriticPolicy,
)
from stable_baselines3.common.policies import ActorCriticCnnPolicy, ActorCriticPolicy, MultiInputActorCriticPolicy
from stable_baselines3.common.save_util import load_from_zip_file
from stable_baselines3.common.utils import LinearSchedule


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike[str], mode: str = "wb") -> Iterator[IO[Any]]:
    """
    Open a temporary file beside ``path`` for writing; on success it is synced and renamed over
    ``path``, on any error it is removed and ``path`` is left as it was.

    :param path: the file to write
    :param mode: ``"wb"`` or ``"w"``
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        # mkstemp makes the file private (0600); give it the permissions open() would, as the file it replaces had.
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        with os.fdopen(fd, mode) as file:
            yield file
            file.flush()
            os.fsync(file.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_json_atomic(path: str | os.PathLike[str], payload: Any) -> None:
    """Write ``payload`` as indented JSON to ``path``, atomically."""
    with atomic_open(path, "w") as file:
        json.dump(payload, file, indent=2)


def save_model_atomic(model: Any, path: str | os.PathLike[str]) -> Path:
    """``model.save`` to ``path`` (``.zip`` added), atomically; returns the path written."""
    path = Path(path).with_suffix(".zip")
    with atomic_open(path, "wb") as file:
        model.save(file)
    return path


#: Policy classes a zip's ``policy_class`` may name (read from the readable text of its pickle).
KNOWN_POLICY_CLASSES: dict[str, type[ActorCriticPolicy]] = {
    cls.__name__: cls
    for cls in (
        ActorCriticPolicy,
        ActorCriticCnnPolicy,
        MultiInputActorCriticPolicy,
        RecurrentActorCriticPolicy,
        RecurrentActorCriticCnnPolicy,
        RecurrentMultiInputActorCriticPolicy,
    )
}


@dataclass
class ModelZip:
    """What :func:`read_model_zip` found in a zip.

    :param path: the zip
    :param data: the ``data`` entries that are plain JSON (pickled ones are left out)
    :param pickled: the readable fields of each pickled entry, by key
    :param params: the state dicts (``policy``, ``policy.optimizer``, ``human_value``, ...)
    """

    path: str
    data: dict[str, Any]
    pickled: dict[str, dict[str, Any]]
    params: dict[str, dict[str, Any]]

    def space(self, key: str) -> spaces.Space:
        """The observation or action space, rebuilt from its readable fields (Box bounds become +-inf)."""
        item = self.pickled.get(key)
        if item is None or ":type:" not in item:
            raise ValueError(f"{self.path}: no readable {key} in the model's data")
        kind = item[":type:"]
        if "Discrete" in kind and "Multi" not in kind:
            return spaces.Discrete(int(item["n"]), start=int(item.get("start", 0)))
        if "Box" in kind:
            shape = tuple(json.loads(item["_shape"]) if isinstance(item["_shape"], str) else item["_shape"])
            return spaces.Box(-np.inf, np.inf, shape=shape, dtype=np.dtype(item.get("dtype", "float32")))
        raise ValueError(f"{self.path}: {key} of type {kind} cannot be read safely: expected a Box or Discrete space")

    def schedule(self, key: str) -> float | LinearSchedule | None:
        """
        A hyperparameter that is a number or one of SB3's schedules (``learning_rate``, ``clip_range``, ...), rebuilt
        from its readable fields: a number or a constant schedule as a float, a linear one as SB3's ``LinearSchedule``.
        ``None`` if it is absent, ``None`` in the zip, or a schedule only its pickle holds (a custom function).

        :param key: the ``data`` entry
        """
        if key in self.data:
            value = self.data[key]
            return None if value is None else float(value)
        item = self.pickled.get(key)
        if item is None:
            return None
        kind = item.get(":type:")
        if kind == f"<class '{_SB3_SCHEDULES}.ConstantSchedule'>":
            return _schedule(_number(item.get("val")))
        if kind == f"<class '{_SB3_SCHEDULES}.LinearSchedule'>":
            return _schedule(*(_number(item.get(name)) for name in ("start", "end", "end_fraction")))
        if kind == f"<class '{_SB3_SCHEDULES}.FloatSchedule'>":
            # the schedule FloatSchedule wraps is no JSON: data_to_json writes its str(), SB3's repr of each class
            text = str(item.get("value_schedule", ""))
            for pattern in _SCHEDULE_REPRS:
                if match := re.fullmatch(pattern, text):
                    return _schedule(*(_number(group) for group in match.groups()))
        return None

    def policy_class(self) -> type[ActorCriticPolicy] | None:
        """The policy class, if the zip names one of :data:`KNOWN_POLICY_CLASSES`."""
        match = re.search(r"<function (\w+)\.__init__", str(self.pickled.get("policy_class", {}).get("__init__", "")))
        return KNOWN_POLICY_CLASSES.get(match.group(1)) if match else None


#: Where SB3 2.x defines its schedule classes, as their pickles' ``:type:`` names them.
_SB3_SCHEDULES = "stable_baselines3.common.utils"
#: A number as ``repr`` writes a float or an int (``0.0003``, ``1e-05``, ``-inf``, ``nan``).
_NUMBER = r"[-+]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|inf|nan)"
#: The reprs of the schedules a ``FloatSchedule`` may wrap (SB3's ``__repr__`` of each), their numbers as groups.
_SCHEDULE_REPRS = (
    rf"ConstantSchedule\(val=({_NUMBER})\)",
    rf"LinearSchedule\(start=({_NUMBER}), end=({_NUMBER}), end_fraction=({_NUMBER})\)",
)


def _number(value: Any) -> float | None:
    """A readable field as a float: a JSON number, or the text of one (SB3 writes e.g. a NumPy float as its ``str``)."""
    if isinstance(value, bool):
        return None
    if isinstance(value, (int, float)):
        return float(value)
    if isinstance(value, str) and re.fullmatch(_NUMBER, value.strip()):
        return float(value)
    return None


def _schedule(*numbers: float | None) -> float | LinearSchedule | None:
    """A constant (one number) or ``LinearSchedule(start, end, end_fraction)`` (three); ``None`` if one is unreadable."""
    if any(number is None for number in numbers):
        return None
    if len(numbers) == 1:
        return numbers[0]
    start, end, end_fraction = numbers
    return LinearSchedule(start=start, end=end, end_fraction=end_fraction)  # type: ignore[arg-type]


def read_model_zip(path: str | os.PathLike[str]) -> ModelZip:
    """
    Open an SB3 model zip without unpickling anything.

    :param path: the ``.zip`` written by ``model.save`` (the suffix may be left out, as SB3 allows)
    :raises FileNotFoundError: if there is no such file
    :raises ValueError: if it is not a complete SB3 model zip (truncated, no ``data``, no weights)
    """
    path = os.fspath(path)
    if not os.path.isfile(path) and os.path.isfile(path + ".zip"):
        path += ".zip"
    if not os.path.isfile(path):
        raise FileNotFoundError(f"{path!r} does not exist (expected an SB3 model zip)")
    try:
        with zipfile.ZipFile(path) as archive:
            raw = json.loads(archive.read("data"))
        pickled = {key: item for key, item in raw.items() if isinstance(item, dict) and ":serialized:" in item}
        # every pickled entry replaced: json_to_data never calls cloudpickle.loads
        _, params, _ = load_from_zip_file(path, custom_objects=dict.fromkeys(pickled), device="cpu", print_system_info=False)
    except (zipfile.BadZipFile, KeyError, json.JSONDecodeError, EOFError, RuntimeError, OSError) as error:
        raise ValueError(f"{path!r} is not a complete SB3 model zip (truncated or damaged?): {error}") from error
    if not params or "policy" not in params:
        raise ValueError(f"{path!r} holds no policy weights (policy.pth): not an SB3 model zip")
    data = {key: item for key, item in raw.items() if key not in pickled}
    fields = {key: {k: v for k, v in item.items() if k != ":serialized:"} for key, item in pickled.items()}
    return ModelZip(path, data, fields, params)


def load_policy(
    path: str | os.PathLike[str],
    policy_class: type[ActorCriticPolicy] | None = None,
    policy_kwargs: dict[str, Any] | None = None,
) -> ActorCriticPolicy:
    """
    The policy of an SB3 model zip, rebuilt and loaded without unpickling anything.

    :param path: the model zip
    :param policy_class: the policy class (default: the one the zip names, if it is one of SB3's)
    :param policy_kwargs: the policy's constructor kwargs; required if the zip pickled them
    """
    model_zip = read_model_zip(path)
    kwargs = policy_kwargs_of(model_zip, policy_kwargs)
    policy_class = policy_class or model_zip.policy_class() or ActorCriticPolicy
    policy = policy_class(
        model_zip.space("observation_space"), model_zip.space("action_space"), lr_schedule=lambda _: 0.0, **kwargs
    )
    load_state_dict(policy, model_zip)
    return policy


def policy_kwargs_of(model_zip: ModelZip, override: dict[str, Any] | None) -> dict[str, Any]:
    """The zip's readable ``policy_kwargs`` updated with ``override``; an error if they were pickled and none is given."""
    if "policy_kwargs" in model_zip.pickled:
        if override is None:
            raise ValueError(
                f"{model_zip.path}: policy_kwargs are stored pickled (e.g. an activation_fn); pass them explicitly, "
                "e.g. policy_kwargs=dict(net_arch=[64, 64], activation_fn=torch.nn.Tanh)"
            )
        return dict(override)
    return {**(model_zip.data.get("policy_kwargs") or {}), **(override or {})}


def load_state_dict(module: th.nn.Module, model_zip: ModelZip, key: str = "policy") -> None:
    """Load the zip's ``key`` weights into ``module``, naming the zip if they do not fit."""
    try:
        module.load_state_dict(model_zip.params[key])
    except RuntimeError as error:
        raise ValueError(
            f"{model_zip.path}: its {key} weights do not fit a {type(module).__name__} built from its data "
            f"(a custom policy class or architecture must be passed): {error}"
        ) from error
