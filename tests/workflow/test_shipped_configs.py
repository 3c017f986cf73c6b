"""The shipped configs side by side: results of one are never repointed by another."""

from itertools import combinations
from pathlib import Path

import pytest

from biaxial import params
from biaxial.files import read_config_file
from biaxial.params import points

CONFIGS = sorted((Path(__file__).resolve().parents[2] / "config").glob("*.yaml"))


def study_records(path: Path) -> dict[str, tuple[str, dict[str, str]]]:
    """Each study of a config: its seed set and the point id of each name, as the workflow
    derives them (workflow/rules/common.smk)."""
    config = read_config_file(path)
    base = params.flatten(config.get("parameters") or {})
    studies = config["studies"]
    found, members = points.expand_studies(base, studies)
    records = {}
    for name, study in studies.items():
        ids = points.study_point_names(base, study, found, members[name])
        records[name] = (points.seed_set_id(points.study_seeds(study, config["seeds"]),
                                            points.study_fit(study)),
                         {point_name: point for point, point_name in ids.items()})
    return records


@pytest.mark.parametrize(("one", "other"), list(combinations(CONFIGS, 2)), ids=lambda p: p.stem)
def test_two_shipped_configs_give_a_study_name_the_same_points_and_seeds(one, other):
    mine, theirs = study_records(one), study_records(other)
    for name in sorted(set(mine) & set(theirs)):
        (seeds, named), (their_seeds, their_named) = mine[name], theirs[name]
        assert their_seeds == seeds, name
        for point_name in set(named) & set(their_named):
            assert their_named[point_name] == named[point_name], (name, point_name)


def test_the_records_tell_a_changed_point_apart():
    paper = study_records(CONFIGS[[p.stem for p in CONFIGS].index("config")])["paper"]
    smoke = study_records(CONFIGS[[p.stem for p in CONFIGS].index("smoke")])["smoke"]
    assert paper[0] == "seeds-1-100" and smoke[0] == "seeds-1-3"
    assert set(paper[1].values()) != set(smoke[1].values())
