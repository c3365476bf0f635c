"""The main job: an FDR file through every stage to the report (``python -m neurofuzzy analyse``).

:mod:`neurofuzzy.pipeline.config` is the typed pipeline config (``configs/pipeline.yaml``);
:mod:`neurofuzzy.pipeline.stages` the stages, each with a typed result, and :func:`analyse`,
the one orchestration that ``analyse``, ``pipeline`` (simulate, then the same) and ``process``
(its first three stages) run.
"""

from neurofuzzy.pipeline.config import PipelineConfig, config_to_dict, load_pipeline_config
from neurofuzzy.pipeline.stages import (
    AnalyseResult,
    Truth,
    analyse,
    analysis_stage,
    coefficients_stage,
    compat_stage,
    models_stage,
    read_stage,
    report_stage,
    windshear_stage,
)

__all__ = [
    "PipelineConfig",
    "load_pipeline_config",
    "config_to_dict",
    "analyse",
    "AnalyseResult",
    "Truth",
    "read_stage",
    "compat_stage",
    "coefficients_stage",
    "models_stage",
    "windshear_stage",
    "analysis_stage",
    "report_stage",
]
