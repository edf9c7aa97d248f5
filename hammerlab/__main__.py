"""`python -m hammerlab`: the same command line as the `hammerlab` console script."""

from .entry import main

main()
