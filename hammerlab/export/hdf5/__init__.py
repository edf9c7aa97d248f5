"""A virtual test as one self-describing HDF5 file, laid out like a Testlab project
(format ``hammerlab-impact/1``, documented path by path in ``docs/hdf5-layout.md``).

One module a job: `layout` (the layout table: every path with its unit, quantity and
store modes; the format name and the H1 recipe), `layout_doc` (docs/hdf5-layout.md from
the table), `codec` (datasets with units, attributes and tables, both ways), `writer`
(`write_result`), `checker` (`check_file`), `reader` (`read_result`) and `inspect`
(`describe`, the text of ``hammerlab inspect``).
"""

from __future__ import annotations

from .checker import check_file
from .inspect import describe
from .layout import FORMAT, FORMAT_NAME, FORMAT_VERSION, H1_RECIPE
from .reader import StoredResult, StoredRun, read_result
from .writer import write_result

__all__ = ["FORMAT", "FORMAT_NAME", "FORMAT_VERSION", "H1_RECIPE", "StoredRun",
           "StoredResult", "write_result", "read_result", "check_file", "describe"]
