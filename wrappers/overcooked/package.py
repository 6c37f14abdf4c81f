"""Finding and importing overcooked-ai 1.1.0 without running its package ``__init__``.

The package's ``overcooked_ai_py/__init__.py`` imports ``gym`` (to register a gym env) and its
``overcooked_env.py`` / planners use ``np.Inf`` (removed in NumPy 2). We only need
``mdp/overcooked_mdp.py`` and ``mdp/actions.py`` (NumPy only), so :func:`load_overcooked_mdp` registers
the package without running its ``__init__`` and imports that submodule; ``gym`` is never needed.
Both :mod:`wrappers.overcooked.env` and :mod:`wrappers.overcooked.features` import the MDP from here.
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
from pathlib import Path
from types import ModuleType

INSTALL_HINT = "pip install overcooked-ai==1.1.0 --no-deps (scripts/setup.sh does it)"


def overcooked_package_dir() -> Path:
    """Folder of the installed ``overcooked_ai_py`` package (found without importing it)."""
    spec = importlib.util.find_spec("overcooked_ai_py")
    if spec is None or not spec.submodule_search_locations:
        raise ImportError(f"overcooked-ai is not installed: {INSTALL_HINT}")
    return Path(list(spec.submodule_search_locations)[0])


def load_overcooked_mdp() -> ModuleType:
    """Import ``overcooked_ai_py.mdp.overcooked_mdp`` without running the package ``__init__`` (it imports gym).

    :return: the ``overcooked_mdp`` module
    """
    if "overcooked_ai_py" not in sys.modules:
        spec = importlib.util.find_spec("overcooked_ai_py")
        if spec is None or not spec.submodule_search_locations:
            raise ImportError(f"overcooked-ai is not installed: {INSTALL_HINT}")
        # An empty package module with the real search path: submodules import normally from it.
        sys.modules["overcooked_ai_py"] = importlib.util.module_from_spec(spec)
    return importlib.import_module("overcooked_ai_py.mdp.overcooked_mdp")
