"""``python -m train CONFIG``: the command line of a config-driven training run.

The run itself is the library's (:mod:`neurofuzzy.trainer`); this package is its console:
argument parsing, the progress bar, the summary and the exit status. ``train.run`` is
:func:`neurofuzzy.trainer.run`. The names load on first use, so ``python -m train`` in a Python
without the project's packages can say so in one line.
"""

from neurofuzzy._lazy import lazy_names

__all__ = ["run", "RunResult", "build_dataset", "RunConfig", "load_config", "ConfigError", "ConfigTypeError"]

__getattr__, __dir__ = lazy_names(__name__, {name: "neurofuzzy.trainer" for name in __all__}, globals())
