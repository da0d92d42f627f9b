"""`python -m tools.reproduce`: see tools/reproduce/__init__.py."""

from tools.reproduce import main

raise SystemExit(main())
