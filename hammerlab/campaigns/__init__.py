"""Batch experiment campaigns: sweeps and repeats of virtual tests, run in parallel,
resumable, locally or on a Dask cluster (docs/campaigns.md).

`load_campaign` expands a campaign file into validated `Case`s; `run_campaign` runs them
and keeps the index (`DIR/index.jsonl`, `DIR/index.csv`); `report` summarises a folder.
"""

from .spec import Campaign, Case, case_id, load_campaign, overrides_for
from .runner import Outcome, run_campaign

__all__ = ["Campaign", "Case", "case_id", "load_campaign", "overrides_for", "Outcome",
           "run_campaign"]
