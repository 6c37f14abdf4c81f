"""See :mod:`wrappers.demos.clone`: ``.venv/bin/python scripts/clone_partner.py --help``."""

from wrappers.demos.clone import main

if __name__ == "__main__":
    main()
