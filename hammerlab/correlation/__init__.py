"""Correlation of two modal data sets: a measured file, a virtual test, a survey, an
identification, the stage model or a campaign, each read as one `source.ModalSource`.

* `source`: the `ModalSource` (modes with their std, shapes at DOFs with positions and
  directions, FRFs where the source has them) and the stage model's shapes at another
  source's DOFs;
* `pairing`: the DOFs two sources share, the MAC matrix over them, the modes paired
  one-to-one by the house rule (by MAC over 3 or more shared DOFs, by frequency
  otherwise, inside `comparison.matching`'s partner gate), the differences and their
  combined std;
* `load` (reads files: the output layer's readers) `load_source`;
* `files`: correlation.csv, mac.csv, mac.png; compare.csv and compare.html.

`hammerlab correlate` and `hammerlab compare` (`cli.correlate`) are its commands;
docs/measured.md says what they write.
"""
