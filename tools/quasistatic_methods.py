"""The quasi-static method's minimisations compared, increment by increment and ensemble by ensemble.

    python tools/quasistatic_methods.py prediction SEED [--set KEY=VALUE ...]
    python tools/quasistatic_methods.py increments SEED [--first 1] [--count 10] [--set KEY=VALUE ...]
    python tools/quasistatic_methods.py paired SEEDS [--set KEY=VALUE ...] [--against KEY=VALUE ...]

``prediction``: the wall-prepared packing of SEED relaxed to 1e-8 of the mean contact force;
for pure-shear increments of 1e-6 to 2e-4, the state the linear response predicts (the
affine map, then du = -H^-1 Xi d_eps on the backbone, as ``biaxial.dem.linear_response``)
against the affine state: their energies above the minimum FIRE reaches from the affine
state, and the prediction's largest net force over the mean contact force.

``increments``: the wall-prepared packing of SEED, sheared quasi-statically in increments of
``quasistatic.strain_step`` (FIRE, the defaults); from the same affine start state of each of
the ``--count`` increments from ``--first`` on, three minimisations to ``quasistatic.force_tol``:

- FIRE 2.0 (``Simulation.minimise``, the path goes on from its state);
- the linear-response first guess: the Newton step du = H^-1 F of the backbone at the affine
  state (rattlers and the two translations removed as in ``biaxial.dem.linear_response``),
  halved until the energy falls (at most 6 times, else not taken), then FIRE;
- FIRE to 1e-3 of the mean contact force, then Newton steps on the Hessian of every contact
  (the rattlers' floppy directions tethered as in the linear response's relaxation), each
  kept only when the energy falls, at most 6; FIRE finishes where Newton does not converge.

For each it prints the force evaluations (a Newton step counts one), the thread's CPU time
and the energy reached against the minimum that Newton steps from FIRE's state reach (to
1e-11 of the mean contact force, where they lower the energy).

``paired``: the isotropic and shear protocols at the parameter defaults (``loading:
quasistatic``, with the ``--against`` changes) and with the ``--set`` overrides on top, on
the wall-prepared packings of SEEDS (e.g. 1-8,11-20); the force evaluations and CPU time of both, and the change of 2B, 2G S0, s_max and A_max/2B
(``biaxial.fit``, its default windows, from the ensemble means; s_max without the plateau
check) with a 95 % bootstrap interval over the seeds, resampled jointly for both settings.
One process, single-threaded BLAS advised (``OPENBLAS_NUM_THREADS=1``).
"""

from __future__ import annotations

import argparse
import math
import time
from typing import Any

import numpy as np

from biaxial import params
from biaxial.dem import hessian as second
from biaxial.dem import scales
from biaxial.dem.linear_response import RATTLER_TETHER, _backbone_pairs, _Factorised
from biaxial.dem.measure import _contact_list, _rattlers
from biaxial.dem.protocols import prepare, run_protocol
from biaxial.dem.simulation import Simulation
from biaxial.dem.state import State, make_state
from biaxial.fit.estimators import Curves, FitSettings, estimate
from biaxial.params.engine import EngineSettings, strain_path

NEWTON_START_TOL = 1e-3  # the hybrid's FIRE stops here, then Newton
MAX_NEWTON = 6
MAX_HALVINGS = 6
REFERENCE_TOL = 1e-11  # the Newton polish of FIRE's minimum
FITTED = ("B", "G", "s_max", "A_max_over_2B")


def copy_state(state: State, density: float) -> State:
    return make_state(state.x.copy(), state.y.copy(), state.vx.copy(), state.vy.copy(),
                      state.r.copy(), state.Lx, state.Ly, density)


def energy(sim: Simulation) -> float:
    return sim.measure()["elastic_energy"]


def forces(sim: Simulation) -> np.ndarray:
    return np.column_stack([sim.fx, sim.fy]).ravel()


