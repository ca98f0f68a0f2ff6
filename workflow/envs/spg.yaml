# The software of every rule, for `snakemake --use-conda`: Python and the
# project itself, whose PyPI dependencies (LAMMPS, MPICH, the analysis stack)
# are pinned in pyproject.toml. The default set-up (`make run`) uses the
# virtual environment that the Makefile creates instead. Either way the
# plugin is built once with `make plugin`.
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - pip:
      - -e ../..
