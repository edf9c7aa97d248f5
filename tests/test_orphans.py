"""No process outlives the command that started it, and a campaign survives its cluster.

Real commands in child processes (``fuzzing.faults_process``, which the fault harness
``bench/fuzz_cli.py`` runs too, with more phases):

* `run survey` killed with SIGKILL while its pool measures: every descendant (the pool's
  workers) is gone within a few seconds;
* a campaign on a real Dask cluster (``dask scheduler`` and ``dask worker`` processes)
  whose every worker is killed, then (resumed) whose scheduler is killed: each time one
  line and exit 2 within the stated time; resumed on a new cluster it completes, every
  case with the modes of the campaign run whole.

The watch of a worker whose parent is gone is also checked without the Linux
parent-death signal (macOS has none): the thread alone must end it.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import time

import pytest

from fuzzing import faults_process, proc

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"),
                                reason="the descendants are read from /proc")


def test_a_survey_killed_while_measuring_leaves_no_worker(tmp_path):
    assert faults_process.survey_parent_kill(tmp_path, "measuring") is None


def test_a_campaign_stops_on_a_lost_cluster_and_resumes_to_the_same_results(tmp_path):
    pytest.importorskip("distributed")
    assert faults_process.dask_loss(tmp_path) is None


def test_a_finished_case_whose_worker_died_is_not_waited_for_forever(tmp_path):
    """The race the harness met 1 time in 2 on loaded cores, made certain: a case is
    finished, then its worker (which holds the result) dies before the campaign fetches
    it. The fetch gives up within its timeout (the campaign puts the case back and its
    cluster checks stop it); without a timeout it blocked for good."""
    pytest.importorskip("distributed")
    from distributed import Client, wait
    from hammerlab.campaigns import runner
    cluster = faults_process.Cluster(tmp_path, n_workers=1)
    try:
        with Client(cluster.address, timeout="30s") as client:
            fut = client.submit(sum, [1, 2], pure=False)
            wait(fut, timeout=60)
            assert fut.status == "finished"
            cluster.kill_workers()
            t0 = time.monotonic()
            assert runner._fetch(fut, cluster.address) is runner.NOT_FETCHED
            assert time.monotonic() - t0 < 4 * runner.CLUSTER_ASK_S
    finally:
        cluster.close()


WATCHED = textwrap.dedent("""
    import os, sys, time
    import hammerlab.lifeline as lifeline
    lifeline._parent_death_signal = lambda: None      # as on macOS: the watch alone
    owner = os.getpid()
    child = os.fork()
    if child == 0:
        lifeline.die_with_parent(owner)
        time.sleep(60)
        os._exit(0)
    print(child, flush=True)
    time.sleep(0.5)
    os._exit(0)                                       # the owner goes; its child must too
""")


def test_without_the_death_signal_the_watch_ends_an_orphaned_worker():
    out = subprocess.run([sys.executable, "-c", WATCHED], capture_output=True, text=True,
                         timeout=60, env=faults_process.env())
    child = int(out.stdout.split()[0])
    deadline = time.monotonic() + faults_process.ORPHAN_GRACE_S
    while proc.alive(child) and time.monotonic() < deadline:
        time.sleep(0.05)
    alive = proc.alive(child)
    if alive:
        os.kill(child, 9)
    assert not alive, "the orphaned worker outlived its parent's watch"
