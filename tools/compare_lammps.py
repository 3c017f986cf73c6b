"""The engine against LAMMPS on the pure-shear ramp of a packing, both timed as whole processes.

    python tools/compare_lammps.py PACKING [--repeats 5] [--lmp lmp] [--set KEY=VALUE ...]
    python tools/compare_lammps.py PACKING --write DIR      # only the LAMMPS files

From a packing of ``biaxial prepare`` it writes a LAMMPS data file and input script that
reproduce ``biaxial run --protocol shear --packing PACKING`` as closely as LAMMPS allows, then
runs, alternated in one call, ``--repeats`` rounds of both whole processes (``biaxial run
--protocol shear`` and ``lmp -in shear.in``, serial, one thread, each in a temporary folder)
and prints the medians and ranges of wall and CPU time, the ratio LAMMPS/biaxial, and the
deviation of the two stress paths (sigma_v and tau, compression positive) over the ramp.

The LAMMPS model (``units si``, ``dimension 2``, ``atom_style sphere``, ``fix enforce2d``):

- the same discs: positions, radii and peculiar velocities of the packing, masses rho pi r^2
  (``set group all density/disc rho``; read_data alone would give 3D spheres);
- the same contact law (eq. 5): ``pair_style granular`` with ``hooke k gamma_p``, ``damping
  velocity`` (a constant gamma_p in N s/m, not scaled by the effective mass), no tangential
  force (``tangential linear_nohistory 0 0``), no limit on the damping (the force is not
  clipped at the end of a contact, as in eq. 5);
- background damping -gamma_b v (eq. 2): ``fix viscous gamma_b``; velocity Verlet (``fix nve``)
  with the same time step dt = T / ceil(T / (dt_fraction t_c)) and number of steps;
- the same box path: ``fix deform 1 x variable ... y variable ... remap x`` with the lengths
  L0 exp(-+gamma(t)), gamma(t) = gamma_max (1 - cos(pi t/T))/2, the engine's formula
  (``erate``/``trate`` or ``final`` would stretch at a constant rate, not along the
  half-cosine); atoms are mapped affinely with the box. fix deform sets the box at the end of
  a step, after its forces, so the input sets there the engine's box of the next step: the
  forces of every step see the engine's box of that step (from the second step on; the
  first sees the box at rest, 1e-11 off);
- the same neighbour skin ``verlet_skin * r_min``, ``neigh_modify every 1 delay 0 check yes``;
- the stress: the virial pressure tensor (``compute pressure NULL virial``: no kinetic part,
  per area in 2D, compression positive) at the run's ``n_samples`` sample steps
  (``thermo v_next``, the engine's sample steps exactly); the thermo's ``lx``, ``ly`` at a
  step are already the next step's box (the area Lx Ly of pure shear does not change).

What LAMMPS does not reproduce exactly:

- contact damping: the engine's overlap rate includes the affine flow, -n.(v_q - v_p + D l)
  with D = diag(dLx/dt/Lx, dLy/dt/Ly); LAMMPS's velocities are the same peculiar velocities
  (``remap x``: the box map carries the affine motion) but its damping sees v_q - v_p only.
  At the default peak rate, gamma_p |D| |l| is about 3e-4 of a mean contact force;
- the stress: the engine's is the elastic sum of eq. 22 (k Delta only), LAMMPS's virial counts
  the whole pair force, the contact damping included;
- the order within a step: the engine drifts and then maps the positions to the new box,
  LAMMPS maps them (at the end of the step before) and then drifts, x L'/L + v dt instead of
  (x + v dt) L'/L, a difference of (L'/L - 1) v dt (about 1e-6 of a step's displacement at
  the peak rate); fix viscous adds -gamma_b v once per step at the half-step velocity, the
  engine at each half kick with the current velocity;
- the neighbour rebuild criterion: LAMMPS rebuilds when a disc has moved half the skin,
  the affine motion included; the engine when a contact could be missed, the affine motion
  taken out (both miss no contact).

Errors are one line: a missing ``lmp`` names it and says ``pip install "lammps[mpi]"``.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from biaxial import params
from biaxial.dem import scales
from biaxial.dem.box import preset_path
from biaxial.dem.protocols import PathSchedule, RampSchedule
from biaxial.dem.state import State, packing_state
from biaxial.errors import BiaxialError, ParameterError
from biaxial.files import read_netcdf, read_packing_file, write_texts
from biaxial.fit.settings import FitSettings
from biaxial.params.engine import EngineSettings

DATA_NAME = "packing.data"
INPUT_NAME = "shear.in"
LOG_NAME = "log.lammps"
THERMO_KEYWORDS = ("step", "c_stress[1]", "c_stress[2]", "lx", "ly")  # thermo_style custom
THERMO_COLUMNS = ("Step", "c_stress[1]", "c_stress[2]", "Lx", "Ly")  # their headers in the log


@dataclass(frozen=True)
class ShearCase:
    """The pure-shear ramp of a packing as ``biaxial run --protocol shear`` runs it."""

    state: State
    p: dict[str, Any]  # the run's validated parameters
    ramp: RampSchedule  # dt (s), n_steps, sample_steps


def shear_case(packing: Path, overrides: Sequence[str] = ()) -> ShearCase:
    """The packing's state, the run's parameters (the packing's, then ``overrides``
    ``KEY=VALUE``, as ``biaxial run --set``) and the time grid of its shear ramp.

    ParameterError for a quasi-static loading (LAMMPS runs the dynamic ramp only)."""
    packing_file = read_packing_file(packing)
    p = params.inherited_parameters(packing_file.attrs, None, list(overrides), packing)
    if p["loading"] != "dynamic":
        raise ParameterError(f"parameter 'loading' = {p['loading']!r}: LAMMPS runs the dynamic ramp only")
    state = packing_state(packing_file, EngineSettings.from_parameters(p).discs)
    schedule = PathSchedule.for_path(preset_path("shear", p), scales.time_step(p), p["n_samples"])
    return ShearCase(state=state, p=p, ramp=schedule.ramps[0])


def _g(value: float) -> str:
    """A float as LAMMPS reads it back to the same double."""
    return repr(float(value))


def data_file(case: ShearCase, title: str) -> str:
    """LAMMPS data file (atom_style sphere) of the packing: box [0, Lx] x [0, Ly], one atom
    per disc (id = label + 1, diameter 2r, density column rho, x, y, 0) and its peculiar
    velocity. The density column is the areal density; the input script turns it into the
    disc mass rho pi r^2 (``set density/disc``)."""
    arrays = case.state.in_label_order()
    rho = case.p["density"]
    r_max = float(arrays["r"].max())
    lines = [f"LAMMPS data file: {title}", "", f"{case.state.n} atoms", "1 atom types", "",
             f"0 {_g(case.state.Lx)} xlo xhi", f"0 {_g(case.state.Ly)} ylo yhi",
             f"{_g(-r_max)} {_g(r_max)} zlo zhi", "", "Atoms # sphere", ""]
    lines += [f"{i + 1} 1 {_g(2.0 * r)} {_g(rho)} {_g(x)} {_g(y)} 0"
              for i, (r, x, y) in enumerate(zip(arrays["r"], arrays["x"], arrays["y"], strict=True))]
    lines += ["", "Velocities", ""]
    lines += [f"{i + 1} {_g(vx)} {_g(vy)} 0 0 0 0"
              for i, (vx, vy) in enumerate(zip(arrays["vx"], arrays["vy"], strict=True))]
    return "\n".join(lines) + "\n"


def box_formulas(case: ShearCase) -> dict[str, str]:
    """Equal-style LAMMPS formulas (of the timestep number ``step``) of the shear ramp, one
    step ahead: fix deform sets the box at the end of step n, after that step's forces, so the
    box it sets there is the engine's box after step n + 1 (held at the end), which the forces
    of step n + 1 then see, as the engine's do (it maps the box before its forces).

    ``gamma`` (dimensionless), ``rate`` (d gamma/dt, 1/s), the box-length changes ``dLx``,
    ``dLy`` (m, from the start) and their rates ``vLx``, ``vLy`` (m/s), as in ``box.HalfCosineRamp``
    and ``StrainPath.box_lengths`` (x compressed: Lx = Lx0 exp(-gamma), Ly = Ly0 exp(gamma))."""
    amplitude, duration = case.p["shear.strain"], case.p["shear.duration"]
    phase = f"(PI*((ternary(step<{case.ramp.n_steps},step+1,{case.ramp.n_steps})*{_g(case.ramp.dt)})/{_g(duration)}))"
    Lx0, Ly0 = _g(case.state.Lx), _g(case.state.Ly)
    return {
        "gamma": f"{_g(amplitude)}*0.5*(1.0-cos({phase}))",
        "rate": f"{_g(amplitude)}*0.5*PI/{_g(duration)}*sin({phase})",
        "dLx": f"{Lx0}*(exp(-v_gamma)-1.0)",
        "dLy": f"{Ly0}*(exp(v_gamma)-1.0)",
        "vLx": f"-{Lx0}*exp(-v_gamma)*v_rate",
        "vLy": f"{Ly0}*exp(v_gamma)*v_rate",
    }


def sample_formulas(case: ShearCase) -> dict[str, str]:
    """Equal-style formulas giving, at a sample step, the next sample step (``next``, for
    ``thermo v_next``): sample k at rint(k h), h = n_steps/(n_samples - 1), rounded half to
    even as numpy's ``rint`` of ``linspace`` (``RampSchedule.for_ramp``)."""
    n_intervals = len(case.ramp.sample_steps) - 1
    h = _g(case.ramp.n_steps / n_intervals)
    return {
        "sample": f"round(step/{h})",
        "x_next": f"(v_sample+1)*{h}",
        "next": "(floor(v_x_next)+((v_x_next-floor(v_x_next))>0.5)"
                "+((v_x_next-floor(v_x_next))==0.5)*(floor(v_x_next)%2))",
    }


