"""The hammerlab-impact HDF5 layout, declared once: every group, dataset, table and
attribute a file holds, with its unit, quantity, shape and the store modes that keep it.

`IMPACT` is the test file (``hammerlab-impact/1``, `writer.write_result`), `SURVEY` the
survey file (``hammerlab-survey/1``, `survey.write_survey`) and `IDENTIFICATION_FILE` the
file of ``hammerlab identify`` (``hammerlab-identification/1``). Each `Entry` is one path
pattern (``<test>``: the section's name; ``run_NN``: every run). What derives from the
table:

* the writers take each dataset's ``unit`` and ``quantity`` attributes, and a table's
  columns, from its entry (`writer.write_result`, `survey.write_survey`), so a path
  written without an entry fails;
* the checker requires every entry `required` in the file's store mode whose parent is
  there (`checker.check_file`), and refuses time records in a reduced file;
* the reader reads no more than a store mode keeps (`reader.read_result`);
* ``docs/hdf5-layout.md`` is generated from it (`layout_doc`); tests hold the committed
  page to the generated one and a written file of each store mode to the table.

Conventions: every dataset has a ``unit`` attribute (SI; ``"1"`` dimensionless, ``""``
only for strings and booleans) and a ``quantity`` attribute; tables are compound datasets
with a ``column_units`` attribute (one unit per field), strings are UTF-8 variable length,
and attribute names end in their unit (``sample_rate_hz``, ``pretrigger_s``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

__all__ = ["USERBLOCK_SIZE", "USERBLOCK_MAGIC", "FORMAT_NAME", "FORMAT_VERSION", "FORMAT",
           "H1_RECIPE", "STORE_ATTR", "STORE_MODES", "DERIVED_H2_ATTR", "DERIVED_H2_TEXT",
           "SYNTHESIS", "SYNTHESIS_MODEL", "CORRELATION_TEXT", "ERROR_TEXT", "Entry",
           "IMPACT", "SURVEY", "IDENTIFICATION_FILE", "LAYOUTS", "TIME_RECORDS",
           "normalise", "entry_for", "concrete"]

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

#: the root attribute naming what a file keeps (files without it are ``full``)
STORE_ATTR = "store"
#: ``full``: everything (what `hammerlab run` writes); ``frf``: no time records and no
#: windows; ``summary``: the model, the section's tables and each run's ``peaks`` and
#: ``hits`` (each entry's `Entry.stores`)
STORE_MODES = ("full", "frf", "summary")
FULL = ("full",)
FRF = ("full", "frf")
#: a reduced file leaves H2 out where it is exactly the stored spectra's (the group then
#: carries this attribute; the reader recomputes it bit for bit)
DERIVED_H2_ATTR = "H2_derived"
DERIVED_H2_TEXT = ("H2 = Gyy / conj(Gfy) of the stored spectra, bit for bit "
                   "(hammerlab.frf.estimators.estimate_from_spectra); not stored")

#: the average's H1 synthesised from the identified model (`identification.synthesis`),
#: written beside H1 when the wide-band method identified the test; its model is the
#: section's identification/diagram/modes (`SYNTHESIS_MODEL`)
SYNTHESIS = "average/H1_synthesis"
SYNTHESIS_MODEL = ("modal_pole_rad_s", "background_pole_rad_s", "background_residues")
CORRELATION_TEXT = ("abs(sum(H1 conj(Hs)))^2 / (sum(abs(H1)^2) sum(abs(Hs)^2)) over the "
                    "lines of band_hz, per channel (Testlab's synthesis correlation), 0..1")
ERROR_TEXT = ("100 sum(abs(H1 - Hs)^2) / sum(abs(H1)^2) over the lines of band_hz, per "
              "channel: the share of the measured energy the synthesis does not explain, %")


@dataclass(frozen=True)
class Entry:
    """One path of a layout.

    ``path``: the pattern (``/a/b`` an object, ``/a/b@c`` an attribute of it; ``<test>``
    and ``run_NN`` stand for the section and every run). ``kind``: ``group``, ``dataset``,
    ``table`` (a compound dataset) or ``attribute``. ``shape``: in words (``channels x
    lines``). ``unit``: the dataset's ``unit`` attribute (SI, ``1`` dimensionless, empty
    for text and booleans; a table's units are per column); for an attribute the unit its
    name ends in. ``quantity``: the ``quantity`` attribute written (``{name}`` fields are
    filled by the writer), or what a group or attribute is. ``doc``: the page's longer
    text where it says more than ``quantity``. ``stores``: the store modes that keep it.
    ``required``: a reader relies on it, so the checker requires it where its parent is
    there. ``derived``: an attribute of its group that stands for it in a reduced file.
    ``columns``: a table's fields, space-separated, with ``columns_note``. ``listed``:
    documented on its own row (False: by a reference in the prose).
    """

    path: str
    kind: str
    shape: str = ""
    unit: str = ""
    quantity: str = ""
    doc: str = ""
    stores: tuple = STORE_MODES
    required: bool = False
    derived: str = ""
    columns: str = ""
    columns_note: str = ""
    listed: bool = True

    @property
    def parent(self) -> str:
        """The path of the object this entry belongs to (``/`` for the root's)."""
        if "@" in self.path:
            return self.path.split("@", 1)[0] or "/"
        return self.path.rsplit("/", 1)[0] or "/"

    def kept(self, store: str) -> bool:
        return store in self.stores

    def text(self) -> str:
        """What the page says of it."""
        return self.doc or self.quantity


E = Entry

def _driving_point_tables(g: str) -> tuple:
    """The two driving-point tables (`writer.write_driving_points`) in the group ``g``,
    the same in a test's file and a survey's."""
    return (
        E(f'{g}/driving_points', 'table',
          quantity="each driving point (a response and an excitation on one point and "
                   "axis): verdicts (Im H > 0 at every resonance, residues of one sign, an "
                   "anti-resonance between resonances that peak) and the share of coherent "
                   "lines with phase within 0..180 deg",
          doc='each driving point: its verdicts',
          columns='dof ok imag_one_sign residues_one_sign antiresonances_ok phase_fraction'),
        E(f'{g}/driving_point_resonances', 'table',
          quantity='each driving point at each resonance: resonance line (Hz), Im of the '
                   'accelerance ((m/s^2)/N), Im of the residue (m/(N s)), whether |H| '
                   'peaks, the next anti-resonance (Hz), its depth (dB) and verdict',
          doc='each driving point at each resonance',
          columns='dof mode frequency_hz imag_accelerance imag_residue peaks '
                  'antiresonance_hz antiresonance_depth_db antiresonance_ok'))


def _mode_set(g: str, outputs: str) -> tuple:
    """The datasets of one set of selected modes (`Identification`) in the group ``g``:
    the pooled FRF's (``diagram/modes``) and each run's (``runs/run_NN``)."""
    return (
        E(g + '/frequency_hz', 'dataset', shape='modes',
          unit='Hz', quantity='natural frequency (window removed)'),
        E(g + '/damping_ratio', 'dataset',
          shape='modes', unit='1', quantity='viscous damping ratio (window removed)'),
        E(g + '/frequency_hz_std', 'dataset',
          shape='modes', unit='Hz',
          quantity='standard deviation from the maximum-likelihood covariance'),
        E(g + '/damping_ratio_std', 'dataset',
          shape='modes', unit='1',
          quantity='standard deviation from the maximum-likelihood covariance'),
        E(g + '/mpc', 'dataset', shape='modes',
          unit='1', quantity='modal phase collinearity'),
        E(g + '/mpd_deg', 'dataset', shape='modes',
          unit='deg', quantity='mean phase deviation'),
        E(g + '/complexity', 'dataset', shape='modes',
          unit='1', quantity='mode complexity: energy share in quadrature with the best line '
                            '(0 real, 0.5 isotropic)'),
        E(g + '/cluster_size', 'dataset', shape='modes',
          unit='1', quantity="poles of the stabilization diagram in the mode's cluster",
          doc="poles of the diagram in the mode's cluster (0: added by the misfit search)"),
        E(g + '/shapes', 'dataset',
          shape=outputs + ' x modes', unit='1',
          quantity='mode shapes at the response channels, largest component 1, '
                   'channels x modes'),
        E(g + '/residues', 'dataset',
          shape=outputs + ' x references x modes', unit='m/(N s)',
          quantity='residues, channels x references x modes'),
        E(g + '/lower_residual', 'dataset',
          shape=outputs + ' x references', unit='(m/s^2)/N',
          quantity='lower residual (mass line), channels x references'),
        E(g + '/upper_residual', 'dataset',
          shape=outputs + ' x references', unit='m/N',
          quantity='upper residual (stiffness line), channels x references'),
    )


def identification(p: str, outputs: str = "channels", test: bool = True,
                   stores: tuple = FRF, listed: bool = True) -> tuple:
    """The entries of an identification group at ``p`` (`writer.write_identification_group`
    for a test, ``test=False`` the survey's, which has no synthesis model, no mean shapes
    and names its outputs elsewhere); ``outputs`` names the shapes' first axis."""
    def T(*a, **k):
        return E(*a, **k) if test else None
    rows = (
        E(p, 'group', quantity='the identification'),
        E(p + '@method', 'attribute', quantity='`polymax` or `peaks`'),
        T(p + '@channels', 'attribute',
          quantity="response point ids, the outputs' order"),
        E(p + '@max_order', 'attribute', unit='1',
          quantity='highest pLSCF model order'),
        E(p + '@min_order', 'attribute', unit='1',
          quantity='lowest model order'),
        E(p + '@band_hz', 'attribute', shape='2', unit='Hz',
          quantity='identification band'),
        E(p + '@weighting', 'attribute',
          quantity='how the lines were weighted (`coherence`: var(H1) from coherence and '
                   'averages)'),
        E(p + '@exp_window_tau_s', 'attribute', unit='s',
          quantity='exponential window removed from every pole (NaN: none)'),
        E(p + '@n_runs', 'attribute', unit='1',
          quantity='runs identified'),
        T(p + '@selection', 'attribute',
          quantity='`auto` (the automatic selection; `hammerlab run`) or `manual` (the '
                   'user\'s pick, `hammerlab identify --select/--poles`: see "The '
                   'identification file")'),
        E(p + '/diagram', 'group',
          quantity='the stabilization diagram of the pooled FRF'),
        E(p + '/diagram@frf', 'attribute',
          quantity='which FRF was identified'),
        E(p + '/diagram@indicator_kind', 'attribute',
          quantity='`sum` (sum of abs(H)) or `cmif`'),
        E(p + '/diagram/pole_order', 'dataset', shape='poles',
          unit='1', quantity='model order of each pole'),
        E(p + '/diagram/pole_frequency_hz', 'dataset', shape='poles',
          unit='Hz', quantity='natural frequency of each pole (window removed)'),
        E(p + '/diagram/pole_damping_ratio', 'dataset', shape='poles',
          unit='1', quantity='damping ratio of each pole'),
        E(p + '/diagram/pole_stability', 'dataset', shape='poles',
          unit='1',
          quantity='stability class against the previous order: 0 new, 1 f, 2 f+d, '
                   '3 f+d+vector'),
        E(p + '/diagram/pole_selected', 'dataset', shape='poles',
          unit='1', quantity="index of the selected mode the pole's cluster gave, -1 none"),
        E(p + '/diagram/indicator_frequency_hz', 'dataset',
          shape='lines', unit='Hz', quantity='lines of the mode indicator'),
        E(p + '/diagram/mode_indicator', 'dataset',
          shape='curves x lines', unit='(m/s^2)/N',
          quantity='sum of |H| (one curve) or CMIF singular values, curves x lines'),
        E(p + '/diagram/modes', 'group',
          quantity='the modes selected on the pooled FRF'),
        *_mode_set(p + '/diagram/modes', outputs),
        T(p + '/diagram/modes/modal_pole_rad_s', 'dataset',
          shape='modes', unit='rad/s',
          quantity='pole of each mode, -zeta w_n + i w_n sqrt(1 - zeta^2) (window removed)'),
        T(p + '/diagram/modes/background_pole_rad_s', 'dataset',
          shape='background poles', unit='rad/s',
          quantity='poles of the model not reported as modes (window removed)',
          doc='the poles of the fitted model not reported as modes (complex, window '
              'removed): high-order pLSCF poles that stand for what the modes do not '
              "explain, and modes the checks rejected; the modes' residues were fitted with "
              'them'),
        T(p + '/diagram/modes/background_residues', 'dataset',
          shape=outputs + ' x references x background poles', unit='m/(N s)',
          quantity='their residues, channels x references x background poles',
          doc='their residues (complex); with the modes and the residual terms, the whole '
              'model `average/H1_synthesis` is made of'),
        E(p + '/modes', 'group',
          quantity="the modes paired over the runs (the summary's)"),
        T(p + '/modes@paired_over', 'attribute',
          quantity="how the runs' estimates of a mode were obtained and combined"),
        E(p + '/modes/frequency_hz', 'dataset', shape='modes',
          unit='Hz', quantity='natural frequency, mean over the runs'),
        E(p + '/modes/frequency_hz_std', 'dataset', shape='modes',
          unit='Hz', quantity='run-to-run standard deviation (ddof 1)'),
        E(p + '/modes/damping_ratio', 'dataset', shape='modes',
          unit='1', quantity='damping ratio, mean over the runs'),
        E(p + '/modes/damping_ratio_std', 'dataset', shape='modes',
          unit='1', quantity='run-to-run standard deviation (ddof 1)'),
        E(p + '/modes/n_runs', 'dataset', shape='modes', unit='1',
          quantity='runs the mode was found in'),
        E(p + '/modes/mpc', 'dataset', shape='modes', unit='1',
          quantity='modal phase collinearity, mean'),
        T(p + '/modes/shapes', 'dataset', shape=outputs + ' x modes',
          unit='1', quantity='mean mode shapes at the response channels, channels x modes'),
        E(p + '/runs', 'group', quantity="each run's modes"),
        E(p + '/runs/run_NN', 'group',
          quantity="one run's selected modes"),
        *_mode_set(p + '/runs/run_NN', outputs),
    )
    from dataclasses import replace
    return tuple(replace(e, stores=stores, listed=listed) for e in rows if e is not None)


#: the test file, ``hammerlab-impact/1``
IMPACT = (
    E('/', 'group', quantity="the file's root", required=True),
    E('/@format', 'attribute', quantity='layout name and version, `hammerlab-impact/1`',
      required=True),
    E('/@hammerlab_version', 'attribute', quantity='version of the writing code',
      required=True),
    E('/@created_utc', 'attribute', quantity='ISO 8601 time of writing, UTC', required=True),
    E('/@seed', 'attribute',
      quantity="the test's random seed (same seed, same numbers bit for bit)", required=True),
    E('/@test', 'attribute', quantity='the section name, `<test>`', required=True),
    E('/@config_yaml', 'attribute',
      quantity='the whole resolved test configuration (`TestSpec.resolved`) as YAML; its '
               '`stage` and `table` name their files like `config_file`',
      required=True),
    E('/@config_file', 'attribute',
      quantity='where that configuration was read from: a shipped config by name '
               "(`test3`), else the path relative to this file's folder (no absolute "
               'path of the machine is stored)'),
    E('/@stage_yaml', 'attribute',
      quantity='the stage configuration (`Stage.config`) as YAML', required=True),
    E('/@stage_file', 'attribute',
      quantity='where the stage configuration was read from (as `config_file`)'),
    E('/@rerun', 'attribute', quantity='how to rerun the test from the two YAML attributes'),
    E('/@store', 'attribute',
      quantity='what the file keeps: `full` (everything on this page; `hammerlab run`), '
               '`frf` or `summary` (the reduced files of a campaign, see "Store modes" '
               'below); a file without it is `full`'),
    E('/@elapsed_s', 'attribute',
      quantity='wall time of the simulation, s (0 with `SOURCE_DATE_EPOCH` set)'),
    E('/@attributes_sha256', 'attribute',
      quantity='SHA-256 over every attribute of the file (see Integrity)'),
    E('/model', 'group', quantity='the stage model the test ran on', required=True),
    E('/model@stage', 'attribute', quantity='stage name'),
    E('/model@source', 'attribute', quantity='the paper the model comes from'),
    E('/model@motors', 'attribute', quantity='`servo` (loops closed) or `free`'),
    E('/model@pose_axes', 'attribute', quantity='names of the travel axes'),
    E('/model@pose_m', 'attribute', unit='m', quantity='pose along each travel axis'),
    E('/model@n_dof', 'attribute', unit='1', quantity='number of DOFs (6 per body)'),
    E('/model/M', 'dataset', shape='dof x dof', unit='kg | kg m | kg m^2',
      quantity='mass matrix, sensor masses included; SI by DOF pair: translation '
               'rows/columns in m, rotation in rad (dof_units), rotations about global '
               'axes through the body reference point',
      required=True),
    E('/model/K', 'dataset', shape='dof x dof', unit='N/m | N/rad | N m/rad',
      quantity='stiffness matrix at the pose; SI by DOF pair: translation rows/columns '
               'in m, rotation in rad (dof_units), rotations about global axes through '
               'the body reference point',
      required=True),
    E('/model/C', 'dataset', shape='dof x dof', unit='N s/m | N s/rad | N m s/rad',
      quantity='equivalent viscous damping C = M Phi diag(2 zeta w) Phi^T M; SI by DOF '
               'pair: translation rows/columns in m, rotation in rad (dof_units), '
               'rotations about global axes through the body reference point',
      required=True),
    E('/model/dof_labels', 'dataset', shape='dof',
      quantity='DOF names <body>.<x|y|z|rx|ry|rz>',
      doc='`<body>.x`, `.y`, `.z`, `.rx`, `.ry`, `.rz` per body', required=True),
    E('/model/dof_units', 'dataset', shape='dof', quantity='unit of each DOF', required=True),
    E('/model/modes', 'group', quantity='modes of (M, K)', required=True),
    E('/model/modes/frequency_hz', 'dataset', shape='modes', unit='Hz',
      quantity='undamped natural frequency', required=True),
    E('/model/modes/damping_ratio', 'dataset', shape='modes', unit='1',
      quantity='modal damping ratio (modal strain energy)', required=True),
    E('/model/modes/label', 'dataset', shape='modes',
      quantity='dominant body and motion by kinetic energy share', required=True),
    E('/model/modes/shapes', 'dataset', shape='dof x modes', unit='mass-normalised',
      quantity='mode shapes, DOFs x modes, phi^T M phi = I (DOF units: dof_units)',
      required=True),
    E('/model/modes/kinetic_energy', 'dataset', shape='dof x modes', unit='1',
      quantity='kinetic energy share of each DOF, DOFs x modes', required=True),
    E('/model/modes/rigid', 'dataset', shape='modes', quantity='rigid-body (mechanism) mode',
      required=True),
    E('/model/bodies', 'table',
      quantity='rigid bodies; x/y/z: reference point (centre of mass) at the pose',
      required=True, columns='number name label mass_kg x_m y_m z_m uff_node',
      columns_note='(x/y/z: the reference point, the centre of mass at the pose)'),
    E('/model/points', 'table', quantity='named points; x/y/z: position at the pose, global',
      required=True, columns='name body x_m y_m z_m description uff_node',
      columns_note='(x/y/z: position at the pose, global)'),
    E('/model/added_masses', 'table',
      quantity='point masses added to the bodies (the accelerometers)', required=True,
      columns='name point mass_kg'),
    E('/sections', 'group', quantity='group of the tests in the file (one)', required=True),
    E('/sections/<test>', 'group', quantity='the test, a Testlab section', required=True),
    E('/sections/<test>@test', 'attribute', quantity='test name'),
    E('/sections/<test>@description', 'attribute', quantity='what the test does',
      required=True),
    E('/sections/<test>@excitation_point', 'attribute', quantity='point hit by the hammer'),
    E('/sections/<test>@excitation_direction', 'attribute',
      quantity='direction of the hit, e.g. `-Z`'),
    E('/sections/<test>@excitation_dof_id', 'attribute',
      quantity='`<point>:<direction>` of the force reference', required=True),
    E('/sections/<test>@response_points', 'attribute',
      quantity='response points, channel order'),
    E('/sections/<test>@response_directions', 'attribute',
      quantity='response directions, channel order'),
    E('/sections/<test>@response_dof_ids', 'attribute',
      quantity='response point ids, channel order', required=True),
    E('/sections/<test>@shows', 'attribute', quantity='motions the test is meant to show'),
    E('/sections/<test>@hammer_model', 'attribute', quantity='instrumented hammer',
      required=True),
    E('/sections/<test>@hammer_tip', 'attribute', quantity='hammer tip', required=True),
    E('/sections/<test>@hammer_sensitivity_v_per_n', 'attribute', unit='V/N',
      quantity='force sensitivity'),
    E('/sections/<test>@hammer_range_n', 'attribute', unit='N',
      quantity='hammer force range'),
    E('/sections/<test>@hammer_head_mass_kg', 'attribute', unit='kg',
      quantity='hammer head mass'),
    E('/sections/<test>@nominal_force_n', 'attribute', unit='N',
      quantity='nominal peak force of a hit'),
    E('/sections/<test>@sensor_model', 'attribute', quantity='accelerometer model',
      required=True),
    E('/sections/<test>@sensor_charge_sensitivity_c_per_ms2', 'attribute', unit='C/(m/s^2)',
      quantity='accelerometer charge sensitivity'),
    E('/sections/<test>@amplifier_gain_v_per_c', 'attribute', unit='V/C',
      quantity='charge amplifier gain'),
    E('/sections/<test>@amplifier_range_v', 'attribute', unit='V',
      quantity='charge amplifier output range (saturation)'),
    E('/sections/<test>@response_sensitivity_v_per_ms2', 'attribute', unit='V/(m/s^2)',
      quantity='response channel sensitivity (sensor x amplifier)'),
    E('/sections/<test>@response_overload_ms2', 'attribute', unit='m/s^2',
      quantity="acceleration at which the response chain overloads: the sensor's rating "
               "or the amplifier's saturation, whichever comes first"),
    E('/sections/<test>@sensor_mass_kg', 'attribute', unit='kg',
      quantity='accelerometer mass'),
    E('/sections/<test>@sensor_added_mass', 'attribute',
      quantity='whether that mass is in the model'),
    E('/sections/<test>@sample_rate_hz', 'attribute', unit='Hz',
      quantity='sampling frequency', required=True),
    E('/sections/<test>@n_samples', 'attribute', unit='1', quantity='samples per record',
      required=True),
    E('/sections/<test>@record_length_s', 'attribute', unit='s', quantity='record length'),
    E('/sections/<test>@bandwidth_hz', 'attribute', unit='Hz',
      quantity='analysis bandwidth (fs / 2.56)', required=True),
    E('/sections/<test>@resolution_hz', 'attribute', unit='Hz', quantity='line spacing',
      required=True),
    E('/sections/<test>@adc_bits', 'attribute', unit='1', quantity='ADC resolution'),
    E('/sections/<test>@force_range_v', 'attribute', unit='V',
      quantity='force channel input range'),
    E('/sections/<test>@response_range_v', 'attribute', unit='V',
      quantity='response channel input range'),
    E('/sections/<test>@range_mode', 'attribute',
      quantity='`auto` (autoranged), `fixed`, or per channel (`force auto, response fixed`)'),
    E('/sections/<test>@trigger_level_n', 'attribute', unit='N',
      quantity='force trigger level'),
    E('/sections/<test>@pretrigger_s', 'attribute', unit='s', quantity='pretrigger time',
      required=True),
    E('/sections/<test>@runs', 'attribute', unit='1', quantity='number of runs'),
    E('/sections/<test>@hits_per_run', 'attribute', unit='1',
      quantity='accepted hits averaged per run'),
    E('/sections/<test>@force_window_s', 'attribute', unit='s',
      quantity='force window length'),
    E('/sections/<test>@force_taper_s', 'attribute', unit='s', quantity='force window taper'),
    E('/sections/<test>@exponential_tau_s', 'attribute', unit='s',
      quantity='exponential window time constant (NaN: off)'),
    E('/sections/<test>@exponential_on_force', 'attribute',
      quantity='exponential window also on the force'),
    E('/sections/<test>@min_frequency_hz', 'attribute', unit='Hz',
      quantity='lower end of the analysis band (modes are identified in it)'),
    E('/sections/<test>@max_frequency_hz', 'attribute', unit='Hz',
      quantity='upper end of the analysis band'),
    E('/sections/<test>@min_coherence', 'attribute', unit='1',
      quantity='coherence a peak needs to be trusted'),
    E('/sections/<test>@prominence_db', 'attribute', unit='dB',
      quantity='prominence a peak needs'),
    E('/sections/<test>@noise_force_n', 'attribute', unit='N',
      quantity='force channel noise (rms)'),
    E('/sections/<test>@noise_response_ms2', 'attribute', unit='m/s^2',
      quantity='response channel noise (rms)'),
    E('/sections/<test>/channels', 'table',
      quantity='measurement channels (responses in data order, index -1: the force '
               'reference)',
      required=True,
      columns='index dof_id point direction role uff_node uff_dir transducer '
              'sensitivity_v_per_unit unit',
      columns_note="(`role` is `response` or `reference`; `unit` is the channel's unit, "
                   '`m/s^2` or `N`)'),
    E('/sections/<test>/paper_table', 'table',
      quantity="the paper's modal table rows this test is compared with ({table_file})",
      required=True, columns='row simulation_hz experiment_hz shape shape_text'),
    E('/sections/<test>/summary', 'table',
      quantity='modes seen across the runs (summary.csv)',
      doc='one row per mode seen across the runs: the rows of `summary.csv`', required=True),
    E('/sections/<test>/comparison', 'table',
      quantity='summary rows with a table partner (the comparison)', required=True),
    E('/sections/<test>/model_rows', 'table',
      quantity="the table's rows against the stage's own modes, without the "
               "accelerometers (hammerlab modes --compare)",
      doc="the table's rows against the stage's own modes without the accelerometers, "
          "as `hammerlab modes --compare` matches them (the model's column of `hammerlab "
          "report DIR`'s Table 2): `table_row`, `model_mode` (1-based, empty: no mode), "
          "`model_hz` (Hz), `shape_agrees`, `model_label`",
      columns='table_row model_mode model_hz shape_agrees model_label'),
    E('/sections/<test>/checks', 'group',
      quantity="the driving-point checks of the pooled FRF (a response on the excitation's "
               'point and axis, frf.checks.one_reference_driving_points), over the '
               'analysis band at the identified modes; only in the file of a test that is '
               'a driving point'),
    E('/sections/<test>/checks@band_hz', 'attribute', shape='2', unit='Hz',
      quantity='the band the checks judge'),
    *_driving_point_tables('/sections/<test>/checks'),
    E('/sections/<test>/outside_band', 'table',
      quantity='peaks of the pooled FRF outside the analysis band (coherent, not '
               'identified)',
      doc='peaks of the pooled FRF outside the analysis band (below `min_frequency` or '
          'above `max_frequency`), coherent but not identified: `channel_index`, '
          '`channel`, `frequency_hz` (Hz), `coherence` (1)',
      required=True, columns='channel_index channel frequency_hz coherence'),
    E('/sections/<test>/average', 'group',
      quantity='the run average (the paper averaged its repetitions)', stores=FRF,
      required=True),
    E('/sections/<test>/average@n_runs', 'attribute', unit='1', quantity='runs averaged',
      stores=FRF),
    E('/sections/<test>/average@reference', 'attribute', quantity='force reference point id',
      stores=FRF),
    E('/sections/<test>/average@channels', 'attribute',
      quantity='response point ids, row order', stores=FRF),
    E('/sections/<test>/average@n_averages', 'attribute', unit='1',
      quantity='accepted hits of all runs pooled', stores=FRF),
    E('/sections/<test>/average/frequency_hz', 'dataset', unit='Hz',
      quantity='spectral lines', stores=FRF, required=True),
    E('/sections/<test>/average/H1', 'dataset', unit='(m/s^2)/N',
      quantity='accelerance H1, all runs pooled (their averaged spectra averaged again)',
      doc="pooled H1, channels x lines: the runs' spectral densities averaged again "
          '(weighted by their hits) and H1 = Gfy/Gff formed from those '
          "(`hammerlab.frf.estimators.pool`); not the mean of the runs' H1",
      stores=FRF, required=True),
    E('/sections/<test>/average/H2', 'dataset', unit='(m/s^2)/N',
      quantity='accelerance H2, all runs pooled', stores=FRF, required=True,
      derived=DERIVED_H2_ATTR),
    E('/sections/<test>/average@H2_derived', 'attribute', quantity=DERIVED_H2_TEXT,
      stores=('frf',)),
    E('/sections/<test>/average/coherence', 'dataset', unit='1',
      quantity='ordinary coherence of all runs pooled', stores=FRF, required=True),
    E('/sections/<test>/average/Gff', 'dataset', unit='N^2/Hz',
      quantity='force auto spectral density, all runs pooled',
      doc="pooled force auto spectral density (the runs' Gff weighted by their hits)",
      stores=FRF),
    E('/sections/<test>/average/Gyy', 'dataset', unit='(m/s^2)^2/Hz',
      quantity='response auto spectral densities, all runs pooled', stores=FRF),
    E('/sections/<test>/average/Gfy', 'dataset', unit='N (m/s^2)/Hz',
      quantity='cross spectral densities, all runs pooled',
      doc='pooled cross spectral densities `<conj(F) Y>`, channels x lines', stores=FRF),
    E('/sections/<test>/average/H1_synthesis', 'dataset', unit='(m/s^2)/N',
      quantity='accelerance H1 synthesised from the identified model ({label}), '
               'exponential window included, NaN outside band_hz',
      doc='the pooled H1 synthesised from the identified model, channels x lines like H1 '
          '(complex), NaN outside the identification band; written when the wide-band '
          'method identified the test (peak picking has no model, so no synthesis). The '
          "model is the pooled FRF's whole identification, "
          '`identification/diagram/modes`: its modes (`modal_pole_rad_s`, `residues`), '
          'its background poles (`background_pole_rad_s`, `background_residues`) and '
          'residual terms (`lower_residual + upper_residual s^2`), evaluated at `s = i w '
          "+ 1/tau` with the exponential window's `tau` "
          '(`/sections/<test>/identification@exp_window_tau_s`), so it is the windowed '
          'H1 the model predicts (`hammerlab.identification.synthesis`)',
      stores=FRF),
    E('/sections/<test>/average/H1_synthesis@synthesis_correlation', 'attribute', unit='1',
      quantity="per channel, Testlab's synthesis correlation over the band: `abs(sum(H1 "
               'conj(Hs)))^2 / (sum(abs(H1)^2) sum(abs(Hs)^2))`, 0..1',
      stores=FRF, required=True),
    E('/sections/<test>/average/H1_synthesis@synthesis_error_pct', 'attribute', unit='%',
      quantity='per channel, `100 sum(abs(H1 - Hs)^2) / sum(abs(H1)^2)` over the band: '
               'the share of the measured energy the synthesis does not explain',
      stores=FRF, required=True),
    E('/sections/<test>/average/H1_synthesis@band_hz', 'attribute', unit='Hz',
      quantity='the identification band, the lines both sums run over (`f1 <= f <= f2`, '
               '`f > 0`)',
      stores=FRF, required=True),
    E('/sections/<test>/average/H1_synthesis@n_modes', 'attribute', unit='1',
      quantity='modes in the model (the legend\'s "synthesis (N modes + residuals)")',
      stores=FRF, required=True),
    E('/sections/<test>/average/H1_synthesis@n_background_poles', 'attribute', unit='1',
      quantity='background poles in the model', stores=FRF, required=True),
    E('/sections/<test>/average/H1_synthesis@model', 'attribute',
      quantity='what the synthesis is made of, in words', stores=FRF, required=True),
    E('/sections/<test>/average/H1_synthesis@correlation_definition', 'attribute',
      quantity="the correlation's formula", stores=FRF, required=True),
    E('/sections/<test>/average/H1_synthesis@error_definition', 'attribute',
      quantity="the error's formula", stores=FRF, required=True),
    E('/sections/<test>/runs', 'group', quantity='the runs', required=True),
    E('/sections/<test>/runs/run_NN', 'group', quantity='one run of hits', required=True),
    E('/sections/<test>/runs/run_NN@run', 'attribute', unit='1', quantity='run number',
      required=True),
    E('/sections/<test>/runs/run_NN@n_hits', 'attribute', unit='1',
      quantity='hits made (accepted and rejected)'),
    E('/sections/<test>/runs/run_NN@n_accepted', 'attribute', unit='1',
      quantity='hits accepted into the average'),
    E('/sections/<test>/runs/run_NN/time', 'group', quantity='the records of every hit',
      stores=FRF, required=True),
    E('/sections/<test>/runs/run_NN/time@sample_rate_hz', 'attribute', unit='Hz',
      quantity='sampling frequency', stores=FRF),
    E('/sections/<test>/runs/run_NN/time@pretrigger_s', 'attribute', unit='s',
      quantity='trigger position in the record', stores=FRF),
    E('/sections/<test>/runs/run_NN/time@trigger_level_n', 'attribute', unit='N',
      quantity='force trigger level', stores=FRF),
    E('/sections/<test>/runs/run_NN/time/time_s', 'dataset', shape='samples', unit='s',
      quantity='time from the record start (trigger at pretrigger_s)', stores=FULL,
      required=True),
    E('/sections/<test>/runs/run_NN/time/force', 'dataset', shape='hits x samples', unit='N',
      quantity='hammer force, hits x samples (every hit)', stores=FULL, required=True),
    E('/sections/<test>/runs/run_NN/time/force@channel', 'attribute',
      quantity='force reference point id', stores=FULL),
    E('/sections/<test>/runs/run_NN/time/force@transducer', 'attribute',
      quantity='hammer model', stores=FULL),
    E('/sections/<test>/runs/run_NN/time/force@sensitivity_v_per_n', 'attribute', unit='V/N',
      quantity='force sensitivity', stores=FULL),
    E('/sections/<test>/runs/run_NN/time/response', 'dataset',
      shape='hits x channels x samples', unit='m/s^2',
      quantity='acceleration, hits x channels x samples (every hit)', stores=FULL,
      required=True),
    E('/sections/<test>/runs/run_NN/time/response@channels', 'attribute',
      quantity='response point ids, channel order', stores=FULL),
    E('/sections/<test>/runs/run_NN/time/response@transducer', 'attribute',
      quantity='accelerometer model', stores=FULL),
    E('/sections/<test>/runs/run_NN/time/response@sensitivity_v_per_ms2', 'attribute',
      unit='V/(m/s^2)', quantity='channel sensitivity', stores=FULL),
    E('/sections/<test>/runs/run_NN/time/accepted', 'dataset', shape='hits',
      quantity='hit accepted into the average', stores=FRF, required=True),
    E('/sections/<test>/runs/run_NN/time/reject_reason', 'dataset', shape='hits',
      quantity="why a hit was rejected ('' if accepted)", stores=FRF, required=True),
    E('/sections/<test>/runs/run_NN/frf', 'group',
      quantity="the run's averaged spectra and FRFs", stores=FRF, required=True),
    E('/sections/<test>/runs/run_NN/frf@estimator', 'attribute',
      quantity='`hammerlab.frf.estimators.h1_h2`', stores=FRF),
    E('/sections/<test>/runs/run_NN/frf@recipe', 'attribute',
      quantity='how to recompute H1 from `time/` (below)', stores=FRF),
    E('/sections/<test>/runs/run_NN/frf@n_averages', 'attribute', unit='1',
      quantity='hits averaged', stores=FRF, required=True),
    E('/sections/<test>/runs/run_NN/frf@bandwidth_hz', 'attribute', unit='Hz',
      quantity='lines kept up to this frequency', stores=FRF),
    E('/sections/<test>/runs/run_NN/frf@reference', 'attribute',
      quantity='force reference point id', stores=FRF),
    E('/sections/<test>/runs/run_NN/frf@channels', 'attribute',
      quantity='response point ids, row order', stores=FRF),
    E('/sections/<test>/runs/run_NN/frf/frequency_hz', 'dataset', shape='lines', unit='Hz',
      quantity='spectral lines 0..bandwidth', stores=FRF, required=True),
    E('/sections/<test>/runs/run_NN/frf/H1', 'dataset', shape='channels x lines',
      unit='(m/s^2)/N', quantity='accelerance H1 = Gfy/Gff, channels x lines', stores=FRF,
      required=True),
    E('/sections/<test>/runs/run_NN/frf/H2', 'dataset', shape='channels x lines',
      unit='(m/s^2)/N', quantity='accelerance H2 = Gyy/Gyf, channels x lines', stores=FRF,
      required=True, derived=DERIVED_H2_ATTR),
    E('/sections/<test>/runs/run_NN/frf@H2_derived', 'attribute', quantity=DERIVED_H2_TEXT,
      stores=('frf',)),
    E('/sections/<test>/runs/run_NN/frf/coherence', 'dataset', shape='channels x lines',
      unit='1', quantity='ordinary coherence, channels x lines', stores=FRF, required=True),
    E('/sections/<test>/runs/run_NN/frf/Gff', 'dataset', shape='lines', unit='N^2/Hz',
      quantity='force auto spectral density, one-sided', stores=FRF, required=True),
    E('/sections/<test>/runs/run_NN/frf/Gyy', 'dataset', shape='channels x lines',
      unit='(m/s^2)^2/Hz', quantity='response auto spectral densities, one-sided',
      stores=FRF, required=True),
    E('/sections/<test>/runs/run_NN/frf/Gfy', 'dataset', shape='channels x lines',
      unit='N (m/s^2)/Hz', quantity='cross spectral densities <conj(F) Y>, one-sided',
      stores=FRF, required=True),
    E('/sections/<test>/runs/run_NN/frf/window_force', 'dataset', shape='samples', unit='1',
      quantity='window applied to the force records', stores=FULL, required=True),
    E('/sections/<test>/runs/run_NN/frf/window_response', 'dataset', shape='samples',
      unit='1', quantity='window applied to the response records', stores=FULL,
      required=True),
    E('/sections/<test>/runs/run_NN/peaks', 'table',
      quantity='picked and refined peaks per channel',
      doc="the run's modes per channel: picked and refined peaks (`method: peaks`), or "
          'the wide-band modes on the channel where their shape is largest (`polymax`; '
          'no half-power damping or prominence: NaN)',
      required=True,
      columns='channel_index channel frequency_hz damping_ratio damping_ratio_half_power '
              'magnitude coherence line_index prominence_db',
      columns_note='(`hammerlab.identification.peaks.Peak`; frequency and damping from '
                   'the local modal fit, corrected for the exponential window)'),
    E('/sections/<test>/runs/run_NN/hits', 'table',
      quantity='every hit: acceptance and why (HitRow)', required=True,
      columns='run hit accepted reason peak_force_n pulse_duration_s injected_double '
              'injected_overload trigger_shift_samples position_offset_1_m '
              'position_offset_2_m',
      columns_note='(`HitRow.as_dict()`; the offsets are the aiming error along the two '
                   'surface axes)'),
    *identification('/sections/<test>/identification'),
)

#: the survey file, ``hammerlab-survey/1`` (its ``/model`` is the test file's)
SURVEY = (
    E('/', 'group', quantity="the file's root"),
    E('/@format', 'attribute', quantity='`hammerlab-survey/1`'),
    E('/@hammerlab_version', 'attribute', quantity='version of the writing code'),
    E('/@created_utc', 'attribute', quantity='ISO 8601 time of writing, UTC'),
    E('/@seed', 'attribute', unit='1', quantity="the survey's random seed"),
    E('/@survey', 'attribute', quantity="the survey's name (`survey`)"),
    E('/@method', 'attribute', quantity='`roving_hammer` or `roving_accelerometer`'),
    E('/@description', 'attribute', quantity="the survey's description"),
    E('/@config_yaml', 'attribute',
      quantity='the resolved survey configuration as YAML (its `survey` section included)'),
    E('/@config_file', 'attribute',
      quantity='where it was read from (a shipped config by name, else relative to this '
               'file)'),
    E('/@stage_yaml', 'attribute', quantity='the stage configuration as YAML'),
    E('/@stage_file', 'attribute', quantity='where the stage configuration was read from'),
    E('/@geometry_file', 'attribute', quantity='the measurement geometry file'),
    E('/@rerun', 'attribute', quantity='how to rerun the survey from the YAML attributes'),
    E('/@elapsed_s', 'attribute', unit='s',
      quantity='wall time of the survey (0 with `SOURCE_DATE_EPOCH` set)'),
    E('/@attributes_sha256', 'attribute',
      quantity='SHA-256 over every attribute of the file'),
    E('/geometry', 'group', quantity="the measurement geometry at the survey's pose"),
    E('/geometry@name', 'attribute', quantity="the geometry's name"),
    E('/geometry@frame', 'attribute', quantity="the rule of the points' local frames"),
    E('/geometry/points', 'table',
      quantity='measurement points; x/y/z: position at the pose, global',
      doc='the measurement points',
      columns='name body x_m y_m z_m normal local_x local_y local_z hits block_kg uff_node',
      columns_note='(x/y/z at the pose, global; the local axes as signed global axes; '
                   '`hits`: the hammer directions, space-separated; `uff_node` as in '
                   '`/model/points`)'),
    E('/geometry/trace_lines', 'table',
      quantity="wireframe: each line's pen path in order (node 0 lifts the pen)",
      doc="the wireframe's pen paths",
      columns='line label node point',
      columns_note="(one row per entry of a line's pen path, in order; node 0 and point "
                   '"" lift the pen)'),
    E('/geometry/observability', 'table',
      quantity="each body's rigid motions seen from the survey's measured DOFs (singular "
               'values of the measurement rows, rotations scaled by the radius of '
               'gyration; observed when >= 0.1)',
      doc="each body's rigid motions as the survey's measured DOFs see them",
      columns='body measured_dofs observed_motions smallest_singular_value '
              'radius_of_gyration_m unobserved',
      columns_note="(singular values of the body's measurement rows with rotations times "
                   'the radius of gyration; observed when >= 0.1; `unobserved`: the '
                   'coordinates of the unobserved directions)'),
    E('/survey', 'group', quantity='the survey'),
    E('/survey@method', 'attribute', quantity='as `/@method`'),
    E('/survey@description', 'attribute', quantity='as `/@description`'),
    E('/survey@outputs', 'attribute',
      quantity='what the outputs (rows of the FRF matrix) are'),
    E('/survey@references', 'attribute',
      quantity='reference DOF ids, the columns of the FRF matrix'),
    E('/survey@runs', 'attribute', unit='1', quantity='runs per measurement'),
    E('/survey@hits_per_point', 'attribute', unit='1',
      quantity='accepted hits averaged per measurement and run'),
    E('/survey@n_averages', 'attribute', unit='1',
      quantity='hits averaged in each pooled FRF'),
    E('/survey@hammer_model', 'attribute', quantity='impact hammer'),
    E('/survey@hammer_tip', 'attribute', quantity='hammer tip'),
    E('/survey@nominal_force_n', 'attribute', unit='N', quantity='nominal hit force'),
    E('/survey@sensor_model', 'attribute',
      quantity='accelerometer (fixed references, or the roving triaxial)'),
    E('/survey@sensor_mass_kg', 'attribute', unit='kg',
      quantity="its mass (a triaxial's counted once per point)"),
    E('/survey@sensors_per_set', 'attribute', unit='1',
      quantity='roving accelerometer: triaxials moved together (1 for a roving hammer)'),
    E('/survey@sample_rate_hz', 'attribute', unit='Hz', quantity='DAQ sample rate'),
    E('/survey@n_samples', 'attribute', unit='1', quantity='samples per record'),
    E('/survey@bandwidth_hz', 'attribute', unit='Hz', quantity='analysis bandwidth'),
    E('/survey@resolution_hz', 'attribute', unit='Hz', quantity='line spacing'),
    E('/survey@min_frequency_hz', 'attribute', unit='Hz',
      quantity='identification band, low end'),
    E('/survey@max_frequency_hz', 'attribute', unit='Hz',
      quantity='identification band, high end'),
    E('/survey@exponential_tau_s', 'attribute', unit='s',
      quantity='exponential window (NaN: none)'),
    E('/survey@noise_force_n', 'attribute', unit='N',
      quantity='rms noise floor of the force channel'),
    E('/survey@noise_response_ms2', 'attribute', unit='m/s^2',
      quantity='rms noise floor of the response channels'),
    E('/survey/dofs', 'table',
      quantity="the measured DOFs, the identification's outputs (direction: unit vector "
               "dx, dy, dz, global; uff_dir: in the point's local frame)",
      doc="the measured DOFs, the FRF matrix's rows",
      columns='index dof_id point body direction dx dy dz uff_node uff_dir',
      columns_note="(the unit direction in global axes; `uff_dir` in the point's local "
                   'frame, as the UFF export writes it)'),
    E('/survey/references', 'table',
      quantity='the fixed references (accelerometers for a roving hammer, hammer DOFs '
               "for a roving accelerometer), the FRF matrix's columns",
      doc="the fixed references, the FRF matrix's columns",
      columns='index dof_id point direction transducer unit uff_node uff_dir',
      columns_note='(`unit`: `m/s^2` for an accelerometer, `N` for a hammer)'),
    E('/survey/measurements', 'table',
      quantity='every measurement: excitation, responses, ADC ranges, hits',
      columns='index set_index excitation responses force_range_v response_range_v hits '
              'accepted rejected_because',
      columns_note='(`MeasurementRow`)'),
    E('/survey/frf', 'group', quantity="the FRF matrix, each measurement's runs pooled"),
    E('/survey/frf@n_averages', 'attribute', unit='1', quantity='hits averaged per FRF'),
    E('/survey/frf@rows', 'attribute', quantity='the rows: `survey/dofs`'),
    E('/survey/frf@columns', 'attribute', quantity='the columns: `survey/references`'),
    E('/survey/frf@pooled', 'attribute', quantity='how the runs were pooled'),
    E('/survey/frf/frequency_hz', 'dataset', shape='lines', unit='Hz',
      quantity='spectral lines 0..bandwidth', doc='0 .. bandwidth'),
    E('/survey/frf/H1', 'dataset', shape='outputs x references x lines', unit='(m/s^2)/N',
      quantity='accelerance H1, outputs x references x lines, all runs pooled',
      doc="accelerance H1 (complex); a roving hammer's by reciprocity (the hammer DOF's "
          "row, the accelerometer's column)"),
    E('/survey/frf/coherence', 'dataset', shape='outputs x references x lines', unit='1',
      quantity='ordinary coherence, outputs x references x lines', doc='ordinary coherence'),
    E('/survey/frf/H2', 'dataset', shape='outputs x references x lines', unit='(m/s^2)/N',
      quantity='accelerance H2 = Gyy/Gyf, outputs x references x lines, all runs pooled',
      doc='accelerance H2 (complex), as H1'),
    E('/survey/frf/Gff', 'dataset', shape='outputs x references x lines', unit='N^2/Hz',
      quantity="one-sided force auto spectral density of each FRF's measurement, pooled",
      doc="the force's Gff of the measurement each FRF comes from (a roving hammer's row "
          "repeats it over the references)"),
    E('/survey/frf/Gyy', 'dataset', shape='outputs x references x lines',
      unit='(m/s^2)^2/Hz',
      quantity="one-sided response auto spectral density of each FRF, pooled",
      doc="the accelerometer's Gyy of each FRF's measurement"),
    E('/survey/frf/Gfy', 'dataset', shape='outputs x references x lines',
      unit='N (m/s^2)/Hz', quantity="one-sided cross spectral density <conj(F) Y>, pooled",
      doc='the cross spectrum <conj(F) Y> (complex) of each FRF'),
    E('/survey/runs', 'group', quantity='the FRF matrix of each run'),
    E('/survey/runs/run_NN', 'group', quantity="one run (every measurement's run NN)"),
    E('/survey/runs/run_NN/H1', 'dataset', shape='outputs x references x lines',
      unit='(m/s^2)/N', quantity="the run's H1, outputs x references x lines",
      doc="the run's H1"),
    E('/survey/runs/run_NN/coherence', 'dataset', shape='outputs x references x lines',
      unit='1', quantity="the run's coherence, outputs x references x lines",
      doc="the run's coherence"),
    *identification('/survey/identification', 'outputs', test=False,
                    stores=STORE_MODES),
    E('/survey/identification@outputs', 'attribute', quantity='where the outputs are listed'),
    E('/survey/identification@references', 'attribute', quantity='reference DOF ids'),
    E('/survey/modes', 'table', quantity='the identified modes (modes.csv)',
      doc='the identified modes: `modes.csv` (`SurveyModeRow`)',
      columns='mode frequency_hz frequency_hz_std damping_ratio damping_ratio_std n_runs '
              'mpc mpd_deg complexity body motion share label fit_residual '
              'fit_residual_max model_mode '
              'model_mode_hz model_damping_ratio model_label mac model_error_hz '
              'damping_error_pct label_agrees table_row table_experiment_hz error_pct '
              'shape_agrees doubtful doubt',
      columns_note='(`SurveyModeRow`; `mpc` the mean over the runs, `mpd_deg` '
                   '(deg) and `complexity` (0 real to 0.5) of the measured shape '
                   '(`survey/shapes/measured`); body, motion, share and label from the '
                   'measured shape; `doubtful` and `doubt`: a mode doubtful as one mode and why, '
                   'docs/doubt.md)'),
    E('/survey/shapes', 'group', quantity='the measured shapes and their rigid fits'),
    E('/survey/shapes/measured', 'dataset', shape='outputs x modes', unit='1',
      quantity='identified mode shapes at the measured DOFs, outputs x modes, largest 1 '
               '(complex)',
      doc='identified shapes at the measured DOFs (the modes over the runs), largest '
          'component 1 (complex)'),
    E('/survey/shapes/rigid_motion', 'dataset', shape='dof x modes', unit='m | rad',
      quantity="each body's fitted rigid motion per unit of the real shape, dof x modes "
               '(/model/dof_labels order)',
      doc="each body's fitted rigid motion (its reference point, `/model/dof_labels` "
          'order) per unit of the real shape'),
    E('/survey/shapes/fit_residual', 'dataset', shape='bodies x modes', unit='1',
      quantity='|psi - A q| / |psi| per body and mode (NaN: no redundant DOF), bodies x '
               'modes',
      doc='`abs(psi - A q) / abs(psi)` per body (NaN: no redundant DOF)'),
    E('/survey/shapes/observed_motions', 'dataset', shape='bodies', unit='1',
      quantity='rigid motions observed per body',
      doc='rigid motions of each body the fit observes (of 6)'),
    E('/survey/shapes/model', 'dataset', shape='outputs x model modes',
      unit='mass-normalised',
      quantity="the model's band modes at the measured DOFs, outputs x model modes",
      doc="the model's band modes at the measured DOFs (the MAC's columns)"),
    E('/survey/correlation', 'group', quantity='correlation with the model'),
    E('/survey/correlation/model_modes', 'dataset', shape='model modes', unit='1',
      quantity='model mode numbers (1-based) of the MAC columns',
      doc="model mode numbers (1-based) of the MAC's columns: elastic modes in the band"),
    E('/survey/correlation/mac', 'dataset', shape='modes x model modes', unit='1',
      quantity='MAC test x model modes at the measured DOFs',
      doc="MAC of the measured shapes against the model's"),
    E('/survey/correlation/automac', 'dataset', shape='modes x modes', unit='1',
      quantity='AutoMAC of the test modes', doc='AutoMAC of the measured shapes'),
    E('/survey/correlation/model_automac', 'dataset', shape='model modes x model modes',
      unit='1',
      quantity="AutoMAC of the model's band modes at the same DOFs (the geometry's floor)",
      doc="AutoMAC of the model's modes at the same DOFs (what the geometry can tell apart)"),
    E('/survey/correlation/pairs', 'table',
      quantity='test modes paired with model modes by MAC and frequency',
      doc='test modes paired with model modes', columns='test_mode model_mode mac'),
    E('/survey/visibility', 'table',
      quantity="the model's band modes: visible in the survey's noise-free FRFs (a 3 dB "
               'peak within 2 %), and the test mode paired with each',
      doc="the model's band modes: visible in the survey, and their test partner",
      columns='model_mode frequency_hz damping_ratio label visible prominence_db test_mode',
      columns_note='(visible: a 3 dB peak within 2 % of the mode in a noise-free FRF of '
                   "the survey that the mode's own term lifts by 3 dB)"),
    E('/survey/checks', 'group',
      quantity='reciprocity and driving-point checks of the pooled FRF matrix '
               '(frf.checks.survey_checks), over the analysis band at the identified modes'),
    E('/survey/checks@band_hz', 'attribute', shape='2', unit='Hz',
      quantity='the band the checks judge'),
    E('/survey/checks@tolerance_db', 'attribute', unit='dB',
      quantity='a reciprocal pair agrees within this level difference'),
    E('/survey/checks@min_coherence', 'attribute', unit='1',
      quantity='below this coherence (either FRF) a line is not judged'),
    E('/survey/checks/reciprocity', 'table',
      quantity='each reciprocal pair H_ij / H_ji over the band: the largest judged '
               '|20 log10(|H_ij| / |H_ji|)| (dB), the share of judged lines within the '
               'tolerance, the judged, all and differing lines',
      doc='each reciprocal pair over the band',
      columns='pair dof_i dof_j max_abs_judged_db fraction_within judged_lines lines '
              'differing_lines'),
    E('/survey/checks/reciprocity_at_modes', 'table',
      quantity='each reciprocal pair at the line of each identified mode: level '
               'difference (dB), both coherences, verdict (ok, differs, low coherence)',
      doc='each reciprocal pair at each identified mode',
      columns='pair mode frequency_hz difference_db coherence_ij coherence_ji verdict'),
    *_driving_point_tables('/survey/checks'),
    E('/survey/paper_table', 'table',
      quantity="the paper's Table 2 measured by the survey alone: every model mode "
               'competes for the rows, a survey mode through its model partner with its '
               'measured frequency and shape (comparison.matching.assign_rows); a row '
               'without an agreeing mode stays empty',
      doc="the paper's Table 2 by the survey alone (frequency and measured shape)",
      columns='row experiment_hz simulation_hz shape shape_text test_mode frequency_hz '
              'error_pct shape_agrees'),
    E('/survey/paper_table@matched', 'attribute', unit='1', quantity='rows matched'),
    E('/survey/paper_table@shapes_agree', 'attribute', unit='1',
      quantity='matched rows whose measured shape agrees'),
    E('/survey/paper_table@max_abs_error_pct', 'attribute', unit='%',
      quantity='largest abs(error) of the matched rows against the experiment column'),
    E('/survey/paper_table@mean_abs_error_pct', 'attribute', unit='%',
      quantity='mean abs(error)'),
    E('/survey/consistency', 'table',
      quantity="each model mode as each sensor set's structure has it (the roving "
               "sensors' mass loading)",
      doc="roving accelerometer only: each model mode in each sensor set's structure",
      columns='model_mode model_mode_hz label set_min_hz set_max_hz spread_hz '
              'half_power_bandwidth_hz spread_per_bandwidth identified_hz '
              'identified_std_hz',
      columns_note='(`ConsistencyRow`)'),
    E('/survey/set_frequency_hz', 'dataset', shape='sets x model modes', unit='Hz',
      quantity="each band model mode's frequency in each sensor set's structure, sets x "
               'modes',
      doc="roving accelerometer only: each band mode's frequency with each set's sensors"),
)

#: the file of ``hammerlab identify``, ``hammerlab-identification/1``: its
#: ``/identification`` is a test's (listed there), with the user's pick
IDENTIFICATION_FILE = (
    E('/', 'group', quantity="the file's root"),
    E('/@format', 'attribute', quantity='`hammerlab-identification/1`'),
    E('/@hammerlab_version', 'attribute', quantity='version of the writing code'),
    E('/@created_utc', 'attribute', quantity='ISO 8601 time of writing, UTC'),
    E('/@test', 'attribute', quantity="the test identified (the input's section)"),
    E('/@source_file', 'attribute',
      quantity="the test file identified, relative to this file's folder"),
    *identification('/identification', stores=STORE_MODES, listed=False),
    E('/identification', 'group',
      quantity='the identification, as `/sections/<test>/identification`'),
    E('/identification@selection', 'attribute',
      quantity='`auto` (automatic selection) or `manual` (`--select` or `--poles`)'),
    E('/identification@poles_file', 'attribute',
      quantity="the `--poles` file, relative to this file's folder (empty without)"),
    E('/identification@pick_hz', 'attribute', shape='picks', unit='Hz',
      quantity='(manual) the frequencies picked with `--select`, or the natural '
               "frequencies of the `--poles` file's poles, in the modes' order"),
    E('/identification/picks', 'group',
      quantity="(manual) the user's pick: pick r is mode r of `diagram/modes`"),
    E('/identification/picks@rule', 'attribute',
      quantity='how a pick took its pole (`identification.manual`)'),
    E('/identification/picks/frequency_hz', 'dataset', shape='picks', unit='Hz',
      quantity="the frequency picked (or the given pole's natural frequency)",
      doc="the frequency picked (or the given pole's)"),
    E('/identification/picks/pole_index', 'dataset', shape='picks', unit='1',
      quantity='the diagram pole picked (index into diagram/pole_*), -1 a given pole',
      doc='the diagram pole the pick took (index into `diagram/pole_*`), -1 a pole of the '
          '`--poles` file'),
    E('/identification/picks/pole_frequency_hz', 'dataset', shape='picks', unit='Hz',
      quantity='natural frequency of the starting pole'),
    E('/identification/picks/pole_damping_ratio', 'dataset', shape='picks', unit='1',
      quantity='damping ratio of the starting pole'),
    E('/identification/picks/refined', 'dataset', shape='picks',
      quantity='refined by maximum likelihood (false: held at its starting pole)',
      doc='refined by maximum likelihood (false: held at its starting pole, which the '
          'refinement would have lost)'),
    E('/identification/table', 'table', shape='modes',
      quantity='the identified modes, the rows of modes.csv', doc='the rows of modes.csv',
      columns='frequency_hz frequency_hz_std damping_ratio damping_ratio_std mpc n_runs '
              'channel model_mode model_mode_hz model_error_hz model_mode_label doubtful '
              'doubt method selection',
      columns_note='(the modes paired over the runs, each with its model partner as '
                   '`hammerlab run` names it, and its doubt, docs/doubt.md)'),
)

#: the layouts by format name
LAYOUTS = {"hammerlab-impact": IMPACT, "hammerlab-survey": SURVEY,
           "hammerlab-identification": IDENTIFICATION_FILE}

#: what only a full file holds in each run group: the time records and the windows
TIME_RECORDS = tuple(e.path.split("/run_NN/", 1)[1] for e in IMPACT
                     if "/run_NN/" in e.path and e.kind == "dataset" and e.stores == FULL)

_RUN = re.compile(r"/run_\d+(?=/|@|$)")


def normalise(path: str) -> str:
    """A concrete path as its pattern: ``/sections/test3/runs/run_02/frf/H1`` ->
    ``/sections/<test>/runs/run_NN/frf/H1``."""
    path = re.sub(r"^/sections/[^/@]+", "/sections/<test>", path)
    return _RUN.sub("/run_NN", path)


_INDEX: dict = {}


def entry_for(path: str) -> Entry:
    """The entry of a concrete or pattern path of any layout (KeyError: not declared)."""
    if not _INDEX:
        for entries in LAYOUTS.values():
            for e in entries:
                _INDEX.setdefault(e.path, e)
    return _INDEX[normalise(path)]


def concrete(pattern: str, test: str, run: str = "run_01") -> str:
    """The path of ``pattern`` in the file of section ``test`` and run ``run``."""
    return pattern.replace("<test>", test).replace("run_NN", run)
