"""The commands and links of README.md and docs/*.md: every `biaxial`, `snakemake` and `pytest`
line of a fenced code block names a command, options and files that exist, and every
relative link or image points to a file of the repository (and a heading of it, for an
anchor)."""

from __future__ import annotations

import contextlib
import io
import re
import shlex
import subprocess
import sys
from functools import cache
from pathlib import Path

import pytest

from biaxial.commands import COMMANDS, build_parser

ROOT = Path(__file__).resolve().parents[1]
DOCUMENTS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]

# snakemake options followed by one value, and those followed by KEY=VALUE items
SNAKEMAKE_VALUE = {"--cores", "-c", "--jobs", "-j", "--configfile", "--configfiles",
                   "--workflow-profile", "--profile", "--report", "--directory", "-d",
                   "--snakefile", "-s", "--executor", "-e"}
SNAKEMAKE_ITEMS = {"--config", "-C", "--default-resources", "--set-resources",
                   "--set-threads", "--resources"}
PATH_OPTIONS = {"--configfile", "--configfiles", "--workflow-profile", "--snakefile", "-s"}
PLACEHOLDER = re.compile(r"<[^<>]*>")
OUTPUT_LINE = re.compile(r"^biaxial \S+: (error|warning)\b")


def code_lines(text: str) -> list[tuple[int, str]]:
    """(line number, command) for every line of a fenced code block; lines ending in a
    backslash are joined with the next."""
    lines: list[tuple[int, str]] = []
    inside = False
    pending: tuple[int, str] | None = None
    for number, line in enumerate(text.splitlines(), start=1):
        if line.lstrip().startswith("```"):
            inside = not inside
            continue
        if not inside:
            continue
        if pending is not None:
            start, head = pending
            line, number = head + " " + line.strip(), start
            pending = None
        if line.rstrip().endswith("\\"):
            pending = (number, line.rstrip()[:-1])
            continue
        lines.append((number, line.strip()))
    return lines


def commands(text: str) -> list[tuple[int, list[str]]]:
    """The `biaxial`, `snakemake` and `pytest` commands of the code blocks, as tokens (leading
    VAR=value assignments and `nice -n N` dropped, comments cut, placeholders kept)."""
    found = []
    for number, line in code_lines(text):
        if OUTPUT_LINE.match(line):
            continue  # a command's error or warning message, not a command
        try:
            tokens = shlex.split(line, comments=True)
        except ValueError:
            continue  # not shell (e.g. a Python or YAML line)
        while tokens and re.fullmatch(r"[A-Z_][A-Z0-9_]*=\S*", tokens[0]):
            tokens = tokens[1:]
        if tokens[:1] == ["nice"]:
            tokens = tokens[3:] if tokens[1:2] == ["-n"] else tokens[1:]
        if tokens and tokens[0] in ("biaxial", "snakemake", "pytest"):
            found.append((number, tokens))
    return found


def substitute(tokens: list[str]) -> list[str]:
    """Placeholders such as <id> or <partition> replaced by a plain word."""
    return [PLACEHOLDER.sub("x", token) for token in tokens]


