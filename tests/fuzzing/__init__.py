"""A hostile-input harness for the hammerlab CLI.

`generate` makes seeded mutants of every shipped config kind, each with the command that
reads it and the outcome it must have; `run_mutant` / `run_all` run the real CLI as a
child process in a sandbox copy of ``configs/`` and apply the oracle (`oracle.judge`).
``tests/test_fuzz_cli.py`` runs a bounded sample in CI, ``bench/fuzz_cli.py`` the full set.
"""

from .generate import generate, sample
from .mutant import ACCEPT, REJECT, Mutant
from .oracle import Failure, Verdict, run_all, run_mutant

__all__ = ["generate", "sample", "Mutant", "ACCEPT", "REJECT", "Failure", "Verdict",
           "run_all", "run_mutant"]
