"""The test pipeline's stages (`virtual_test.chain`: measure, estimate, identify, compare)
against the same parts composed by hand, and `hammerlab identify`'s use of the identify
stage."""

from __future__ import annotations

import zlib

import numpy as np
import pytest

from hammerlab.frf.estimators import h1_h2, pool
from hammerlab.identification.pooled_runs import identify_test
from hammerlab.virtual_test.chain import (build_chain, identify, identify_settings, run_test,
                                          windows)
from hammerlab.virtual_test.config import load_test
from hammerlab.virtual_test.records import autorange, record_run

SMALL = {"acquisition": {"runs": 2, "hits_per_run": 4}}


@pytest.fixture(scope="module", params=["polymax", "peaks"])
def test3(request):
    spec = load_test("test3", overrides=dict(SMALL, processing={"method": request.param}))
    return spec, build_chain(spec), run_test(spec)


def test_run_test_is_the_parts_composed_by_hand(test3):
    """Each run's records and FRF are, bit for bit, autorange then record_run on the
    generators the test's seed and name spawn (ranging first), and h1_h2 over the accepted
    hits; the pooled FRF is their pool."""
    spec, chain, res = test3
    seeds = np.random.SeedSequence([spec.seed, zlib.crc32(spec.name.encode())]).spawn(3)
    rngs = [np.random.default_rng(s) for s in seeds]
    ranges = autorange(chain, rngs[0])
    assert res.ranges_v == ranges
    fs = chain.daq.sample_rate_hz
    wf, wr = windows(spec, chain.daq.n_samples, fs)
    ests = []
    for r, run in zip((1, 2), res.runs):
        force, resp, rows = record_run(chain, r, rngs[r], ranges)
        ests.append(h1_h2(force, resp, fs, wf, wr, bandwidth_hz=spec.acquisition.bandwidth_hz,
                          use=np.array([h.accepted for h in rows])))
        assert np.array_equal(run.force_n, force) and np.array_equal(run.response_ms2, resp)
        assert run.hits == tuple(rows)
        for name in ("H1", "H2", "coherence", "Gff"):
            assert np.array_equal(getattr(run.frf, name), getattr(ests[-1], name)), name
    assert np.array_equal(res.average.H1, pool(ests).H1)


def test_identify_stage_is_the_method_of_the_settings(test3):
    """The identify stage gives the test's modes: the wide-band method's are
    identify_test's on the runs and the pooled FRF; peak picking's are each run's peaks
    (the runs' peaks of the result)."""
    spec, _, res = test3
    found = identify([r.frf for r in res.runs], res.average, identify_settings(spec.processing))
    assert found.method == spec.processing.method
    hz = sorted(e.frequency_hz for e in found.estimates)
    assert hz == sorted(r.peak_hz_mean for r in res.summary)
    if spec.processing.method == "peaks":
        assert found.identification is None
        assert found.run_peaks == tuple(r.peaks for r in res.runs)
    else:
        p = spec.processing
        ident = identify_test([r.frf for r in res.runs], res.average,
                              band_hz=(p.f_min_hz, p.f_max_hz),
                              exp_window_tau_s=p.exponential_tau_s, max_order=p.max_order)
        assert [m.frequency_hz for m in found.identification.modes] == \
            [m.frequency_hz for m in ident.modes]
        assert found.run_peaks == ()
