"""``biaxial accuracy report`` end to end on a synthetic two-point study of known errors."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import xarray as xr

from biaxial import points
from biaxial.accuracy import settings as accuracy_settings
from biaxial.accuracy import study
from biaxial.accuracy.stability import LIMIT_COLUMNS, PROBE_COLUMNS
from biaxial.accuracy.tablefiles import read_rows, write_rows
from biaxial.files import write_netcdf, write_text
from cli_runner import run_cli
from synthetic_ensembles import TRUE_PARAMETERS, model_ensemble

SEEDS = [1, 2, 3, 4]
CONFIG = {
    "parameters": {"n_particles": 100},
    "seeds": SEEDS,
    "fit": {"n_bootstrap": 5},
    "studies": {"base": {}, "dt": {"dt_fraction": [0.04, 0.02]}},
    "accuracy": {"label": "synthetic", "baseline_study": "base", "n_bootstrap": 10,
                 "knobs": {"dt_fraction": {"study": "dt", "parameter": "dt_fraction",
                                           "careful": "smallest"}},
                 "realizations": [2, 4]},
}


N_ENSEMBLE = 1000  # n_particles of the synthetic ensembles (the package defaults)


def wall(steps: int) -> float:
    """Synthetic job time: 100 ns per particle-step and 0.5 s per job."""
    return 1e-7 * steps * N_ENSEMBLE + 0.5


def _with_costs(ensemble: xr.Dataset, steps: int) -> xr.Dataset:
    n = ensemble.sizes["realization"]
    shape = (n, ensemble.sizes["sample"])
    ensemble = ensemble.assign_coords(n_steps=("realization", np.full(n, steps)),
                                      wall_seconds=("realization", np.full(n, wall(steps))))
    return ensemble.assign(kinetic_energy=(("realization", "sample"), np.full(shape, 1e-9)),
                           elastic_energy=(("realization", "sample"), np.full(shape, 1e-3)))


def write_point(directory, parameters, steps):
    for protocol in ("isotropic", "shear"):
        ensemble = model_ensemble(protocol, parameters, n_realizations=len(SEEDS), seeds=SEEDS,
                                  seed=7 if protocol == "shear" else 3)
        write_netcdf(_with_costs(ensemble, steps), directory / f"ensemble_{protocol}.nc")
    for seed in SEEDS:
        packing = xr.Dataset(attrs={"n_steps": 2 * steps, "wall_seconds": wall(2 * steps),
                                    "time": 0.5})
        write_netcdf(packing, directory / "packings" / f"seed{seed}.nc")


def test_report_finds_the_known_deviation_and_writes_everything(tmp_path, monkeypatch):
    found, members = points.expand_studies(CONFIG["parameters"], CONFIG["studies"])
    manifest = study.build_manifest(accuracy_settings.from_config(CONFIG), found, members,
                                    SEEDS, CONFIG["fit"])
    (knob,) = manifest["knobs"]
    coarse, fine = (entry["point"] for entry in knob["points"])
    assert fine == manifest["baseline"]
    stiffer = dataclasses.replace(TRUE_PARAMETERS, B=1.05 * TRUE_PARAMETERS.B)
    write_point(tmp_path / "points" / coarse, stiffer, steps=1000)
    write_point(tmp_path / "points" / fine, TRUE_PARAMETERS, steps=2000)
    manifest_path = tmp_path / "accuracy" / "study.yaml"
    write_text(study.manifest_text(manifest), manifest_path)
    probes = tmp_path / "accuracy" / "stability.csv"
    write_rows([{"system": "two discs", "damping": "damped", "dt_fraction": f, "stable": f < 0.5,
                 "error": f if f < 0.5 else float("nan"), "cause": "" if f < 0.5 else "boom"}
                for f in (0.01, 0.1, 1.0)], probes, PROBE_COLUMNS)
    write_rows([{"system": "two discs", "damping": "damped", "largest_stable": 0.1,
                 "smallest_unstable": 1.0, "largest_accurate": 0.01, "smallest_inaccurate": 0.1,
                 "tolerance": 0.01, "cause": "boom"}],
               tmp_path / "accuracy" / "stability_limits.csv", LIMIT_COLUMNS)
    code = run_cli(monkeypatch, ["accuracy", "report", "--manifest", str(manifest_path),
                                 "--stability", str(probes), "--points-dir",
                                 str(tmp_path / "points"), "--outdir", str(tmp_path / "accuracy")])
    assert code == 0
    out = tmp_path / "accuracy"
    rows = read_rows(out / "deviations.csv")
    (bulk,) = [r for r in rows if r["point"] == coarse and r["quantity"] == "2B"]
    assert abs(bulk["deviation"] - 0.05) < 0.005 and bulk["significant"] is True
    cost = {r["point"]: r for r in read_rows(out / "cost.csv")}
    assert cost[coarse]["ns_per_particle_step"] == pytest.approx(100.0)  # calibration
    assert cost[coarse]["seconds_per_job"] == pytest.approx(0.5)
    # 100 ns x 1000 discs x (2 + 1 + 1) x steps + 3 jobs x 0.5 s
    assert cost[coarse]["per_realization_s"] == pytest.approx(0.4 + 1.5)
    assert cost[fine]["per_realization_s"] == pytest.approx(0.8 + 1.5)
    assert cost[fine]["total_s"] == pytest.approx(4 * 2.3)
    assert cost[fine]["wall_per_realization_s"] == pytest.approx(wall(4000) + 2 * wall(2000))
    report = (out / "REPORT.md").read_text()
    for heading in ("## Stability map", "## Fitted quantities against the reference",
                    "## Recommendation", "## Model choice: Phi = 1 or Phi = S",
                    "## Where the methods fail"):
        assert heading in report
    assert "boom" in report
    for name in ("error_vs_cost", "curves_rms", "statistical_vs_systematic", "stability_map"):
        assert (out / f"{name}.png").stat().st_size > 0
    phi = read_rows(out / "phi.csv")
    assert {str(r["phi"]) for r in phi} == {"1", "S"}
    assert len(phi) == 2 * 2 * 2 * 2  # points x protocols x Phi x (sigma_v, tau)
