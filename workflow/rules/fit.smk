# The Magnanimo-Luding model parameters of a point from its two ensembles.


rule fit:
    input:
        unpack(lambda wc: ensembles_of(wc.point)),
    output:
        json=FIT,
        csv=POINT_DIR + "/fit.csv",
    log:
        LOGS + "/{point}/fit.log",
    benchmark:
        BENCHMARKS + "/{point}/fit.tsv"
    shell:
        "biaxial fit --isotropic {input.isotropic} --shear {input.shear} --out {output.json}"
        " > {log} 2>&1" + on_failure("fit", seeded=False)
