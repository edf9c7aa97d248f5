"""hammerlab: a virtual modal impact-test lab.

The package is laid out along the data's journey through an impact test, each stage
importing only the ones before it:

structure (model, modes, analytic FRF) -> excitation (hammer) -> sensors (accelerometer,
DAQ) -> frf (windows, H1/H2) -> identification (peaks, damping) -> comparison (modal
table) -> virtual_test (the records of every hit, trigger, hit quality, and the whole
chain) -> export (CSV, HDF5, UFF, plots) -> campaigns (batches) -> cli.

`poleres` (the exact linear-system engine) serves structure, sensors and the records.

`bearing` (gas-film solver) feeds stiffness into `structure`; `calibration` wraps
`structure` and `comparison`.
"""

__version__ = "0.1.0"
