"""Model updating of the stage against a measured modal table (configs/modal_table.yaml).

The journey: a parameter file names free physical parameters by key path into the stage
YAML (`parameters`); each trial value is written into a deep copy of the mapping and the
stage is rebuilt with `load_stage(path, data=...)`, so every validation still applies
(`objective`); model modes are paired one-to-one with table rows by frequency *and* shape
with the documented labelling rule (`comparison.table.match`); seeded multi-start bounded
least squares finds the optimum, and the normalised sensitivity matrix d ln f / d ln p
gives the conditioning, the unidentifiable combinations and a linearised uncertainty
(`fit`). `visibility` says which model modes the table does not list and whether the
paper's hammer tests would have shown them; `report` writes tables, plots and the
calibrated stage file.
"""
