"""The cases of ``bench/hostile_inputs.py``: hostile and careless input to the ``crawlergrip`` command line.

- :mod:`hostile_cases.common`: a case and its outcome, the scratch-folder
  setups and checks the cases share, and how a case's command is run
  (environment, address-space limit);
- :mod:`hostile_cases.round1`: the cases of issue 13 (design files, objects,
  optimize arguments and outputs, storages, resumable tables, secrets);
- :mod:`hostile_cases.round2`: the cases of issue 27 (concurrent runs,
  workers, inputs overwritten, the model cache, sizes, calibration data,
  Ctrl-C, ``CRAWLERGRIP_JIT``, design constants, messages, the Python API).
"""
