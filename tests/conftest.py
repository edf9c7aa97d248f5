"""The test session runs BLAS on one thread, in this process and in every process it
starts, as the console script does (`hammerlab.entry.single_thread_env`, before numpy
loads): results compared bit for bit between a run in this process and one in a worker
process (campaigns: serial, local pool, Dask) then come from the same arithmetic."""

from hammerlab.entry import single_thread_env

single_thread_env()


import pytest  # noqa: E402


@pytest.fixture(scope="session")
def small_survey(tmp_path_factory):
    """The shipped survey, 1 run of 3 hits per measurement, its file and its report page,
    made once per session for the tests that only read them: (SurveyResult, survey.h5,
    report/index.html)."""
    from hammerlab.export.hdf5.survey import write_survey
    from hammerlab.export.survey_report import write_survey_report
    from hammerlab.survey import load_survey, run_survey
    tmp = tmp_path_factory.mktemp("small_survey")
    result = run_survey(load_survey("survey", {"acquisition": {"runs": 1, "hits_per_run": 3,
                                                               "max_hits_per_run": 13}}))
    h5 = write_survey(result, tmp / "survey.h5")
    write_survey_report(h5, tmp / "report")
    return result, h5, tmp / "report" / "index.html"
