# Software of every rule, for `snakemake --sdm conda` (without it the rules use the current
# environment: `make setup` installs the same packages into .venv from requirements/constraints.txt).
channels:
  - conda-forge
  - nodefaults
dependencies:
  - python =3.11
  - cmake >=3.24
  - cxx-compiler
  - make
  - pip
  - pip:
      - -c ../../requirements/constraints.txt
      - -e ../..
