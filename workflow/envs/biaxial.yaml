# The software of every rule (snakemake --use-conda): pyproject.toml's dependencies, then the
# package itself from the repository. pip resolves the relative path against the directory of
# the environment file conda reads: this file's for `conda env create -f
# workflow/envs/biaxial.yaml`, and .snakemake/conda/ of the working directory under
# `snakemake --use-conda` (which copies the file there), i.e. the repository when the
# workflow runs from it, as the README's commands do.
channels:
  - conda-forge
  - nodefaults
dependencies:
  - python >=3.10
  - numpy >=1.24
  - numba >=0.59
  - scipy >=1.10
  - xarray >=2023.1
  - netcdf4 >=1.6
  - pyyaml >=6
  - jsonschema >=4
  - matplotlib-base >=3.7
  - pandas >=2
  - snakemake-minimal >=8
  - pip
  - pip:
      - -e ../..
