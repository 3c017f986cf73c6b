# The Magnanimo-Luding model parameters of a point and seed set from its two ensembles, and
# the linear-response entries from its moduli ensemble where its study runs moduli, and the
# mirrored shear pooled with the shear where its fit options ask for both directions.


rule fit:
    input:
        unpack(
            lambda wc: {
                **ensembles_of(wc.point, wc.seedset),
                **own_ensembles(wc.point, wc.seedset),
            }
        ),
    output:
        json=FIT,
        csv="results/points/{point}/{seedset}/fit.csv",
    log:
        "results/logs/{point}/{seedset}/fit.log",
    benchmark:
        "results/benchmarks/{point}/{seedset}/fit.tsv"
    conda:
        "../envs/biaxial.yaml"
    params:
        options=fit_rule_options,
    shell:
        "biaxial fit --isotropic {input.isotropic} --shear {input.shear} --out {output.json}"
        " {params.options} > {log} 2>&1"
        + on_failure("fit", "point {wildcards.point}, {wildcards.seedset}")