def displace(sim: Simulation, du: np.ndarray) -> None:
    """Move the discs by du (length 2n, m); forces of the new positions, rebuilt if needed."""
    sim.state.x += du[0::2]
    sim.state.y += du[1::2]
    sim.deform_affinely(sim.state.Lx, sim.state.Ly)


def rattlers(sim: Simulation) -> np.ndarray:
    s = sim.state
    contact_i, contact_j, _, _, n_c = _contact_list(sim.discs, sim.neighbours.pairs, s.Lx, s.Ly)
    return _rattlers(contact_i, contact_j, n_c, s.n)


def newton(sim: Simulation, max_steps: int, tol: float) -> tuple[int, bool]:
    """Newton steps on the Hessian of every contact, disc 0 held, the rattlers tethered; a
    step that raises the energy is undone. Returns (steps kept, converged to ``tol``)."""
    for step in range(max_steps):
        largest = float(np.sqrt(np.max(sim.fx**2 + sim.fy**2)))
        if largest < sim._stopping_force(tol, sim.force_balance()[1]):
            return step, True
        free = np.ones(2 * sim.state.n, dtype=bool)
        free[:2] = False
        tether = np.repeat(np.where(rattlers(sim), RATTLER_TETHER * sim.k, 0.0), 2)
        before = energy(sim)
        du = _Factorised(sim, sim.neighbours.pairs, free, tether).solve(forces(sim))
        displace(sim, du)
        if energy(sim) > before:
            displace(sim, -du)
            return step, False
    return max_steps, False


def linear_response_guess(sim: Simulation) -> float:
    """The backbone's Newton step from the affine state, halved until the energy falls;
    returns the fraction taken (0: none)."""
    rattler = rattlers(sim)
    free = np.repeat(~rattler, 2)
    held = int(np.flatnonzero(~rattler)[0])
    free[2 * held:2 * held + 2] = False
    du = _Factorised(sim, _backbone_pairs(sim.neighbours, rattler), free).solve(forces(sim))
    start = energy(sim)
    fraction = 1.0
    for _ in range(MAX_HALVINGS):
        displace(sim, fraction * du)
        if energy(sim) < start:
            return fraction
        displace(sim, -fraction * du)
        fraction /= 2.0
    return 0.0


PREDICTED_STRAINS = (1e-6, 1e-5, 1e-4, 2e-4)
PREDICTION_TOL = 1e-8


def prediction(seed: int, p: dict[str, Any]) -> None:
    dt_max = scales.time_step(p, "quasistatic.dt_max")
    engine = EngineSettings.from_parameters(p)
    relaxed = Simulation(prepare(engine, seed).state, engine)
    relaxed.minimise(PREDICTION_TOL, p["quasistatic.max_iterations"], dt_max, "the start")
    print("increment  (U_LR - U_min)/(U_affine - U_min)  largest net force of the prediction / mean contact force")
    for strain in PREDICTED_STRAINS:
        sim = Simulation(copy_state(relaxed.state, p["density"]), engine)
        rattler = rattlers(sim)
        free = np.repeat(~rattler, 2)
        held = int(np.flatnonzero(~rattler)[0])
        free[2 * held:2 * held + 2] = False
        backbone = _Factorised(sim, _backbone_pairs(sim.neighbours, rattler), free)
        contact_i, contact_j, _, mixed = backbone.contacts
        xi = second.mixed_derivatives(contact_i, contact_j, mixed, sim.state.n)
        du = backbone.solve(-(xi[:, 0] - xi[:, 1]) * strain)  # eps_xx = strain, eps_yy = -strain
        sim.deform_affinely(sim.state.Lx * math.exp(-strain), sim.state.Ly * math.exp(strain))
        affine = copy_state(sim.state, p["density"])
        u_affine = energy(sim)
        displace(sim, du)
        largest, mean_force = float(np.sqrt(np.max(sim.fx**2 + sim.fy**2))), sim.force_balance()[1]
        u_predicted = energy(sim)
        minimum = Simulation(affine, engine)
        minimum.minimise(PREDICTION_TOL, p["quasistatic.max_iterations"], dt_max, f"shear {strain:g}")
        u_min = energy(minimum)
        print(f"{strain:9.0e}  {(u_predicted - u_min) / (u_affine - u_min):10.3g}  {largest / mean_force:10.3g}")


