"""The project's YAML parser (biaxial.vocabulary.yamltext): the safe loader's objects, duplicate
keys refused, errors as one line."""

from pathlib import Path

import pytest

from biaxial.vocabulary.yamltext import parse_yaml, yaml_error


def test_yaml_parser_gives_what_the_pure_python_safe_loader_gives():
    """Every YAML file the package and the workflow read, parsed by ``parse_yaml`` (libyaml where
    PyYAML has it) and by PyYAML's pure-Python safe loader, holds the same objects; invalid
    YAML raises the same error class."""
    import yaml

    root = Path(__file__).resolve().parents[2]
    texts = [path.read_text() for folder in ("src/biaxial", "config", "workflow")
             for path in sorted((root / folder).rglob("*.yaml"))]
    assert len(texts) >= 5
    for text in texts:
        assert parse_yaml(text) == yaml.load(text, Loader=yaml.SafeLoader)
    with pytest.raises(yaml.YAMLError):
        parse_yaml("key: [unclosed")


@pytest.mark.parametrize(("text", "line", "key", "first"), [
    ("a: 1\nb: 2\na: 3\n", 3, "a", 1),
    ("studies:\n  tiny: {}\n  other: {k: 1}\n  tiny: {k: 2}\n", 4, "tiny", 2),
    ("parameters: {n_particles: 10, k: 1, n_particles: 20}\n", 1, "n_particles", 1),
    ("- {x: 1}\n- {y: 1, y: 2}\n", 2, "y", 2),
])
def test_a_key_given_twice_is_refused_naming_the_key_and_both_lines(text, line, key, first):
    import yaml

    with pytest.raises(yaml.YAMLError) as caught:
        parse_yaml(text)
    message = yaml_error(caught.value)
    assert message.startswith(f"line {line}, column ")
    assert message.endswith(f"duplicate key {key!r} (first given on line {first})")


def test_keys_that_differ_and_merged_keys_overridden_are_not_duplicates():
    text = "base: &b {k: 1, p0: 2}\npoint:\n  <<: *b\n  k: 3\nother: {k: 1}\n"
    assert parse_yaml(text) == {"base": {"k": 1, "p0": 2}, "point": {"k": 3, "p0": 2},
                                      "other": {"k": 1}}