def write_case(case: ShearCase, folder: Path, title: str) -> None:
    """The data file and the input script of ``case`` in ``folder`` (atomic writes)."""
    write_texts({folder / DATA_NAME: data_file(case, title), folder / INPUT_NAME: input_script(case)})


def input_script(case: ShearCase, data_name: str = DATA_NAME) -> str:
    """The LAMMPS input script of the shear ramp of ``case`` (see the module docstring)."""
    p = case.p
    variables = {**box_formulas(case), **sample_formulas(case)}
    lines = [
        "# pure-shear ramp of a biaxial packing (tools/compare_lammps.py)",
        "units si", "dimension 2", "boundary p p p", "atom_style sphere",
        f"read_data {data_name}",
        f"set group all density/disc {_g(p['density'])}",
        "pair_style granular",
        f"pair_coeff * * hooke {_g(p['k'])} {_g(p['gamma_p'])} tangential linear_nohistory 0.0 0.0 "
        "damping velocity",
        "comm_modify vel yes",
        f"neighbor {_g(p['verlet_skin'] * p['r_min'])} bin",
        "neigh_modify every 1 delay 0 check yes",
        f"timestep {_g(case.ramp.dt)}",
        *(f'variable {name} equal "{formula}"' for name, formula in variables.items()),
        "fix integrate all nve",
        f"fix background all viscous {_g(p['gamma_b'])}",
        "fix box all deform 1 x variable v_dLx v_vLx y variable v_dLy v_vLy remap x",
        "fix plane all enforce2d",
        "compute stress all pressure NULL virial",
        f"thermo_style custom {' '.join(THERMO_KEYWORDS)}",
        "thermo_modify norm no format float %.17g",
        "thermo v_next",
        f"run {case.ramp.n_steps}",
    ]
    return "\n".join(lines) + "\n"


