"""`biaxial fit` with fewer than two realizations: values, no intervals, and a warning."""

import json

import pytest

from cli_runner import run_cli
from synthetic_ensembles import write_pair


@pytest.mark.parametrize("n_realizations", [1, 2])
def test_a_fit_of_one_realization_warns_that_it_has_no_interval(tmp_path, capsys, monkeypatch,
                                                                  n_realizations):
    iso, shear = write_pair(tmp_path, n_realizations=n_realizations)
    out = tmp_path / "fit.json"
    code = run_cli(monkeypatch, ["fit", "--isotropic", str(iso), "--shear", str(shear), "--out", str(out),
                                 "--n-bootstrap", "5"])
    assert code == 0
    warnings = [line for line in capsys.readouterr().err.splitlines() if "realization:" in line]
    record = json.loads(out.read_text())
    assert record["n_realizations"] == n_realizations
    intervals = [entry["ci_low"] for entry in record["parameters"].values() if entry["value"] is not None]
    if n_realizations == 1:
        assert warnings == ["biaxial fit: warning: 1 realization: the values have no bootstrap interval "
                            "and no spread (null); an interval needs two realizations at least"]
        assert intervals and all(low is None for low in intervals)
    else:
        assert warnings == []
        assert any(low is not None for low in intervals)
