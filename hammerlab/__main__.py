"""`python -m hammerlab`: the same command line as the `hammerlab` console script."""

from .entry import main

if __name__ == "__main__":
    main()
