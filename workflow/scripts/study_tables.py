"""The `study_tables` rule: a study's sweep table and index.md (biaxial.report.studies)."""

import sys

from biaxial.report.studies import write_study_tables

with open(snakemake.log[0], "w") as log:  # noqa: F821 (the rule's snakemake object)
    sys.stdout = sys.stderr = log
    write_study_tables(
        snakemake.wildcards.study,  # noqa: F821
        snakemake.params.entries,  # noqa: F821
        list(snakemake.input.fits),  # noqa: F821
        snakemake.output.md,  # noqa: F821
        snakemake.output.csv,  # noqa: F821
        snakemake.output.index,  # noqa: F821
    )
    print(f"study {snakemake.wildcards.study}: {len(snakemake.input.fits)} points")  # noqa: F821
