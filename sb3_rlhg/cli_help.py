"""
``--help`` of ``python -m sb3_rlhg.train`` / ``sb3_rlhg.enjoy`` without importing torch, SB3, rl-zoo3 or the games.

rl-zoo3 builds each script's parser inside its ``train()`` / ``enjoy()``, in a module that imports torch, SB3 and
Optuna first: seconds before the help shows. The same parser is built here from rl-zoo3's installed source (the
statements of that function before ``parse_args``), with ``--algo``'s choices read from ``rl_zoo3/utils.py``'s
``ALGOS`` plus ours. The help text is rl-zoo3's, flag for flag; ``tests/zoo/test_zoo_cli.py`` compares it with the
one the full import prints. Whatever cannot be read this way leaves the help to the full import.
"""

from __future__ import annotations

import argparse
import ast
import importlib.util
import pathlib
import sys
from collections.abc import Sequence
from typing import Any

#: The algorithms ``sb3_rlhg.zoo.register`` adds to rl-zoo3's ``ALGOS``, in its order.
ZOO_ALGOS = ("rlhg", "hre", "rlhg_lstm", "hre_lstm")


class _StoreDict(argparse.Action):
    """Stands for ``rl_zoo3.utils.StoreDict`` (same ``nargs``): the help only shows it; values are kept as given."""

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace, values: Any, option_string=None):
        setattr(namespace, self.dest, values)


def _rl_zoo3_source(module: str) -> tuple[pathlib.Path, ast.Module]:
    """The parsed source of ``rl_zoo3/<module>.py``, found without importing rl_zoo3 (its ``__init__`` imports SB3)."""
    spec = importlib.util.find_spec("rl_zoo3")
    if spec is None or not spec.submodule_search_locations:
        raise LookupError("rl_zoo3 is not installed")
    path = pathlib.Path(next(iter(spec.submodule_search_locations))) / f"{module}.py"
    return path, ast.parse(path.read_text(encoding="utf-8"), str(path))


def zoo_algo_names() -> list[str]:
    """``list(ALGOS)`` as ``python -m sb3_rlhg.train`` has it: the keys of rl-zoo3's ``ALGOS`` literal, then ours."""
    _, tree = _rl_zoo3_source("utils")
    for node in tree.body:
        targets = [node.target] if isinstance(node, ast.AnnAssign) else getattr(node, "targets", [])
        if any(isinstance(t, ast.Name) and t.id == "ALGOS" for t in targets) and isinstance(node.value, ast.Dict):
            names = [ast.literal_eval(key) for key in node.value.keys if key is not None]
            return [*names, *(name for name in ZOO_ALGOS if name not in names)]
    raise LookupError("no ALGOS dict literal in rl_zoo3/utils.py")


def zoo_parser(script: str) -> argparse.ArgumentParser:
    """
    rl-zoo3's argument parser of ``rl_zoo3.<script>`` (``"train"`` or ``"enjoy"``), with our ``--algo`` choices.

    :raises LookupError: if the source does not build its parser before ``args = parser.parse_args()`` in ``<script>()``
    """
    path, tree = _rl_zoo3_source(script)
    function = next((n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == script), None)
    if function is None:
        raise LookupError(f"no {script}() in {path}")
    statements = []
    for statement in function.body:
        if isinstance(statement, ast.Assign) and "parse_args" in ast.unparse(statement.value):
            break
        statements.append(statement)
    else:
        raise LookupError(f"{script}() in {path} calls no parse_args")
    # the names those statements use: every one stands for what rl-zoo3 imports (types only matter for parsing)
    namespace: dict[str, Any] = {
        "argparse": argparse,
        "ALGOS": dict.fromkeys(zoo_algo_names()),
        "StoreDict": _StoreDict,
        "EnvironmentName": str,
    }
    exec(compile(ast.Module(body=statements, type_ignores=[]), str(path), "exec"), namespace)
    parser = namespace.get("parser")
    if not isinstance(parser, argparse.ArgumentParser):
        raise LookupError(f"{script}() in {path} builds no `parser`")
    return parser


def print_help_if_asked(script: str, argv: Sequence[str] | None = None) -> None:
    """
    With ``-h``/``--help`` on the command line, print rl-zoo3's help for ``script`` and exit, as its parser would;
    otherwise (or if the parser cannot be read from the source) return, and the script imports everything.
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    options = argv[: argv.index("--")] if "--" in argv else argv
    if "-h" not in options and "--help" not in options:
        return
    try:
        parser = zoo_parser(script)
    except Exception:  # a future rl-zoo3 may build it otherwise: its own parser then prints the help
        return
    parser.parse_args(argv)  # prints the help and exits (or an error before -h, as rl-zoo3's would)
