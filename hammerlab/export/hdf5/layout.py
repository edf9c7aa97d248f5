"""The hammerlab-impact HDF5 layout: its name and version, and the H1 recipe it records.

The layout is documented path by path in ``docs/hdf5-layout.md``:

* ``/`` (attributes): format, version, creation time, seed, the resolved test config and
  the stage config as YAML text (enough to rerun the test exactly);
* ``/model``: M, K, C at the pose (sensor masses included), the modes, DOF labels, the
  bodies, points and added masses as tables;
* ``/sections/<test>``: the test settings as attributes, the channel table, the paper's
  table rows, the summary and comparison tables, the run average (with the synthesis of
  the identified model beside its H1, `SYNTHESIS`, when the wide-band method identified
  the test) and one group per run ``runs/run_NN`` with ``time/`` (every hit, rejected
  ones too), ``frf/`` (H1, H2, coherence, spectra and the exact windows), ``peaks`` and
  ``hits``.

Conventions: every dataset has a ``unit`` attribute (SI; ``"1"`` dimensionless, ``""`` only
for strings and booleans) and a ``quantity`` attribute; tables are compound datasets with a
``column_units`` attribute (one unit per field), strings are UTF-8 variable length, and
attribute names end in their unit (``sample_rate_hz``, ``pretrigger_s``).
"""

from __future__ import annotations

__all__ = ["USERBLOCK_SIZE", "USERBLOCK_MAGIC", "FORMAT_NAME", "FORMAT_VERSION", "FORMAT", "H1_RECIPE", "REQUIRED_ROOT_ATTRS",
           "REQUIRED_MODEL", "REQUIRED_SECTION", "REQUIRED_SECTION_ATTRS", "REQUIRED_RUN",
           "STORE_ATTR", "STORE_MODES", "DERIVED_H2_ATTR", "DERIVED_H2_TEXT", "TIME_RECORDS",
           "SYNTHESIS", "SYNTHESIS_ATTRS", "SYNTHESIS_MODEL", "CORRELATION_TEXT",
           "ERROR_TEXT", "required_section", "required_run"]

#: the file starts with a user block (HDF5 ignores it) holding the SHA-256 of the rest of
#: the file, so that corruption is found before the HDF5 library parses anything
USERBLOCK_SIZE = 512
USERBLOCK_MAGIC = b"hammerlab-impact user block; sha256 of bytes 512..end: "

FORMAT_NAME = "hammerlab-impact"
FORMAT_VERSION = 1
FORMAT = f"{FORMAT_NAME}/{FORMAT_VERSION}"

H1_RECIPE = """\
H1 from time/ alone (hammerlab.frf.estimators.h1_h2, Bendat & Piersol 2010 ch. 9):
  a = time/accepted; fs = time@sample_rate_hz; n = samples; dt = 1/fs; T = n dt
  F = dt * rfft(frf/window_force * time/force[a], axis=-1)           (hits, n//2+1), N s
  Y = dt * rfft(frf/window_response * time/response[a], axis=-1)     (hits, ch, n//2+1), (m/s^2) s
  Gff = k (1/T) mean(|F|^2, hits); Gfy = k (1/T) mean(conj(F)[:, None] * Y, hits);
  Gyy = k (1/T) mean(|Y|^2, hits); k = 2 except 1 at DC and (n even) Nyquist
  H1 = Gfy / Gff; H2 = Gyy / conj(Gfy); coherence = |Gfy|^2 / (Gff Gyy)
  keep the lines 0 <= f <= bandwidth_hz: the first len(frf/frequency_hz) lines"""


# what every reader of the layout relies on (checked by `checker.check_file`)
REQUIRED_ROOT_ATTRS = ("format", "hammerlab_version", "created_utc", "seed", "test",
                       "config_yaml", "stage_yaml")
