"""See :mod:`sb3_rlhg.study.diagnostics.eval_mode`."""

from sb3_rlhg.study.diagnostics.eval_mode import main

if __name__ == "__main__":
    main()
