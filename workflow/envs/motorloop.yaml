# Software of every rule, for `snakemake --sdm conda` (rule directive `conda: ENV`, common.smk).
# The pip pins are requirements.txt's, line for line (tests/workflow/test_lint.py checks it):
# one set of versions, whether the workflow runs in this environment or in a virtualenv.
# Snakemake hashes this file, not requirements.txt, so the pins are written out here instead
# of `-r ../../requirements.txt`: a changed pin makes a new environment. The package itself
# (requirements.txt's `-e .`) is not installed here: Snakemake copies this file into
# .snakemake/conda/, where no relative path reaches the checkout; the rules' script imports it
# from the checkout (workflow/scripts/run_step.py).
channels:
  - conda-forge
  - nodefaults
dependencies:
  - python=3.11
  - pip
  - pip:
      - torch==2.13.0
      - numpy==2.4.6
      - scipy==1.17.1
      - pandas==3.1.2
      - xarray==2026.9.0
      - h5netcdf==1.8.3
      - h5py==3.16.0
      - pynwb==4.2.0
      - hdmf==6.2.0
      - nwbinspector==0.7.2
      - scikit-learn==1.9.1
      - threadpoolctl==3.8.0
      - statsmodels==0.15.0
      - nilearn==0.13.1
      - nibabel==5.5.0
      - matplotlib==3.11.2
      - pyyaml==6.0.4
      - jsonschema==4.26.0
      - snakemake==9.27.1
      - snakemake-executor-plugin-slurm==2.8.0
      - snakemake-executor-plugin-slurm-jobstep==0.6.1
      - motornet==0.3.0
      - mujoco==3.11.0
      - myo-sim==0.2.4
      - gymnasium-robotics==1.4.2
      - pettingzoo==1.28.0
      - imageio==2.38.2
      - gymnasium==1.4.0
      - pytest==9.2.0
      - pytest-xdist==3.9.0
      - dsa-metric==2.0.2
      - stable-baselines3==2.9.2
