"""The modal survey: a measurement geometry on every body, a roving hammer or
roving accelerometer over it, one poly-reference identification of the whole survey,
measured shapes with their rigid fits and labels, MAC against the model.

`load_survey` reads ``configs/tests/survey*.yaml``; `run_survey` returns a `SurveyResult`
(docs/survey.md). Writers live in `hammerlab.export` (``survey_*`` modules).
"""

import importlib

# the names below load their module on first use (PEP 562): `hammerlab run test3` asks
# `config.is_survey_config` and needs none of the survey's other modules
_WHERE = {"METHODS": "config", "SurveySpec": "config", "is_survey_config": "config",
          "load_survey": "config", "Geometry": "geometry", "GeometryPoint": "geometry",
          "load_geometry": "geometry", "observability": "geometry",
          "SurveyModeRow": "result", "SurveyResult": "result", "run_survey": "runner"}

__all__ = list(_WHERE)


def __getattr__(name):
    if name in _WHERE:
        return getattr(importlib.import_module(f".{_WHERE[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