def increments(seed: int, first: int, count: int, p: dict[str, Any]) -> None:
    tol, max_iterations = p["quasistatic.force_tol"], p["quasistatic.max_iterations"]
    dt_max = scales.time_step(p, "quasistatic.dt_max")
    engine = EngineSettings.from_parameters(p)
    sim = Simulation(prepare(engine, seed).state, engine)
    sim.minimise(tol, max_iterations, dt_max, "the start")
    Lx0, Ly0 = sim.state.Lx, sim.state.Ly
    print("increment  evaluations: FIRE, guess+FIRE, FIRE+Newton (Newton steps)  CPU ms: same  "
          "(U - U_Newton)/U_Newton: same  guess fraction")
    totals = np.zeros(6)
    for k in range(1, first + count):
        gamma = k * p["quasistatic.strain_step"]
        sim.deform_affinely(Lx0 * math.exp(-gamma), Ly0 * math.exp(gamma))
        if k < first:
            sim.minimise(tol, max_iterations, dt_max, f"increment {k}")
            continue
        affine = copy_state(sim.state, p["density"])
        started = time.thread_time()
        _, fire_evaluations, _ = sim.minimise(tol, max_iterations, dt_max, f"increment {k}")
        fire_cpu = time.thread_time() - started
        reference = Simulation(copy_state(sim.state, p["density"]), engine)
        newton(reference, 2 * MAX_NEWTON, REFERENCE_TOL)
        u_min = energy(reference)

        guessed = Simulation(copy_state(affine, p["density"]), engine)
        started = time.thread_time()
        fraction = linear_response_guess(guessed)
        _, guess_evaluations, _ = guessed.minimise(tol, max_iterations, dt_max, f"increment {k}")
        guess_cpu = time.thread_time() - started

        hybrid = Simulation(copy_state(affine, p["density"]), engine)
        started = time.thread_time()
        _, hybrid_evaluations, _ = hybrid.minimise(NEWTON_START_TOL, max_iterations, dt_max, f"increment {k}")
        steps, converged = newton(hybrid, MAX_NEWTON, tol)
        hybrid_evaluations += steps
        if not converged:
            hybrid_evaluations += hybrid.minimise(tol, max_iterations, dt_max, f"increment {k}")[1]
        hybrid_cpu = time.thread_time() - started
        excess = [(energy(s) - u_min) / u_min for s in (sim, guessed, hybrid)]
        totals += (fire_evaluations, guess_evaluations, hybrid_evaluations, fire_cpu, guess_cpu, hybrid_cpu)
        print(f"{k:9d}  {fire_evaluations:6d} {guess_evaluations:6d} {hybrid_evaluations:6d} ({steps}"
              f"{'' if converged else ', then FIRE'})  {1e3 * fire_cpu:6.1f} {1e3 * guess_cpu:6.1f} "
              f"{1e3 * hybrid_cpu:6.1f}  {excess[0]:9.2e} {excess[1]:9.2e} {excess[2]:9.2e}  {fraction:g}")
    print(f"all       {totals[0]:6.0f} {totals[1]:6.0f} {totals[2]:6.0f}  CPU s {totals[3]:.3f} "
          f"{totals[4]:.3f} {totals[5]:.3f}")


