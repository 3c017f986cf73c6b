"""Figs. 3-7 (biaxial.report.figures) and the biaxial figures command."""

import numpy as np
import pytest
from matplotlib.image import imread

from biaxial.files import write_netcdf
from biaxial.fit.record import write_fit
from biaxial.model.equations import anisotropy_monotonic
from biaxial.model.predict import predict
from biaxial.report.figures import (
    FIGURE_NAMES,
    WIDTH,
    ensemble_band,
    figure3,
    figure4,
    figure5,
    figure6,
    figure7,
)
from cli_runner import run_cli
from synthetic_ensembles import fit_record, model_ensemble, unidentify

RECORD = fit_record()


@pytest.fixture(scope="module")
def ensembles():
    return {"isotropic": model_ensemble("isotropic", n_realizations=4),
            "shear": model_ensemble("shear", n_realizations=4, seed=1)}


@pytest.fixture(scope="module")
def prediction(ensembles):
    return predict(RECORD, ensembles)


def line(figure, axis: int, label_start: str):
    ax = figure.axes[axis]
    return next(a for a in ax.get_lines() if a.get_label().startswith(label_start))


def slope(artist) -> float:
    x, y = artist.get_xdata(), artist.get_ydata()
    return (y[-1] - y[0]) / (x[-1] - x[0])


def test_ensemble_band_draws_realization_mean_and_std(ensembles):
    from matplotlib.figure import Figure

    ax = Figure().subplots()
    tau = ensembles["shear"]["tau"]
    ensemble_band(ax, ensembles["shear"]["gamma"].values, tau)
    realization, mean, upper, lower = ax.get_lines()
    np.testing.assert_allclose(realization.get_ydata(), tau.isel(realization=0).values)
    np.testing.assert_allclose(mean.get_ydata(), tau.mean("realization").values)
    np.testing.assert_allclose(upper.get_ydata() - lower.get_ydata(),
                               2.0 * tau.std("realization").values)
    assert realization.get_color() == "tab:red" and mean.get_linewidth() > upper.get_linewidth()


def test_figure3_has_the_2B_line(ensembles):
    figure = figure3(ensembles["isotropic"], RECORD)
    assert slope(line(figure, 0, "2B")) == pytest.approx(2.0 * RECORD["parameters"]["B"]["value"])
    assert "varepsilon_v" in figure.axes[1].get_xlabel()
    assert "N/m" in figure.axes[0].get_ylabel() and "N/m" in figure.axes[1].get_ylabel()


def test_figure4_and_5_have_the_initial_slopes(ensembles):
    two_g = 2.0 * RECORD["parameters"]["G"]["value"]
    assert slope(line(figure4(ensembles["shear"], RECORD), 1, "$2GS_0$")) == pytest.approx(two_g)
    zoom = figure5(ensembles["shear"], RECORD, zoom=0.004)
    assert slope(line(zoom, 1, "$2GS_0$")) == pytest.approx(two_g)
    assert slope(line(zoom, 0, "$A_0S_0$")) == pytest.approx(RECORD["parameters"]["A0"]["value"])
    assert max(line(zoom, 1, "mean").get_xdata()) <= 0.004


def test_figure6_shows_eq21_with_its_slope_and_saturation(ensembles):
    figure = figure6(ensembles["shear"], RECORD)
    gamma = ensembles["shear"]["gamma"].values
    a_max = RECORD["parameters"]["A_max_over_2B"]["value"]
    beta = RECORD["parameters"]["beta_A"]["value"]
    fitted = gamma <= RECORD["settings"]["anisotropy_range_gamma"][1]
    np.testing.assert_allclose(line(figure, 0, "eq. 21").get_ydata(),
                               anisotropy_monotonic(gamma[fitted], 0.0, a_max, beta))
    guide = line(figure, 0, "initial slope")
    x, y = guide.get_xdata(), guide.get_ydata()
    assert (y[1] - y[0]) / (x[1] - x[0]) == pytest.approx(beta * a_max)  # initial slope
    assert y[1] == y[2] == pytest.approx(a_max)  # saturation level


def test_figure7_draws_both_predictions(ensembles, prediction):
    figure = figure7(ensembles["shear"], RECORD, prediction)
    for phi in ("1", "S"):
        drawn = line(figure, 1, rf"model, $\Phi$ = {phi}").get_ydata()
        np.testing.assert_allclose(drawn, prediction["shear_tau"].sel(phi=phi).values)


def labels(figure, axis: int) -> list[str]:
    return [a.get_label() for a in figure.axes[axis].get_lines()]


def notes(figure, axis: int) -> list[str]:
    return [t.get_text() for t in figure.axes[axis].texts if t.get_gid() == "note"]