REQUIRED_MODEL = ("M", "K", "C", "dof_labels", "dof_units", "modes/frequency_hz",
                  "modes/damping_ratio", "modes/label", "modes/shapes", "modes/kinetic_energy",
                  "modes/rigid", "bodies", "points", "added_masses")
REQUIRED_SECTION = ("channels", "paper_table", "summary", "comparison", "outside_band",
                    "average/frequency_hz",
                    "average/H1", "average/H2", "average/coherence", "runs")
REQUIRED_SECTION_ATTRS = ("description", "excitation_dof_id", "response_dof_ids",
                          "hammer_model", "hammer_tip", "sensor_model", "sample_rate_hz",
                          "n_samples", "bandwidth_hz", "resolution_hz", "pretrigger_s")
REQUIRED_RUN = ("time/time_s", "time/force", "time/response", "time/accepted",
                "time/reject_reason", "frf/frequency_hz", "frf/H1", "frf/H2", "frf/coherence",
                "frf/Gff", "frf/Gyy", "frf/Gfy", "frf/window_force", "frf/window_response",
                "peaks", "hits")


#: the root attribute naming what a file keeps (files without it are ``full``)
STORE_ATTR = "store"
#: ``full``: everything above (what `hammerlab run` writes); ``frf``: no time records
#: (``time/time_s``, ``time/force``, ``time/response``) and no windows, everything else;
#: ``summary``: the model, the section's tables (summary, comparison, ...) and each run's
#: ``peaks`` and ``hits`` tables, no spectra, FRFs or identification (docs/hdf5-layout.md)
STORE_MODES = ("full", "frf", "summary")
#: what only a full file holds in each run group
TIME_RECORDS = ("time/time_s", "time/force", "time/response", "frf/window_force",
                "frf/window_response")
#: a reduced file leaves H2 out where it is exactly the stored spectra's (the group then
#: carries this attribute; the reader recomputes it bit for bit)
DERIVED_H2_ATTR = "H2_derived"
DERIVED_H2_TEXT = ("H2 = Gyy / conj(Gfy) of the stored spectra, bit for bit "
                   "(hammerlab.frf.estimators.estimate_from_spectra); not stored")
_AVERAGE = tuple(x for x in REQUIRED_SECTION if x.startswith("average/"))

#: the average's H1 synthesised from the identified model (`identification.synthesis`),
#: channels x lines like H1, NaN outside the identification band: written beside H1 when
#: the wide-band method identified the test (not with peak picking, which has no model),
#: with the attributes SYNTHESIS_ATTRS; its identification/diagram/modes then holds the
#: whole model (SYNTHESIS_MODEL)
SYNTHESIS = "average/H1_synthesis"
SYNTHESIS_ATTRS = ("synthesis_correlation", "synthesis_error_pct", "band_hz", "n_modes",
                   "n_background_poles", "model", "correlation_definition",
                   "error_definition")
SYNTHESIS_MODEL = ("modal_pole_rad_s", "background_pole_rad_s", "background_residues")
CORRELATION_TEXT = ("abs(sum(H1 conj(Hs)))^2 / (sum(abs(H1)^2) sum(abs(Hs)^2)) over the "
                    "lines of band_hz, per channel (Testlab's synthesis correlation), 0..1")
ERROR_TEXT = ("100 sum(abs(H1 - Hs)^2) / sum(abs(H1)^2) over the lines of band_hz, per "
              "channel: the share of the measured energy the synthesis does not explain, %")


def required_section(store: str) -> tuple:
    """What a section must hold in a file of the store mode ``store``."""
    return tuple(x for x in REQUIRED_SECTION if store != "summary" or x not in _AVERAGE)


def required_run(store: str) -> tuple:
    """What each ``runs/run_NN`` must hold in a file of the store mode ``store``."""
    if store == "full":
        return REQUIRED_RUN
    if store == "frf":
        return tuple(x for x in REQUIRED_RUN if x not in TIME_RECORDS)
    return ("peaks", "hits")