@cache
def db_verbs() -> frozenset[str]:
    """The actions `biaxial db --help` lists."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out), pytest.raises(SystemExit):
        build_parser("db").parse_args(["db", "--help"])
    listing = out.getvalue().split("positional arguments:", 1)[1]
    return frozenset(re.findall(r"^    (\w+)\s", listing, flags=re.M))


def check_biaxial(tokens: list[str]) -> str | None:
    """None if the command exists and accepts its options, else why not."""
    if len(tokens) < 2 or tokens[1] not in COMMANDS:
        return f"no biaxial command {tokens[1:2]}; the commands are {', '.join(COMMANDS)}"
    if tokens[1] == "db" and (len(tokens) < 3 or tokens[2] not in db_verbs()):
        return f"'biaxial db' has no action {tokens[2:3]}; it lists {sorted(db_verbs())}"
    argv = substitute(tokens[1:])
    if "--help" in argv or "-h" in argv:
        argv = [a for a in argv if a not in ("--help", "-h")]
    error = io.StringIO()
    try:
        with contextlib.redirect_stderr(error), contextlib.redirect_stdout(io.StringIO()):
            build_parser(tokens[1]).parse_args(argv)
    except SystemExit as exc:
        if exc.code:
            return error.getvalue().strip().splitlines()[-1]
    if tokens[1:3] == ["db", "sql"]:
        return check_sql(tokens[3])
    return None


def check_sql(statement: str) -> str | None:
    """None if the statement compiles against the database's tables and columns."""
    import sqlite3

    from biaxial import db, params

    con = sqlite3.connect(":memory:")
    try:
        con.executescript(db.SCHEMA)
        columns = ", ".join(f'"{key}"' for key in params.defaults())
        con.execute(f"CREATE TABLE points (point_id TEXT PRIMARY KEY, packing_id TEXT, "
                    f"parameters TEXT, path TEXT, {columns})")
        con.execute(f"EXPLAIN {statement}")
    except sqlite3.Error as exc:
        return f"SQL: {exc}"
    finally:
        con.close()
    return None


@cache
def snakemake_options() -> frozenset[str]:
    """The options `snakemake --help` lists."""
    out = subprocess.run([sys.executable, "-m", "snakemake", "--help"], capture_output=True,
                         text=True, check=True, cwd=ROOT).stdout
    return frozenset(re.findall(r"(?<![\w-])(--?[A-Za-z][\w-]*)", out))


@cache
def rule_names() -> frozenset[str]:
    """Rule names of the Snakefile and the rule files it includes."""
    names = set()
    for path in [ROOT / "Snakefile", *(ROOT / "workflow" / "rules").glob("*.smk")]:
        names.update(re.findall(r"^\s*rule\s+(\w+)\s*:", path.read_text(), flags=re.M))
    return frozenset(names)


def check_snakemake(tokens: list[str]) -> str | None:
    """None if the options exist, their files exist and a target is a rule or a results file."""
    args = tokens[1:]
    i = 0
    while i < len(args):
        arg = args[i]
        if arg.startswith("-"):
            option, _, inline = arg.partition("=")
            if option not in snakemake_options():
                return f"snakemake has no option {option}"
            if option in SNAKEMAKE_VALUE:
                value = inline or (args[i + 1] if i + 1 < len(args) else "")
                if not value:
                    return f"{option} needs a value"
                if option in PATH_OPTIONS and not PLACEHOLDER.search(value):
                    if not (ROOT / value).exists():
                        return f"{option} {value}: no such file in the repository"
                i += 1 if inline else 2
                continue
            i += 1
            if option in SNAKEMAKE_ITEMS:
                while i < len(args) and "=" in args[i] and not args[i].startswith("-"):
                    i += 1
            continue
        if arg not in rule_names() and not arg.startswith("results/"):
            return f"target {arg!r} is neither a rule ({', '.join(sorted(rule_names()))}) nor a results file"
        i += 1
    return None


def check_pytest(tokens: list[str]) -> str | None:
    """None if every path argument exists."""
    for before, arg in zip(tokens, tokens[1:], strict=False):
        if arg.startswith("-") or before in ("-k", "-m"):
            continue
        if not (ROOT / arg.split("::")[0]).exists():
            return f"pytest: no such path {arg}"
    return None


CHECKS = {"biaxial": check_biaxial, "snakemake": check_snakemake, "pytest": check_pytest}


def problems(document: Path) -> list[str]:
    """'<file>:<line>: <command>: <why>' for every command of ``document`` that does not exist
    as written."""
    name = document.relative_to(ROOT) if ROOT in document.parents else document.name
    found = []
    for number, tokens in commands(document.read_text()):
        why = CHECKS[tokens[0]](tokens)
        if why:
            found.append(f"{name}:{number}: {shlex.join(tokens)}: {why}")
    return found