def lammps_samples(log_text: str) -> dict[str, np.ndarray]:
    """The thermo rows of a LAMMPS log: ``step``, ``sigma_xx``, ``sigma_yy`` (N/m, the virial
    pressure tensor), ``Lx``, ``Ly`` (m). Lines within the thermo block that are not rows
    (warnings) are skipped; the block ends at ``Loop time``. ValueError when the log holds no
    thermo row."""
    rows, inside = [], False
    for line in log_text.splitlines():
        fields = line.split()
        if tuple(fields) == THERMO_COLUMNS:
            inside = True
        elif line.startswith("Loop time"):
            inside = False
        elif inside and len(fields) == len(THERMO_COLUMNS):
            try:
                rows.append([float(f) for f in fields])
            except ValueError:
                continue
    if not rows:
        raise ValueError("the LAMMPS log holds no thermo rows (" + " ".join(THERMO_COLUMNS) + ")")
    values = np.array(rows).T
    return {"step": values[0].astype(np.int64), "sigma_xx": values[1], "sigma_yy": values[2],
            "Lx": values[3], "Ly": values[4]}


def stress_deviation(engine: dict[str, np.ndarray], lammps: dict[str, np.ndarray],
                     gamma: np.ndarray, fit: FitSettings | None = None) -> dict[str, float]:
    """How far LAMMPS's stress path is from the engine's, sample by sample at the samples'
    shear strains ``gamma`` (both compression positive, N/m).

    - ``sigma_v``, ``tau``: over the whole ramp, max |d sigma_v| / sigma_v and max |d tau| /
      max |tau| (tau starts at 0, so relative to its largest value on the ramp);
    - ``sigma_v_small``, ``tau_small``: the same pointwise, max |d x| / |x|, over the initial
      slope's window 0 < |gamma| <= ``fit.shear_window`` (2G S0, eq. 17);
    - ``ratio_engine``, ``ratio_lammps``: the mean tau/sigma_v of each over the s_max range
      of ``biaxial fit`` (``plateau_end - plateau_fraction`` to ``plateau_end`` of max |gamma|).
    """
    fit = fit or FitSettings()
    sigma_v = {side: 0.5 * (s["sigma_xx"] + s["sigma_yy"]) for side, s in (("e", engine), ("l", lammps))}
    tau = {side: 0.5 * (s["sigma_xx"] - s["sigma_yy"]) for side, s in (("e", engine), ("l", lammps))}
    small = (np.abs(gamma) > 0) & (np.abs(gamma) <= fit.shear_window)
    top = np.max(np.abs(gamma))
    plateau = ((np.abs(gamma) >= (fit.plateau_end - fit.plateau_fraction) * top)
               & (np.abs(gamma) <= fit.plateau_end * top))
    if not small.any() or not plateau.any():
        raise ValueError("the ramp has no sample in the initial-slope window or the s_max range")
    d_sigma_v = np.abs(sigma_v["l"] - sigma_v["e"])
    d_tau = np.abs(tau["l"] - tau["e"])
    return {
        "sigma_v": float(np.max(d_sigma_v / np.abs(sigma_v["e"]))),
        "tau": float(np.max(d_tau) / np.max(np.abs(tau["e"]))),
        "sigma_v_small": float(np.max(d_sigma_v[small] / np.abs(sigma_v["e"][small]))),
        "tau_small": float(np.max(d_tau[small] / np.abs(tau["e"][small]))),
        "ratio_engine": float(np.mean(tau["e"][plateau] / sigma_v["e"][plateau])),
        "ratio_lammps": float(np.mean(tau["l"][plateau] / sigma_v["l"][plateau])),
    }


