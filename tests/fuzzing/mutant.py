"""A mutant: one hostile edit of the configs tree, the command that reads it, and what
that command must do."""

from __future__ import annotations

from dataclasses import dataclass

REJECT = "reject"
ACCEPT = "accept"

#: placeholder for the sandbox's absolute path inside file contents and arguments
SANDBOX = "@SANDBOX@"

#: wall-clock limits: a refusal must come within 10 s; a control mutant runs
#: a short test (1 run of 3 hits), a short campaign or a one-parameter calibration
REJECT_TIMEOUT_S = 10.0
ACCEPT_TIMEOUT_S = 60.0


@dataclass(frozen=True)
class Mutant:
    """One mutant of the shipped configs.

    Attributes
    ----------
    id:
        Stable, unique name (``config kind/file/mutation/key``), used as the test id.
    kind:
        Config kind: ``test``, ``stage``, ``campaign``, ``bearing`` or ``calibration``.
    category:
        Mutation kind (``nan``, ``unknown_key``, ``alias_bomb``, ``control`` ...).
    file:
        The mutated file, relative to the sandbox (``configs/tests/common.yaml``).
    content:
        The mutated file's bytes (`SANDBOX` stands for the sandbox path).
    argv:
        The hammerlab arguments; ``{configs}``, ``{out}``, ``{work}``, ``{sandbox}`` are
        filled in per sandbox.
    expect:
        `REJECT` (exit 2, one line naming the file) or `ACCEPT` (exit 0).
    blame:
        Base names of the files the error line may name (the one holding the bad value;
        two when the value is missing from a merge of both).
    keys:
        Key names of which the error line must name one (empty: no key to name).
    keypath:
        Schema pattern of the mutated key (``acquisition.runs``, ``bearings.*.stiffness``);
        empty for edits of the file as text (garbage, aliases).
    description:
        One line for people: what was changed.
    setup:
        Extra files ``(relative path, bytes)`` created before the run (victims), or
        ``(relative path, token)`` for a file bytes cannot describe (a FIFO, a folder, a
        sparse file, a link: `oracle.make_special`).
    allowed_writes:
        Sandbox-relative folders an accepted run may write into.
    """

    id: str
    kind: str
    category: str
    file: str
    content: bytes
    argv: tuple
    expect: str
    blame: tuple
    keys: tuple = ()
    keypath: str = ""
    description: str = ""
    setup: tuple = ()
    allowed_writes: tuple = ("work/out",)

    @property
    def command(self) -> str:
        """The hammerlab subcommand the mutant drives."""
        return self.argv[0]

    @property
    def timeout_s(self) -> float:
        return REJECT_TIMEOUT_S if self.expect == REJECT else ACCEPT_TIMEOUT_S