def test_unidentified_parameters_are_not_drawn_and_noted(ensembles):
    record = unidentify(fit_record(), "s_max", "G")
    shear = figure4(ensembles["shear"], record)
    assert not [x for x in labels(shear, 1) if x.startswith(("$2GS_0$", "$s_{max}"))]
    assert notes(shear, 1) == ["not drawn: G unidentified", "not drawn: s_max unidentified"]
    assert "mean" in labels(shear, 1)  # the data are still drawn
    zoom = figure5(ensembles["shear"], record, zoom=0.004)
    assert any(x.startswith("$A_0S_0$") for x in labels(zoom, 0))
    assert notes(zoom, 1) == ["not drawn: G unidentified"]
    anisotropy = figure6(ensembles["shear"], unidentify(fit_record(), "beta_A"))
    assert not [x for x in labels(anisotropy, 0) if x.startswith(("eq. 21", "initial slope"))]
    assert notes(anisotropy, 0) == ["not drawn: beta_A unidentified"]
    bulk = figure3(ensembles["isotropic"], unidentify(fit_record(), "B"))
    assert not [x for x in labels(bulk, 0) if x.startswith("2B")]
    assert notes(figure3(ensembles["isotropic"], RECORD), 0) == []
    assert notes(bulk, 0) == ["not drawn: B unidentified"]


def test_figure7_notes_a_missing_prediction(ensembles):
    record = unidentify(fit_record(), "s_max")
    figure = figure7(ensembles["shear"], record, predict(record, ensembles))
    assert not [x for x in labels(figure, 1) if x.startswith("model")]
    assert notes(figure, 1) == ["model not drawn: it needs s_max, unidentified"]


@pytest.mark.slow
def test_figures_command_writes_figures_and_tables(tmp_path, capsys, monkeypatch, ensembles,
                                                   prediction):
    for protocol, dataset in ensembles.items():
        write_netcdf(dataset, tmp_path / f"{protocol}.nc")
    write_fit(RECORD, tmp_path / "fit.json")
    write_netcdf(prediction, tmp_path / "predict.nc")
    outdir = tmp_path / "points" / "p1"
    code = run_cli(monkeypatch, [
        "figures", "--isotropic", str(tmp_path / "isotropic.nc"),
        "--shear", str(tmp_path / "shear.nc"), "--fit", str(tmp_path / "fit.json"),
        "--predict", str(tmp_path / "predict.nc"), "--outdir", str(outdir), "--dpi", "100"])
    assert code == 0
    assert "biaxial figures: 14 files" in capsys.readouterr().out
    for name in FIGURE_NAMES:
        assert (outdir / "figures" / f"{name}.pdf").read_bytes().startswith(b"%PDF")
        image = imread(outdir / "figures" / f"{name}.png")
        assert abs(image.shape[1] - WIDTH * 100) <= 1  # 8 cm at 100 dpi
    assert "| k | 10000 | N/m | 10000 |" in (outdir / "table1.md").read_text()
    assert (outdir / "table2.csv").read_text().startswith("parameter,value,ci_low,ci_high")
    assert not list(outdir.rglob("*.tmp"))


def test_figures_command_refuses_a_bad_prediction_file(tmp_path, capsys, monkeypatch,
                                                       ensembles):
    for protocol, dataset in ensembles.items():
        write_netcdf(dataset, tmp_path / f"{protocol}.nc")
    write_fit(RECORD, tmp_path / "fit.json")
    write_netcdf(ensembles["shear"], tmp_path / "predict.nc")  # not a prediction
    code = run_cli(monkeypatch, [
        "figures", "--isotropic", str(tmp_path / "isotropic.nc"),
        "--shear", str(tmp_path / "shear.nc"), "--fit", str(tmp_path / "fit.json"),
        "--predict", str(tmp_path / "predict.nc"), "--outdir", str(tmp_path / "out")])
    assert code == 2
    assert "shear_sigma_v" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_figures_command_draws_what_is_identified(tmp_path, capsys, monkeypatch, ensembles):
    record = unidentify(fit_record(), "s_max")
    for protocol, dataset in ensembles.items():
        write_netcdf(dataset, tmp_path / f"{protocol}.nc")
    write_fit(record, tmp_path / "fit.json")
    write_netcdf(predict(record, ensembles), tmp_path / "predict.nc")
    outdir = tmp_path / "point"
    code = run_cli(monkeypatch, [
        "figures", "--isotropic", str(tmp_path / "isotropic.nc"),
        "--shear", str(tmp_path / "shear.nc"), "--fit", str(tmp_path / "fit.json"),
        "--predict", str(tmp_path / "predict.nc"), "--outdir", str(outdir), "--dpi", "30"])
    assert code == 0, capsys.readouterr().err
    assert all((outdir / "figures" / f"{name}.png").is_file() for name in FIGURE_NAMES)
    table2 = (outdir / "table2.md").read_text()
    assert "| s_max | — |" in table2 and "no plateau of tau/sigma_v" in table2
