"""A study's index.md and sweep table (biaxial.report.studies), from fit records on disk."""

import json

import yaml

from biaxial import params
from biaxial.fit.estimators import PARAMETERS
from biaxial.params import points
from biaxial.report import studies as studyindex


def fit_record(value, n_realizations=3, unidentified=()):
    record = {"n_realizations": n_realizations, "S0": 1.0, "window_dependence": [],
              "settings": {"run_parameters": {}}, "parameters": {}}
    for name in PARAMETERS:
        entry = {"value": value, "ci_low": value - 1.0, "ci_high": value + 1.0, "spread": 0.5,
                 "unit": "N/m" if name in ("B", "G", "A0", "A_max") else "1", "method": "test",
                 "reason": None}
        if name in unidentified:
            entry.update(value=None, ci_low=None, ci_high=None, spread=None,
                         reason=f"{name}: the ramp ends before saturation")
        record["parameters"][name] = entry
    return record


def study(tmp_path, records):
    base = {"n_particles": 100}
    sweep = {"k": [5000.0, 10000.0]}
    found, members = points.expand_studies(base, {"s": sweep})
    names = points.study_point_names(base, sweep, found, members["s"])
    entries = [{"name": names[pid], "point": pid, "seed_set": "seeds-1-3",
                "parameters": found[pid]} for pid in members["s"]]
    fits = []
    for entry, record in zip(entries, records, strict=True):
        record["settings"]["run_parameters"] = entry["parameters"]
        path = tmp_path / entry["point"] / "fit.json"
        path.parent.mkdir()
        path.write_text(json.dumps(record))
        fits.append(path)
    return entries, fits


def test_index_lists_points_parameters_and_table2_with_unidentified_reasons(tmp_path):
    failed = fit_record(100.0)
    failed["missing_seeds"] = {"isotropic": {}, "shear": {"7": {"stage": "run shear", "exit_code": 3,
                                                                "message": "unstable"}}}
    entries, fits = study(tmp_path, [failed, fit_record(200.0, unidentified=("beta_A",))])
    out = tmp_path / "out"
    studyindex.write_study_tables("s", entries, fits, out / "sweep.md", out / "sweep.csv",
                                  out / "index.md")
    index = (out / "index.md").read_text().splitlines()
    header = next(line for line in index if line.startswith("| point |"))
    columns = [c.strip() for c in header.strip("|").split("|")]
    assert columns[:5] == ["point", "id", "seeds", "k", "n_realizations"]
    assert columns[5:8] == ["failed seeds", "B (N/m)", "G (N/m)"] and "beta_A" in columns
    rows = {line.split("|")[1].strip(): [c.strip() for c in line.strip("|").split("|")]
            for line in index if line.startswith("| [")}
    assert set(rows) == {"[k=5000](k=5000/)", "[base](base/)"}
    soft, plain = rows["[k=5000](k=5000/)"], rows["[base](base/)"]
    assert soft[1] == entries[0]["point"] and soft[3] == "5000" and plain[3] == "10000"
    assert soft[columns.index("B (N/m)")] == "100 [99, 101]"
    assert plain[columns.index("B (N/m)")] == "200 [199, 201]"
    assert plain[columns.index("beta_A")] == "— (beta_A: the ramp ends before saturation)"
    assert soft[columns.index("beta_A")] == "100 [99, 101]"
    assert soft[columns.index("failed seeds")] == "shear 7" and plain[columns.index("failed seeds")] == ""
    sweep = (out / "sweep.md").read_text()
    assert "| k=5000 |" in sweep and "| base |" in sweep
    assert (out / "sweep.csv").read_text().splitlines()[0].startswith("point,k,")


def test_varied_keys_are_the_parameters_that_differ():
    a, b = params.validate({"k": 5000.0}), params.validate({"k": 5000, "p0": 50.0})
    assert studyindex.varied_keys([a, b]) == ["p0"]
    assert studyindex.varied_keys([a]) == []


def test_biaxial_tables_of_a_study_reads_its_points_from_its_record(tmp_path, monkeypatch):
    from cli_runner import run_cli

    results = tmp_path / "results"
    (tmp_path / "scratch").mkdir()
    entries, _ = study(tmp_path / "scratch", [fit_record(100.0), fit_record(200.0)])
    for entry, record in zip(entries, [fit_record(100.0), fit_record(200.0)], strict=True):
        folder = results / "points" / entry["point"]
        (folder / entry["seed_set"]).mkdir(parents=True)
        record["settings"]["run_parameters"] = entry["parameters"]
        (folder / entry["seed_set"] / "fit.json").write_text(json.dumps(record))
        (folder / "params.yaml").write_text(yaml.safe_dump(dict(entry["parameters"])))
    record = {"study": "s", "config": "c.yaml", "seed_set": "seeds-1-3",
              "points": {entry["name"]: entry["point"] for entry in entries}}
    out = results / "studies" / "s"
    out.mkdir(parents=True)
    (out / "study.yaml").write_text(yaml.safe_dump(record, sort_keys=False))  # as the workflow
    args = ["tables", "--study", str(out / "study.yaml"), "--results", str(results),
            "--out", str(out / "sweep.md"), "--index", str(out / "index.md")]
    assert run_cli(monkeypatch, args) == 0
    expected = tmp_path / "expected"
    studyindex.write_study_tables("s", entries, [results / "points" / e["point"] / "seeds-1-3" / "fit.json"
                                                 for e in entries],
                                  expected / "sweep.md", expected / "sweep.csv", expected / "index.md")
    for name in ("sweep.md", "sweep.csv", "index.md"):
        assert (out / name).read_text() == (expected / name).read_text()
    assert run_cli(monkeypatch, [*args[:2], str(out / "none.yaml"), *args[3:]]) == 2  # no record
