"""The rl-zoo3 names the integration relies on are still there, with the parameters it calls them with."""

from sb3_rlhg.zoo import hooks
from sb3_rlhg.zoo.manager import RLHGExperimentManager


def test_every_rl_zoo3_hook_is_as_listed():
    problems = hooks.check_hooks()
    assert not problems, "rl-zoo3 changed names sb3_rlhg.zoo relies on (see sb3_rlhg/zoo/hooks.py):\n" + "\n".join(problems)


def test_every_override_is_listed():
    """A new override of an ExperimentManager method must be added to the list, with its reason."""
    from rl_zoo3.exp_manager import ExperimentManager

    overridden = {
        name for name in vars(RLHGExperimentManager) if name in vars(ExperimentManager) and not name.startswith("__")
    }
    listed = {h.target.rsplit(".", 1)[1] for h in hooks.HOOKS if h.target.startswith("rl_zoo3.exp_manager:ExperimentManager.")}
    assert overridden <= listed, f"overridden but not listed in sb3_rlhg/zoo/hooks.py: {sorted(overridden - listed)}"


def test_a_changed_hook_is_reported(monkeypatch):
    from rl_zoo3.exp_manager import ExperimentManager

    monkeypatch.delattr(ExperimentManager, "_create_pruner")
    problems = hooks.check_hooks()
    assert any("ExperimentManager._create_pruner is gone" in p and "n_evaluations" in p for p in problems)
    monkeypatch.undo()
    assert hooks.check_hooks() == []
