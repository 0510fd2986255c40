"""The application: experiment files and options, runs and their result
directories, manifests, studies (the claims table, the reproduction, gain
studies) and the sweeps driver with its resumable store.

Everything below (``discwalker.analysis``, ``discwalker.viz`` and the
library layers) is usable without it; the command line (:mod:`discwalker.cli`)
calls it.
"""
