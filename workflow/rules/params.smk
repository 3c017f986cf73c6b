# Parameter files (each a `--config` file of `biaxial`) and the study manifest.


rule point_params:
    """The full parameter set of a study point, flat dotted keys (a `--config` file)."""
    output:
        PARAMS_FILE,
    log:
        "results/logs/{point}/params.log",
    params:
        values=lambda wc: point_values(wc.point),
    run:
        write_yaml(
            dict(params.values),
            output[0],
            f"# parameters of study point {wildcards.point} (id = hash of this full set)\n",
        )


rule packing_params:
    """The parameters a packing depends on (biaxial.params.preparation_parameters): the
    `--config` file of its preparation; the rest takes its default and is not read."""
    output:
        PACKING_PARAMS,
    log:
        "results/logs/packings/{prep}/params.log",
    params:
        values=lambda wc: preparation_values(wc.prep),
    run:
        write_yaml(
            dict(params.values),
            output[0],
            f"# preparation parameters of packing {wildcards.prep} (id = hash of this set)\n",
        )


rule manifest:
    """Which points each study holds under which names, with its seed set: the index of the
    database and of results/studies/."""
    output:
        MANIFEST,
    log:
        "results/logs/manifest.log",
    params:
        content=manifest_content(),
    run:
        write_yaml(dict(params.content), output[0])
