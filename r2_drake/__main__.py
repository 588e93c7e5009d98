"""`python -m r2_drake` is the `r2-sim` console script."""

from r2_drake.cli import main

raise SystemExit(main())
