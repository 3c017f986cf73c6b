# The model's prediction of both protocols with the fitted parameters, and its errors.


rule predict:
    input:
        unpack(lambda wc: ensembles_of(wc.point, wc.seedset)),
        fit=FIT,
    output:
        nc=PREDICT,
        errors_csv="results/points/{point}/{seedset}/predict_errors.csv",
        errors_md="results/points/{point}/{seedset}/predict_errors.md",
    log:
        "results/logs/{point}/{seedset}/predict.log",
    benchmark:
        "results/benchmarks/{point}/{seedset}/predict.tsv"
    conda:
        "../envs/biaxial.yaml"
    shell:
        "biaxial predict --fit {input.fit} --isotropic {input.isotropic} --shear {input.shear}"
        " --out {output.nc} > {log} 2>&1"
        + on_failure("predict", "point {wildcards.point}, {wildcards.seedset}")
