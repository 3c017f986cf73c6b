"""Upper bounds of the sizes a config file, ``--set`` or a workflow config can ask for, and the
memory estimate of a job, checked before any work starts.

Bounds of one key alone (``n_particles``, ``n_samples``, ``cyclic.cycles``,
``quasistatic.max_iterations``) are the ``maximum`` of its entry in ``params.schema.yaml``.
The bounds here follow from several keys: the time steps of a dynamic path and of the wall
preparation (duration / dt, dt = dt_fraction t_c, eq. 6), the increments of a quasi-static
path, and the memory of a job. :func:`check_parameter_set` checks them for the fitted two
protocols, and ``params.validate`` calls it for every parameter set, so ``biaxial prepare``,
``biaxial run`` and every point of the workflow meet the same ones; :func:`check_path` checks
a path beyond the fitted two where one is asked for. The workflow's own sizes, its seeds and
its points, are bounded by :func:`check_seed_count`, :func:`check_study_size` and
:func:`check_realizations` (``params.points``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from biaxial.errors import ParameterError

MAX_STEPS = 1_000_000_000  # time steps of one dynamic path or of one wall preparation
MAX_INCREMENTS = 1_000_000  # affine increments (each an energy minimisation) of one quasi-static path
MAX_JOB_BYTES = 4 * 2**30  # memory of one job (a preparation or a run)
MAX_SEEDS = 10_000  # seeds of one seed set (a count or a list)
MAX_STUDY_POINTS = 1_000  # points of one study (the product of its swept lists)
MAX_REALIZATIONS = 20_000  # distinct (point, seed) pairs of a workflow config, each a packing and runs
# Memory of a job: the interpreter with the compiled kernels, then per disc (the random
# start's 100 pre-drawn numbers, the state, forces, cell and neighbour lists) and per sample
# (a measurement kept until the run file is written); upper rounding of what jobs take
# (docs/workflow.md, "Bounds").
BASE_BYTES = 256 * 2**20
BYTES_PER_PARTICLE = 1024
BYTES_PER_SAMPLE = 2048


def path_samples(durations: Sequence[float], n_samples: int) -> int:
    """How many samples a path of segments of ``durations`` (s) records
    (``strain_paths.segment_samples``, the junctions counted once)."""
    from biaxial.vocabulary.strain_paths import segment_samples

    return sum(segment_samples(durations, n_samples)) - (len(durations) - 1)


def job_bytes(n_particles: int, n_samples: int) -> int:
    """Estimated memory of a job of ``n_particles`` discs recording ``n_samples`` samples, bytes."""
    return BASE_BYTES + BYTES_PER_PARTICLE * n_particles + BYTES_PER_SAMPLE * n_samples


def _gib(n_bytes: float) -> str:
    return f"{n_bytes / 2**30:.3g} GiB"


def check_path(full: Mapping[str, Any], protocol: str) -> None:
    """Refuse a validated parameter set whose ``protocol`` path (``vocabulary.strain_paths.preset_path``)
    asks for more than the bounds of this module: more time steps (dynamic loading: the
    path's duration over dt = dt_fraction t_c, eq. 6) or quasi-static increments (about the
    samples plus the strain travelled over ``quasistatic.strain_step``) than one path may
    take, or more memory than one job may use (:func:`job_bytes`). ParameterError naming the
    key, the size and the bound."""
    from biaxial.vocabulary import scales
    from biaxial.vocabulary.protocols import MIRRORED_SHEAR
    from biaxial.vocabulary.strain_paths import preset_path

    segments = preset_path(protocol, full).segments
    durations = [segment.duration for segment in segments]
    samples = path_samples(durations, full["n_samples"])
    if full["loading"] == "dynamic":
        dt = scales.time_step(full)
        steps = sum(durations) / dt
        if steps > MAX_STEPS:
            key = {"custom": "custom.segments", MIRRORED_SHEAR: "shear.duration"}.get(
                protocol, f"{protocol}.duration")
            raise ParameterError(
                f"parameter {key!r}: the {protocol} path takes {steps:.3g} time steps "
                f"(dt = dt_fraction t_c = {dt:.3g} s), above the bound of {MAX_STEPS:.3g}")
    else:
        travel = sum(max(abs(s.d_eps_xx), abs(s.d_eps_yy)) for s in segments)
        increments = samples + travel / full["quasistatic.strain_step"]
        if increments > MAX_INCREMENTS:
            raise ParameterError(
                f"parameter 'quasistatic.strain_step': the {protocol} path takes about "
                f"{increments:.3g} quasi-static increments, above the bound of {MAX_INCREMENTS:.3g}")
    estimate = job_bytes(full["n_particles"], samples)
    if estimate > MAX_JOB_BYTES:
        key = "n_particles" if BYTES_PER_PARTICLE * full["n_particles"] > BYTES_PER_SAMPLE * samples \
            else "n_samples"
        raise ParameterError(
            f"parameter {key!r}: the {protocol} run of {full['n_particles']} discs and "
            f"{samples} samples needs about {_gib(estimate)} of memory, above the limit of "
            f"{_gib(MAX_JOB_BYTES)} per job")


def check_parameter_set(full: Mapping[str, Any]) -> None:
    """What ``params.validate`` checks of every parameter set: :func:`check_path` of the two
    fitted protocols (every point of the workflow runs them), and the time steps the wall
    preparation may take. The other paths are checked where they are asked for
    (``biaxial run --protocol``, the workflow's ``paths:``)."""
    from biaxial.vocabulary import scales
    from biaxial.vocabulary.protocols import PROTOCOLS

    for protocol in PROTOCOLS:
        check_path(full, protocol)
    if full["prepare.method"] == "walls":
        steps = full["prepare.max_time"] / scales.time_step(full, "prepare.dt_fraction")
        if steps > MAX_STEPS:
            raise ParameterError(
                f"parameter 'prepare.max_time': the wall preparation may take {steps:.3g} time "
                f"steps, above the bound of {MAX_STEPS:.3g}")


def check_seed_count(count: int) -> None:
    """Refuse a seed set of more than :data:`MAX_SEEDS` seeds (ParameterError on ``seeds``)."""
    if count > MAX_SEEDS:
        raise ParameterError(f"seeds: {count} seeds, above the workflow's bound of {MAX_SEEDS} per seed set")


def check_study_size(n_points: int) -> None:
    """Refuse a study of more than :data:`MAX_STUDY_POINTS` points, before they are validated."""
    if n_points > MAX_STUDY_POINTS:
        raise ParameterError(
            f"the study has {n_points} points, above the workflow's bound of {MAX_STUDY_POINTS}")


def check_realizations(pairs: int) -> None:
    """Refuse a workflow config of more than :data:`MAX_REALIZATIONS` (point, seed) pairs."""
    if pairs > MAX_REALIZATIONS:
        raise ParameterError(
            f"seeds: the studies ask for {pairs} realizations (points times their seeds), above "
            f"the workflow's bound of {MAX_REALIZATIONS}")
