"""See :mod:`sb3_rlhg.study.diagnostics.agent_only`."""

from sb3_rlhg.study.diagnostics.agent_only import main

if __name__ == "__main__":
    main()