@dataclass
class Timing:
    """Wall and CPU seconds (user + system) of one whole process."""

    wall: float
    cpu: float


def timed(argv: Sequence[str], cwd: Path, env: dict[str, str]) -> Timing:
    """Run ``argv`` in ``cwd`` to completion; its wall time and the CPU time of it and its
    children. RuntimeError naming the command and its last error line when it fails."""
    with tempfile.TemporaryFile() as stderr:
        started = time.perf_counter()
        pid = subprocess.Popen(list(argv), cwd=cwd, env=env, stdout=subprocess.DEVNULL, stderr=stderr).pid
        _, status, usage = os.wait4(pid, 0)
        wall = time.perf_counter() - started
        code = os.waitstatus_to_exitcode(status)
        if code != 0:
            stderr.seek(0)
            last = (stderr.read().decode(errors="replace").strip().splitlines() or ["(no message)"])[-1]
            raise RuntimeError(f"{argv[0]} exited with code {code}: {last}")
    return Timing(wall=wall, cpu=usage.ru_utime + usage.ru_stime)


def find_program(name: str, hint: str) -> str:
    """The path of the executable ``name``; a one-line RuntimeError with ``hint`` when absent."""
    found = shutil.which(name)
    if found is None:
        raise RuntimeError(f"{name!r} not found on PATH: {hint}")
    return found


