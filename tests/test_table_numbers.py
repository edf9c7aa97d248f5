"""Table numbers line up: one number of decimals per column, counts in words with their
plural."""

from __future__ import annotations

from hammerlab.export.formatting import column_decimals, decimals_for, display_rows, plural


def test_a_column_takes_the_most_decimals_any_of_its_rows_supports():
    assert column_decimals([0.0011, 0.05]) == max(decimals_for(0.0011), decimals_for(0.05)) == 4
    assert column_decimals([None, 0.4], default=1) == 1
    assert column_decimals([], default=3) == 3


def test_display_rows_print_a_column_to_one_number_of_decimals():
    rows = [{"frequency_hz": 639.8884321, "frequency_hz_std": 0.0011,
             "damping_ratio": 0.011718, "damping_ratio_std": 0.00021},
            {"frequency_hz": 416.6712, "frequency_hz_std": 0.05,
             "damping_ratio": 0.02, "damping_ratio_std": 0.004}]
    cols = list(rows[0])
    a, b = display_rows(rows, cols)
    assert a[0] == "639.8884" and b[0] == "416.6712"
    assert a[1] == "0.0011" and b[1] == "0.0500"
    # damping in %: std 0.021 % gives 2 decimals, 0.4 % one; the column takes 2
    assert a[2] == "1.17" and b[2] == "2.00"
    assert len({len(x.split(".")[1]) for x in (a[0], b[0], a[1], b[1])}) == 1


def test_counts_take_their_plural():
    assert plural(1, "test") == "1 test" and plural(2, "test") == "2 tests"
    assert plural(1, "modal survey") == "1 modal survey"
    assert plural(0, "analysis", "analyses") == "0 analyses"


def test_the_index_names_a_survey_once():
    from hammerlab.export.index_page import _contents, survey_label
    assert survey_label("survey") == "survey"
    assert survey_label("pair") == "survey pair"
    assert _contents([object()] * 2, [object()]) == "2 tests and 1 modal survey"
    assert _contents([], [object()] * 3) == "3 modal surveys"
