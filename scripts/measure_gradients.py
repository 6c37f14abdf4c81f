"""
The policy gradients of ``"gain"``, ``"positive_gain"`` and ``"hre"`` from one fixed policy, compared over many
rollouts (see :mod:`sb3_rlhg.study.diagnostics.gradients` and docs/theory.md):

    .venv/bin/python scripts/measure_gradients.py --game CoinShare --seed 0 --json results/gradients_CoinShare_seed0.json
"""

import argparse
import pathlib

from sb3_rlhg.files import write_json_atomic
from sb3_rlhg.study.diagnostics import gradients


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--game", default="CoinShare", choices=[*gradients.GAMES, "CoinShare-fast"])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--rollouts", type=int, default=None, help="rollouts to collect (default: the game's)")
    parser.add_argument("--ns", type=int, nargs="*", default=None, help="numbers of rollouts N to compare at")
    parser.add_argument("--n-boot", type=int, default=1000, help="subsets or bootstrap draws per N")
    parser.add_argument("--json", type=pathlib.Path, default=None, help="also write the result here")
    args = parser.parse_args()

    setup = gradients.FAST_COINSHARE if args.game == "CoinShare-fast" else gradients.GAMES[args.game]
    result = gradients.measure(setup, args.seed, n_rollouts=args.rollouts, ns=args.ns, n_boot=args.n_boot)
    print("\n".join(gradients.format_tables(result)))
    print(f"seconds: {result['seconds']}")
    if args.json is not None:
        write_json_atomic(args.json, result)


if __name__ == "__main__":
    main()
