"""See :mod:`sb3_rlhg.study.diagnostics.headroom`."""

from sb3_rlhg.study.diagnostics.headroom import main

if __name__ == "__main__":
    main()
