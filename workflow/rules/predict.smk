# The model's prediction of both protocols with the fitted parameters, and its errors.


rule predict:
    input:
        unpack(lambda wc: ensembles_of(wc.point)),
        fit=FIT,
    output:
        nc=PREDICT,
        errors_csv=POINT_DIR + "/predict_errors.csv",
        errors_md=POINT_DIR + "/predict_errors.md",
    log:
        LOGS + "/{point}/predict.log",
    benchmark:
        BENCHMARKS + "/{point}/predict.tsv"
    shell:
        "biaxial predict --fit {input.fit} --isotropic {input.isotropic} --shear {input.shear}"
        " --out {output.nc} > {log} 2>&1" + on_failure("predict", seeded=False)
