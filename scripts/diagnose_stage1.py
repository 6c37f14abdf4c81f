"""See :mod:`sb3_rlhg.study.diagnostics.stage1`."""

from sb3_rlhg.study.diagnostics.stage1 import main

if __name__ == "__main__":
    main()
