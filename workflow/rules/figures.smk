# The paper's figures 3-7 and tables 1-2 for one point.

FIGURES = ("fig3_isotropic", "fig4_shear", "fig5_shear_zoom", "fig6_anisotropy", "fig7_model")
TABLES = ("table1", "table2")


def figure_outputs(point):
    base = POINT_DIR.format(point=point)
    return [f"{base}/figures/{name}.{ext}" for name in FIGURES for ext in ("png", "pdf")] + [
        f"{base}/{name}.{ext}" for name in TABLES for ext in ("md", "csv")
    ]


rule figures:
    input:
        unpack(lambda wc: ensembles_of(wc.point)),
        fit=FIT,
        predict=PREDICT,
    output:
        [POINT_DIR + f"/figures/{name}.{ext}" for name in FIGURES for ext in ("png", "pdf")],
        [POINT_DIR + f"/{name}.{ext}" for name in TABLES for ext in ("md", "csv")],
    log:
        LOGS + "/{point}/figures.log",
    benchmark:
        BENCHMARKS + "/{point}/figures.tsv"
    params:
        outdir=POINT_DIR,
    shell:
        "biaxial figures --isotropic {input.isotropic} --shear {input.shear} --fit {input.fit}"
        " --predict {input.predict} --outdir {params.outdir} > {log} 2>&1" + on_failure("figures", seeded=False)


SWEEP_TABLE = RESULTS + "/studies/{study}/sweep.md"


rule sweep_table:
    """One row per point of a study: the parameters that vary, then every fitted value with
    its interval (e.g. 2B against k for a stiffness sweep)."""
    input:
        lambda wc: [FIT.format(point=point) for point in STUDIES[wc.study]],
    output:
        md=SWEEP_TABLE,
        csv=RESULTS + "/studies/{study}/sweep.csv",
    log:
        LOGS + "/studies/{study}/sweep_table.log",
    benchmark:
        BENCHMARKS + "/studies/{study}/sweep_table.tsv"
    wildcard_constraints:
        study="[A-Za-z][A-Za-z0-9_-]*",
    shell:
        "biaxial tables --fits {input} --out {output.md} > {log} 2>&1"
        " || {{ rc=$?; echo 'sweep table failed for study {wildcards.study} (exit '$rc'); log: {log}' >&2;"
        " tail -n 3 {log} >&2; exit $rc; }}"
