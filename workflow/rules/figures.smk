# The paper's figures 3-7 and tables 1-2 for one point and seed set (in the report too).


rule figures:
    input:
        unpack(lambda wc: ensembles_of(wc.point, wc.seedset)),
        fit=FIT,
        predict=PREDICT,
    output:
        fig3_png=report(
            "results/points/{point}/{seedset}/figures/fig3_isotropic.png",
            caption="../report/fig3_isotropic.rst",
            category="Figures",
            subcategory="{point} {seedset}",
            labels={"point": "{point}", "seeds": "{seedset}", "figure": "Fig. 3"},
        ),
        fig3_pdf="results/points/{point}/{seedset}/figures/fig3_isotropic.pdf",
        fig4_png=report(
            "results/points/{point}/{seedset}/figures/fig4_shear.png",
            caption="../report/fig4_shear.rst",
            category="Figures",
            subcategory="{point} {seedset}",
            labels={"point": "{point}", "seeds": "{seedset}", "figure": "Fig. 4"},
        ),
        fig4_pdf="results/points/{point}/{seedset}/figures/fig4_shear.pdf",
        fig5_png=report(
            "results/points/{point}/{seedset}/figures/fig5_shear_zoom.png",
            caption="../report/fig5_shear_zoom.rst",
            category="Figures",
            subcategory="{point} {seedset}",
            labels={"point": "{point}", "seeds": "{seedset}", "figure": "Fig. 5"},
        ),
        fig5_pdf="results/points/{point}/{seedset}/figures/fig5_shear_zoom.pdf",
        fig6_png=report(
            "results/points/{point}/{seedset}/figures/fig6_anisotropy.png",
            caption="../report/fig6_anisotropy.rst",
            category="Figures",
            subcategory="{point} {seedset}",
            labels={"point": "{point}", "seeds": "{seedset}", "figure": "Fig. 6"},
        ),
        fig6_pdf="results/points/{point}/{seedset}/figures/fig6_anisotropy.pdf",
        fig7_png=report(
            "results/points/{point}/{seedset}/figures/fig7_model.png",
            caption="../report/fig7_model.rst",
            category="Figures",
            subcategory="{point} {seedset}",
            labels={"point": "{point}", "seeds": "{seedset}", "figure": "Fig. 7"},
        ),
        fig7_pdf="results/points/{point}/{seedset}/figures/fig7_model.pdf",
        table1_md="results/points/{point}/{seedset}/table1.md",
        table1_csv=report(
            "results/points/{point}/{seedset}/table1.csv",
            caption="../report/table1.rst",
            category="Tables",
            subcategory="{point} {seedset}",
            labels={"point": "{point}", "seeds": "{seedset}", "table": "Table 1"},
        ),
        table2_md="results/points/{point}/{seedset}/table2.md",
        table2_csv=report(
            "results/points/{point}/{seedset}/table2.csv",
            caption="../report/table2.rst",
            category="Tables",
            subcategory="{point} {seedset}",
            labels={"point": "{point}", "seeds": "{seedset}", "table": "Table 2"},
        ),
    log:
        "results/logs/{point}/{seedset}/figures.log",
    benchmark:
        "results/benchmarks/{point}/{seedset}/figures.tsv"
    conda:
        "../envs/biaxial.yaml"
    params:
        outdir=lambda wc, output: os.path.dirname(output.table1_md),
    shell:
        "biaxial figures --isotropic {input.isotropic} --shear {input.shear} --fit {input.fit}"
        " --predict {input.predict} --outdir {params.outdir} > {log} 2>&1"
        + on_failure("figures", "point {wildcards.point}, {wildcards.seedset}")