def realization(packing: State, p: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {"evaluations": 0, "cpu": 0.0}
    for protocol in ("isotropic", "shear"):
        run = run_protocol(copy_state(packing, p["density"]), EngineSettings.from_parameters(p), protocol,
                           strain_path(protocol, p))[0]
        out[protocol] = run.to_dataset()
        out["evaluations"] += run.attrs["n_steps"]
        out["cpu"] += run.attrs["cpu_seconds"]
    return out


def fitted(runs: list[dict[str, Any]], rows: np.ndarray) -> np.ndarray:
    def mean(protocol: str, name: str) -> np.ndarray:
        return np.mean([runs[i][protocol][name].values for i in rows], axis=0)

    curves = Curves(eps_v=runs[0]["isotropic"].eps_v.values, sigma_v_iso=mean("isotropic", "sigma_v"),
                    gamma=runs[0]["shear"].gamma.values, sigma_v_shear=mean("shear", "sigma_v"),
                    tau_shear=mean("shear", "tau"), anisotropy=mean("shear", "anisotropy"))
    values = estimate(curves, FitSettings(), strict=False, checks=False)
    return np.array([values[name] for name in FITTED])


def paired(seeds: list[int], overrides: dict[str, Any], against: dict[str, Any],
           n_bootstrap: int = 400) -> None:
    base = params.validate({**params.defaults(), "loading": "quasistatic", **against})
    other = params.validate({**base, **overrides})
    reference, changed = [], []
    for seed in seeds:
        packing = prepare(EngineSettings.from_parameters(base), seed).state
        reference.append(realization(packing, base))
        changed.append(realization(packing, other))
        print(f"seed {seed}: evaluations {reference[-1]['evaluations']} -> {changed[-1]['evaluations']}, "
              f"CPU s {reference[-1]['cpu']:.2f} -> {changed[-1]['cpu']:.2f}", flush=True)
    rows = np.arange(len(seeds))
    before, after = fitted(reference, rows), fitted(changed, rows)
    rng = np.random.default_rng(1)
    ratios = []
    for _ in range(n_bootstrap):
        pick = rng.integers(0, len(seeds), len(seeds))
        ratios.append(fitted(changed, pick) / fitted(reference, pick) - 1.0)
    low, high = np.nanpercentile(ratios, [2.5, 97.5], axis=0)
    total = {key: (sum(r[key] for r in reference), sum(r[key] for r in changed)) for key in ("evaluations", "cpu")}
    print(f"{len(seeds)} seeds, {overrides}: force evaluations x {total['evaluations'][1] / total['evaluations'][0]:.3f}, "
          f"CPU x {total['cpu'][1] / total['cpu'][0]:.3f}")
    for k, name in enumerate(FITTED):
        scale = 2.0 if name in ("B", "G") else 1.0
        print(f"{'2' if scale == 2.0 else ''}{name}: {scale * before[k]:.5g} -> {scale * after[k]:.5g}, "
              f"{100 * (after[k] / before[k] - 1):+.1f} % [{100 * low[k]:+.1f}, {100 * high[k]:+.1f}]")


def seed_list(text: str) -> list[int]:
    """Seeds from "1-8,11-20,25": ranges (both ends included) and single seeds."""
    seeds = []
    for part in text.split(","):
        low, _, high = part.partition("-")
        seeds.extend(range(int(low), int(high or low) + 1))
    return seeds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    predict = sub.add_parser("prediction")
    predict.add_argument("seed", type=int)
    one = sub.add_parser("increments")
    one.add_argument("seed", type=int)
    one.add_argument("--first", type=int, default=1)
    one.add_argument("--count", type=int, default=10)
    ensemble = sub.add_parser("paired")
    ensemble.add_argument("seeds", type=seed_list)
    ensemble.add_argument("--against", action="append", default=[], metavar="KEY=VALUE",
                          help="the reference's changes from the defaults (default: none)")
    for command in (predict, one, ensemble):
        command.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    args = parser.parse_args()
    overrides = params.parse_overrides(args.set)
    p = params.validate({**params.defaults(), **overrides})
    if args.command == "prediction":
        prediction(args.seed, p)
    elif args.command == "increments":
        increments(args.seed, args.first, args.count, p)
    else:
        paired(args.seeds, overrides, params.parse_overrides(args.against))


if __name__ == "__main__":
    main()
