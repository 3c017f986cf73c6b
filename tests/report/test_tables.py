"""Tables 1-2 and the sweep table (biaxial.report.tables, biaxial tables)."""

import copy
import math

import pytest

from biaxial.files import csv_text
from biaxial.fit.record import write_fit
from biaxial.report.tables import (
    PAPER_FIT,
    TABLE2_COLUMNS,
    format_value,
    markdown,
    relative_difference,
    sweep_markdown,
    sweep_table,
    table1,
    table2,
    unit_of,
    window_table,
    write_csv,
    write_table,
)
from cli_runner import run_cli
from synthetic_ensembles import fit_record, unidentify


@pytest.mark.parametrize(("key", "unit"), [
    ("k", "N/m"), ("gamma_p", "N s/m"), ("density", "kg/m^2"), ("r_max", "m"),
    ("isotropic.duration", "s"), ("wall_mass", "kg"), ("n_samples", ""), ("dt_fraction", ""),
    ("shear.strain", ""),
])
def test_unit_of_reads_the_schema_description(key, unit):
    assert unit_of(key) == unit


def test_format_value():
    assert format_value(5210.0) == "5210"
    assert format_value(0.0260083) == "0.026008"
    assert format_value(math.nan) == "—"
    assert format_value(None) == "—"
    assert format_value("N/m") == "N/m"


def test_markdown_and_csv_render_rows():
    rows = [{"a": 1.5, "b": "x|y"}, {"a": math.nan, "b": "z"}]
    text = markdown(["a", "b"], rows).splitlines()
    assert text == ["| a | b |", "|---|---|", "| 1.5 | x\\|y |", "| — | z |"]
    assert csv_text(["a", "b"], rows).splitlines() == ["a,b", "1.5,x|y", ",z"]


def test_write_table_writes_markdown_and_csv(tmp_path):
    md, csv = write_table(["a"], [{"a": 2}], tmp_path / "t.md", title="Title", appendix="More")
    assert md.read_text() == "Title\n\n| a |\n|---|\n| 2 |\n\nMore"
    assert csv.read_text() == "a\n2\n"


def test_write_csv_takes_the_columns_of_the_first_row(tmp_path):
    path = write_csv(None, [{"a": 1, "b": math.nan}, {"a": 2.5, "b": "x", "c": 3}], tmp_path / "t.csv")
    assert path.read_text() == "a,b\n1,\n2.5,x\n"
    md, csv = write_table(None, [{"a": 1}], tmp_path / "u.md", body="custom\n")
    assert md.read_text() == "custom\n" and csv.read_text() == "a\n1\n"


def test_window_table_lists_each_window():
    record = fit_record()
    record["window_dependence"] = [
        {"parameter": "G", "method": "line", "window": [0.0, 0.001], "n_points": 9,
         "value": 580.0},
        {"parameter": "G", "method": "line", "window": [0.0, 0.0001], "n_points": 2,
         "value": math.nan, "note": "G: only 2 samples"},
    ]
    lines = window_table(record).splitlines()
    assert lines[-2] == "| G | line | [0, 0.001] | 9 | 580 |  |"
    assert lines[-1] == "| G | line | [0, 0.0001] | 2 | — | G: only 2 samples |"


def test_table1_lists_parameters_with_units_and_paper_values():
    rows = {row["parameter"]: row for row in table1({"k": 5000.0, "shear.strain": 0.2})}
    assert rows["k"]["unit"] == "N/m" and rows["k"]["paper"] == 10000.0
    assert rows["shear.strain"]["paper"] is None
    assert "stiffness" in rows["k"]["description"]


def test_relative_difference_is_by_magnitude():
    assert relative_difference(-2.0, 1.0) == pytest.approx(1.0)
    assert math.isnan(relative_difference(1.0, 0.0))


def test_table2_compares_with_the_paper():
    record = fit_record()
    record["parameters"]["B"]["value"] = 2.0 * PAPER_FIT["B"]
    rows = {row["parameter"]: row for row in table2(record)}
    assert rows["B"]["relative_difference"] == pytest.approx(1.0)
    assert math.isnan(rows["A0"]["relative_difference"])
    assert rows["s_max"]["paper"] == 0.08


