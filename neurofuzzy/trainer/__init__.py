"""Config-driven training of one model: the run config schema, the run, its TensorBoard events.

:func:`run` takes a run config (YAML path, mapping or :class:`RunConfig`; schema in
:mod:`neurofuzzy.trainer.config`), trains what it says and writes a run folder
(:mod:`neurofuzzy.trainer.runner`). ``python -m train CONFIG`` is its command line; the
pipeline's 12 coefficient models go through the same :func:`run`.
"""

from neurofuzzy.trainer.config import ConfigError, ConfigTypeError, RunConfig, load_config
from neurofuzzy.trainer.runner import RunInterrupted, RunResult, build_dataset, run

__all__ = ["run", "RunResult", "RunInterrupted", "build_dataset", "RunConfig", "load_config",
           "ConfigError", "ConfigTypeError"]
