"""See :mod:`sb3_rlhg.study.diagnostics.budget_controller`."""

from sb3_rlhg.study.diagnostics.budget_controller import main

if __name__ == "__main__":
    main()
