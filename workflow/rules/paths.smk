# The model, fitted on isotropic compression and pure shear, on the config's other paths
# (`paths:`): its variants against the ensembles, the least model per path and Phi's verdict.


rule paths:
    input:
        fit=FIT,
        ensembles=lambda wc: [
            ENSEMBLE.format(point=wc.point, seedset=wc.seedset, protocol=p)
            for p in PATHS
        ],
    output:
        errors=report(
            "results/points/{point}/{seedset}/paths/paths_error.csv",
            caption="../report/paths_error.rst",
            category="Paths",
            subcategory="{point} {seedset}",
            labels={"point": "{point}", "seeds": "{seedset}", "table": "errors"},
        ),
        tables=[
            f"results/points/{{point}}/{{seedset}}/paths/{name}.{ext}"
            for name, ext in (
                ("paths_error", "md"),
                ("least_model", "csv"),
                ("least_model", "md"),
                ("phi_verdict", "csv"),
                ("phi_verdict", "md"),
            )
        ],
        figures=[
            report(
                f"results/points/{{point}}/{{seedset}}/paths/figures/paths_{p}.png",
                caption="../report/paths_figure.rst",
                category="Paths",
                subcategory="{point} {seedset}",
                labels={"point": "{point}", "seeds": "{seedset}", "path": p},
            )
            for p in PATHS
        ],
        pdfs=[
            f"results/points/{{point}}/{{seedset}}/paths/figures/paths_{p}.pdf"
            for p in PATHS
        ],
    log:
        "results/logs/{point}/{seedset}/paths.log",
    benchmark:
        "results/benchmarks/{point}/{seedset}/paths.tsv"
    conda:
        "../envs/biaxial.yaml"
    params:
        ensembles=lambda wc, input: " ".join(f"--ensemble {e}" for e in input.ensembles),
        outdir=lambda wc, output: os.path.dirname(output.errors),
    shell:
        "biaxial paths --fit {input.fit} {params.ensembles} --outdir {params.outdir}"
        " > {log} 2>&1"
        + on_failure("paths", "point {wildcards.point}, {wildcards.seedset}")