def slug(heading: str) -> str:
    """The anchor a Markdown renderer (GitHub's rule) gives a heading."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return text.replace(" ", "-")


def anchors(text: str) -> set[str]:
    inside = False
    found = set()
    for line in text.splitlines():
        if line.lstrip().startswith("```"):
            inside = not inside
        elif not inside and re.match(r"#{1,6} ", line):
            found.add(slug(line.lstrip("#")))
    return found


def broken_links(document: Path) -> list[str]:
    text = document.read_text()
    prose = re.sub(r"```.*?```", "", text, flags=re.S)
    found = []
    for target in re.findall(r"!?\[[^\]]*\]\(([^)\s]+)\)", prose):
        if re.match(r"[a-z]+:", target):
            continue  # a web address
        path, _, anchor = target.partition("#")
        linked = (document.parent / path).resolve() if path else document
        if ROOT not in linked.parents and linked != ROOT:
            found.append(f"{document.relative_to(ROOT)}: {target}: outside the repository")
        elif not linked.exists():
            found.append(f"{document.relative_to(ROOT)}: {target}: no such file")
        elif anchor and linked.suffix == ".md" and anchor not in anchors(linked.read_text()):
            found.append(f"{document.relative_to(ROOT)}: {target}: no heading #{anchor}")
    return found


@pytest.mark.parametrize("document", DOCUMENTS, ids=lambda p: str(p.relative_to(ROOT)))
def test_commands_exist_and_accept_their_options(document):
    assert problems(document) == []


@pytest.mark.parametrize("document", DOCUMENTS, ids=lambda p: str(p.relative_to(ROOT)))
def test_links_point_to_files_of_the_repository(document):
    assert broken_links(document) == []


def test_the_documents_hold_commands_of_every_kind():
    kinds = {tokens[0] for document in DOCUMENTS for _, tokens in commands(document.read_text())}
    assert kinds == {"biaxial", "snakemake", "pytest"}


def test_a_wrong_command_option_or_target_is_named(tmp_path):
    text = "\n".join([
        "```",
        "biaxial frobnicate --out x",                     # no such command
        "biaxial db drop                 # not an action",
        "biaxial fit --isotropic a.nc --shear b.nc --out c.json --no-such-option",
        "biaxial db runs --where protocol=shear",          # fine
        'biaxial db sql "SELECT wall_time FROM runs"',     # no such column
        "snakemake --cores 2 --configfile config/missing.yaml",
        "snakemake --cores 2 no_such_rule",
        "snakemake --cores 2 --no-such-flag",
        "snakemake --workflow-profile workflow/profiles/slurm --default-resources slurm_partition=<p>",
        "BIAXIAL_TEST_SLURM=1 pytest tests/no_such_test.py -k slurm",
        "biaxial run: error: cannot write 'x.nc'",         # output, not a command
        "```",
    ])
    document = tmp_path / "doc.md"
    document.write_text(text)
    reported = problems(document)
    assert len(reported) == 8, reported
    assert "frobnicate" in reported[0] and "drop" in reported[1]
    assert "--no-such-option" in reported[2] and "wall_time" in reported[3]
    assert "config/missing.yaml" in reported[4] and "no_such_rule" in reported[5]
    assert "--no-such-flag" in reported[6] and "no_such_test.py" in reported[7]


def test_a_broken_link_or_anchor_is_named(tmp_path, monkeypatch):
    docs = tmp_path / "docs"
    docs.mkdir()
    (docs / "a.md").write_text("# A\n\n## Some heading (`x` → y)\n")
    (docs / "b.md").write_text("[ok](a.md#some-heading-x--y) [gone](nothing.md) "
                               "![img](a.png) [anchor](a.md#nowhere) [out](../../x.md) "
                               "[web](https://example.org)\n")
    monkeypatch.setattr(sys.modules[__name__], "ROOT", tmp_path)
    reported = broken_links(docs / "b.md")
    assert len(reported) == 4, reported
    assert "nothing.md" in reported[0] and "a.png" in reported[1]
    assert "#nowhere" in reported[2] and "outside" in reported[3]



REPOSITORY_PATH = re.compile(r"(?<![\w/.-])((?:src|tests|tools|workflow|config|docs)/[\w./-]*\w)")


def missing_paths(document: Path) -> list[str]:
    """Paths of the repository that ``document`` names (in prose or code) and that do not exist."""
    return [f"{document.name}: {path}" for path in REPOSITORY_PATH.findall(document.read_text())
            if not (ROOT / path).exists()]


@pytest.mark.parametrize("document", DOCUMENTS, ids=lambda p: str(p.relative_to(ROOT)))
def test_named_repository_paths_exist(document):
    assert missing_paths(document) == []


def test_a_missing_repository_path_is_named(tmp_path):
    document = tmp_path / "doc.md"
    document.write_text("see `config/config.yaml` and `docs/nothing.md`, not results/x.nc\n")
    assert missing_paths(document) == ["doc.md: docs/nothing.md"]


# Measured figures live in dated docs tables (docs/performance.md and the manual's pages), not
# in the package's docstrings, comments and schemas or the configs' comments, where they go stale.
MEASURED_TIME = re.compile(r"\b\d+(?:\.\d+)? ?(?:ns|ms|CPU s|CPU seconds|min|minutes)\b")
SOURCE_TEXT = [*sorted((ROOT / "src").rglob("*.py")), *sorted((ROOT / "src").rglob("*.yaml")),
               *sorted((ROOT / "config").glob("*.yaml")), *sorted((ROOT / "workflow" / "schemas").glob("*.yaml"))]
DATE = re.compile(r"\b20\d\d-\d\d-\d\d\b")
TABLE_DELIMITER = re.compile(r"^\|(?: *:?-{3,}:? *\|)+ *$")  # the row under a table's header


def measured_times(path: Path) -> list[str]:
    """'<file>:<line>: <figure>' for every time figure (ns, ms, CPU s, min) written in ``path``."""
    name = path.relative_to(ROOT) if ROOT in path.parents else path.name
    return [f"{name}:{number}: {match.group(0)}"
            for number, line in enumerate(path.read_text().splitlines(), start=1)
            for match in MEASURED_TIME.finditer(line)]


def undated_tables(text: str) -> list[int]:
    """Line numbers of the Markdown tables (a header row, then its delimiter row) of ``text``
    whose section (from the heading before the table to the table's end) names no date of
    measurement (YYYY-MM-DD)."""
    found = []
    lines = text.splitlines()
    section_start = 0
    inside_code = False
    for number, line in enumerate(lines):
        if line.lstrip().startswith("```"):
            inside_code = not inside_code
        elif not inside_code and re.match(r"#{1,6} ", line):
            section_start = number
        elif (not inside_code and line.startswith("|") and number + 1 < len(lines)
              and TABLE_DELIMITER.match(lines[number + 1])):
            end = number
            while end < len(lines) and lines[end].startswith("|"):
                end += 1
            if not DATE.search("\n".join(lines[section_start:end])):
                found.append(number + 1)
    return found


@pytest.mark.parametrize("path", SOURCE_TEXT, ids=lambda p: str(p.relative_to(ROOT)))
def test_source_and_configs_quote_no_measured_times(path):
    assert measured_times(path) == []


def test_every_table_of_the_performance_page_is_dated():
    assert undated_tables((ROOT / "docs" / "performance.md").read_text()) == []


def test_a_measured_time_or_an_undated_table_is_named(tmp_path):
    source = tmp_path / "module.py"
    source.write_text('"""Steps in 21.3 ns each; prepares in about 2 min."""\nSAMPLING_S = 0.5  # s\n'
                      'print(f"{ns:.1f} CPU ns")\n')
    assert measured_times(source) == ["module.py:1: 21.3 ns", "module.py:1: 2 min"]
    text = ("# Page\n\n## Dated\n\nMeasured 2026-12-20:\n\n| a | b |\n| --- | --- |\n| 1 | 2 |\n\n"
            "## Undated\n\n| a | b |\n| --- | --- |\n| 1 | 2 |\n\n```\n| x |\n| --- |\n```\n"
            "a sentence wrapped before\n|x| < 1 is prose\n")
    assert undated_tables(text) == [13]