def single_thread_env() -> dict[str, str]:
    """The environment of the timed processes: one OpenMP thread, one numba thread."""
    return {**os.environ, "OMP_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1"}


def _summary(values: Sequence[float]) -> str:
    return f"{statistics.median(values):.2f} s ({min(values):.2f}-{max(values):.2f})"


def stepping_seconds(side: str, work: Path) -> float:
    """The simulation's own time inside a finished process, s: the run file's ``wall_seconds``
    (biaxial) or the log's ``Loop time`` (LAMMPS)."""
    if side == "biaxial":
        return float(read_netcdf(work / "run.nc", "run", required=("wall_seconds",))[1]["wall_seconds"])
    loop = re.search(r"^Loop time of (\S+)", (work / LOG_NAME).read_text(), re.MULTILINE)
    if loop is None:
        raise RuntimeError(f"the LAMMPS log {LOG_NAME} has no 'Loop time' line")
    return float(loop[1])


def compare(packing: Path, overrides: Sequence[str], repeats: int, lmp: str) -> None:
    """Time ``repeats`` alternated rounds of both processes (the order swapped every round)
    and compare the stress paths of the last round. The engine runs as ``python -m
    biaxial.cli`` of this interpreter, so the install timed is the one this tool imports (a
    ``biaxial`` on PATH may belong to another environment)."""
    case = shear_case(packing, overrides)
    env = single_thread_env()
    sets = [arg for item in overrides for arg in ("--set", item)]
    commands = {
        "biaxial": [sys.executable, "-m", "biaxial.cli", "run", "--protocol", "shear",
                    "--packing", str(packing.resolve()), *sets, "--out", "run.nc"],
        "lammps": [lmp, "-in", INPUT_NAME, "-log", LOG_NAME, "-screen", "none", "-nocite"],
    }
    outputs = {"biaxial": "run.nc", "lammps": LOG_NAME}
    times: dict[str, list[Timing]] = {"biaxial": [], "lammps": []}
    stepping: dict[str, list[float]] = {"biaxial": [], "lammps": []}
    with tempfile.TemporaryDirectory(prefix="compare-lammps-") as folder:
        work = Path(folder)
        write_case(case, work, f"biaxial packing {packing.name}")
        for round_ in range(repeats):
            for side in ("biaxial", "lammps") if round_ % 2 == 0 else ("lammps", "biaxial"):
                (work / outputs[side]).unlink(missing_ok=True)
                times[side].append(timed(commands[side], work, env))
                stepping[side].append(stepping_seconds(side, work))
            print(f"round {round_ + 1}/{repeats}: biaxial {times['biaxial'][-1].wall:.2f} s, "
                  f"LAMMPS {times['lammps'][-1].wall:.2f} s wall", flush=True)
        values, attrs = read_netcdf(work / "run.nc", "run", variables=("sigma_xx", "sigma_yy", "gamma"))
        log = (work / LOG_NAME).read_text()
    lammps = lammps_samples(log)
    if not np.array_equal(lammps["step"], case.ramp.sample_steps):
        raise RuntimeError(f"LAMMPS sampled {lammps['step'].size} steps, not the engine's "
                           f"{case.ramp.sample_steps.size} sample steps")
    builds = re.search(r"Neighbor list builds = (\d+)", log)
    version = re.search(r"LAMMPS \(([^)]*)\)", log)
    deviation = stress_deviation(values, lammps, values["gamma"])
    wall = {side: [t.wall for t in times[side]] for side in times}
    cpu = {side: [t.cpu for t in times[side]] for side in times}
    ratios = [lam / eng for lam, eng in zip(wall["lammps"], wall["biaxial"], strict=True)]
    particle_steps = case.state.n * case.ramp.n_steps
    print(f"pure shear of {case.state.n} discs: gamma 0 -> {case.p['shear.strain']} in "
          f"{case.ramp.n_steps} steps of {case.ramp.dt:.6g} s, {case.ramp.sample_steps.size} samples; "
          f"LAMMPS {version[1] if version else '(version unknown)'}")
    print(f"neighbour builds: biaxial {int(attrs['n_neighbour_builds'])}, "
          f"LAMMPS {builds[1] if builds else 'unknown'}")
    for side, name in (("biaxial", "biaxial run"), ("lammps", "lmp")):
        inner = statistics.median(stepping[side])
        print(f"{name}: wall {_summary(wall[side])}, CPU {_summary(cpu[side])}; its simulation "
              f"{_summary(stepping[side])}, {inner * 1e9 / particle_steps:.1f} ns per particle-step "
              f"(medians of {repeats} alternated whole processes, ranges)")
    median = statistics.median
    print(f"LAMMPS/biaxial: wall {median(wall['lammps']) / median(wall['biaxial']):.2f} (medians), "
          f"{median(ratios):.2f} (median of per-round ratios, {min(ratios):.2f}-{max(ratios):.2f}); "
          f"CPU {median(cpu['lammps']) / median(cpu['biaxial']):.2f}; simulations alone "
          f"{median(stepping['lammps']) / median(stepping['biaxial']):.2f}")
    fit = FitSettings()
    print(f"stress over the whole ramp: max |d sigma_v|/sigma_v = {deviation['sigma_v']:.3g}, "
          f"max |d tau| / max|tau| = {deviation['tau']:.3g}; over |gamma| <= {fit.shear_window:g} "
          f"(the initial slope): max |d sigma_v|/sigma_v = {deviation['sigma_v_small']:.3g}, "
          f"max |d tau|/tau = {deviation['tau_small']:.3g}; mean tau/sigma_v over the s_max range: "
          f"biaxial {deviation['ratio_engine']:.4f}, LAMMPS {deviation['ratio_lammps']:.4f}")


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("packing", type=Path, help="packing netCDF from 'biaxial prepare'")
    parser.add_argument("--repeats", type=int, default=5, help="alternated rounds of both processes")
    parser.add_argument("--lmp", default="lmp", help="the LAMMPS executable")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="parameter of the run, passed to 'biaxial run --set' as well (repeatable)")
    parser.add_argument("--write", type=Path, metavar="DIR",
                        help=f"only write {DATA_NAME} and {INPUT_NAME} into DIR, run nothing")
    args = parser.parse_args(argv)
    try:
        if args.repeats < 1:
            raise ParameterError(f"--repeats must be 1 or more, got {args.repeats}")
        if args.write is not None:
            case = shear_case(args.packing, args.overrides)
            args.write.mkdir(parents=True, exist_ok=True)
            write_case(case, args.write, f"biaxial packing {args.packing.name}")
            print(f"wrote {args.write / DATA_NAME} and {args.write / INPUT_NAME}")
            return 0
        lmp = find_program(args.lmp, "install LAMMPS with 'pip install lammps' (with its MPI "
                           "library: pip install \"lammps[mpi]\"), or name it with --lmp")
        compare(args.packing, args.overrides, args.repeats, lmp)
    except BiaxialError as exc:
        print(f"compare_lammps: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return exc.exit_code
    except (RuntimeError, ValueError) as exc:
        print(f"compare_lammps: error: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