def test_table2_shows_an_unidentified_parameter_with_its_reason(tmp_path):
    record = unidentify(fit_record(), "s_max")
    rows = {row["parameter"]: row for row in table2(record)}
    assert rows["s_max"]["reason"] == "s_max: no plateau of tau/sigma_v"
    assert rows["B"]["reason"] == ""
    md, csv = write_table(TABLE2_COLUMNS, table2(record), tmp_path / "table2.md")
    line = next(x for x in md.read_text().splitlines() if x.startswith("| s_max |"))
    assert line.startswith("| s_max | — | — | — | — | 1 | 0.08 | — |")
    assert line.endswith("| s_max: no plateau of tau/sigma_v |")
    row = next(x for x in csv.read_text().splitlines() if x.startswith("s_max,"))
    assert row.startswith("s_max,,,,,1,0.08,,") and row.endswith(",s_max: no plateau of tau/sigma_v")


def sweep_points():
    points = []
    for k, two_b in ((20000.0, 20000.0), (5000.0, 5000.0), (10000.0, 10000.0)):
        record = copy.deepcopy(fit_record())
        record["settings"]["run_parameters"]["k"] = k
        record["parameters"]["B"]["value"] = two_b / 2.0
        points.append((f"k{int(k)}", record))
    return points


def test_sweep_table_lists_the_varied_parameters_sorted():
    columns, rows = sweep_table(sweep_points())
    assert columns[:3] == ["point", "k", "n_realizations"]
    assert "p0" not in columns and "B_ci_low" in columns
    assert [row["k"] for row in rows] == [5000.0, 10000.0, 20000.0]
    assert [row["B"] for row in rows] == [2500.0, 5000.0, 10000.0]
    text = sweep_markdown(columns, rows)
    assert "| k5000 | 5000 | 8 | 2500 [" in text
    assert "B_ci_low" not in text


def test_sweep_table_shows_an_unidentified_value_and_its_reason():
    points = sweep_points()
    unidentify(points[0][1], "s_max")  # k20000
    columns, rows = sweep_table(points)
    assert "s_max_reason" in columns
    by_point = {row["point"]: row for row in rows}
    assert by_point["k20000"]["s_max_reason"] == "s_max: no plateau of tau/sigma_v"
    assert by_point["k5000"]["s_max_reason"] == ""
    lines = sweep_markdown(columns, rows).splitlines()
    header = lines[0].split(" | ")
    row = next(line for line in lines if line.startswith("| k20000 |")).split(" | ")
    assert row[header.index("s_max")] == "—"
    assert "s_max_reason" not in lines[0]
    assert lines[-1] == "- k20000: s_max unidentified: no plateau of tau/sigma_v"


def test_tables_command_writes_the_sweep(tmp_path, capsys, monkeypatch):
    paths = []
    for label, record in sweep_points():
        path = tmp_path / label / "fit.json"
        write_fit(record, path)
        paths.append(str(path))
    out = tmp_path / "sweep.md"
    assert run_cli(monkeypatch, ["tables", "--fits", *paths, "--out", str(out)]) == 0
    assert "varied: k" in capsys.readouterr().out
    assert out.read_text().count("\n| k") == 3
    assert out.with_suffix(".csv").read_text().startswith("point,k,n_realizations,B,")


def with_linear_response(record, B=4700.0):
    """``record`` (changed in place) with a linear-response block whose B is ``B``."""
    entry = {"ci_low": B - 10.0, "ci_high": B + 10.0, "spread": 50.0, "unit": "N/m",
             "method": "linear_response", "reason": None}
    record["linear_response"] = {"parameters": {
        "B": {**entry, "value": B}, "G": {**entry, "value": 650.0},
        "A0": {**entry, "value": 3.0}, "A0_over_2B": {**entry, "value": 3e-4, "unit": "1"}}}
    return record


def test_table2_adds_the_linear_response_rows_beside_the_papers_values(tmp_path):
    record = with_linear_response(fit_record(), B=2.0 * PAPER_FIT["B"])
    rows = table2(record)
    assert [row["parameter"] for row in rows[-4:]] == [
        "B_linear_response", "G_linear_response", "A0_linear_response", "A0_over_2B_linear_response"]
    named = {row["parameter"]: row for row in rows}
    assert named["B_linear_response"]["relative_difference"] == pytest.approx(1.0)
    assert named["G_linear_response"]["paper"] == PAPER_FIT["G"]
    assert named["A0_over_2B_linear_response"]["paper"] == 0.0
    assert "linear response" in named["B_linear_response"]["description"]
    assert named["B"]["value"] == fit_record()["parameters"]["B"]["value"]  # the fit's own B
    assert [row["parameter"] for row in table2(fit_record())] == list(fit_record()["parameters"])
    columns, sweep = sweep_table([("a", record), ("b", fit_record())])
    assert "B_linear_response" in columns and "B_linear_response_ci_low" in columns
    assert [row["B_linear_response"] for row in sweep] == [2.0 * PAPER_FIT["B"], None]
