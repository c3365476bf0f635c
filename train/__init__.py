"""``python -m train CONFIG``: the command line of a config-driven training run.

The run itself is the library's (:mod:`neurofuzzy.trainer`); this package is its console:
argument parsing, the progress bar, the summary and the exit status. ``train.run`` is
:func:`neurofuzzy.trainer.run`.
"""

from neurofuzzy.trainer import ConfigError, ConfigTypeError, RunConfig, RunResult, build_dataset, load_config, run

__all__ = ["run", "RunResult", "build_dataset", "RunConfig", "load_config", "ConfigError", "ConfigTypeError"]
