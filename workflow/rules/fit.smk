# The Magnanimo-Luding model parameters of a point from its two ensembles.


def fit_options(settings):
    """The config's `fit:` mapping as `biaxial fit` options (changing them reruns the fits)."""
    options = []
    for key, value in sorted(settings.items()):
        values = value if isinstance(value, list) else [value]
        options.append(f"--{key.replace('_', '-')} " + " ".join(str(v) for v in values))
    return " ".join(options)


rule fit:
    input:
        unpack(lambda wc: ensembles_of(wc.point)),
    output:
        json=FIT,
        csv=POINT_DIR + "/fit.csv",
    params:
        options=fit_options(config.get("fit", {})),
    log:
        LOGS + "/{point}/fit.log",
    benchmark:
        BENCHMARKS + "/{point}/fit.tsv"
    shell:
        "biaxial fit --isotropic {input.isotropic} --shear {input.shear} --out {output.json}"
        " {params.options}"
        " > {log} 2>&1" + on_failure("fit", seeded=False)
