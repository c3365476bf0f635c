"""The pipeline config: one typed section per stage of ``analyse`` (``configs/pipeline.yaml``).

Sections, in the order the stages run:

- ``record``: how the FDR file is read and what the file itself cannot say (mapping, aircraft
  config, runway heading, field elevation, magnetic variation, touchdown time), in the units
  their key names give (deg, ft, s);
- ``compat``: every option of the compatibility check
  (:class:`~neurofuzzy.flight.compat.CompatOptions`, SI units and radians);
- ``coefficients``: :class:`~neurofuzzy.flight.coefficients.CoefficientOptions`;
- ``models``: the 12 coefficient models: the input sets of the paper's Eqs. 1 and 2 named once,
  which coefficient takes which set, and one run template per model kind (the sections of a
  training run config, :mod:`neurofuzzy.trainer.config`, less its data source);
- ``ensembles``: the sizes of the ensembles behind the derivative bands;
- ``analysis``: :class:`~neurofuzzy.analysis.report.AnalysisConfig` (set points, paths, ground
  effect, hysteresis, identifiability: the rule of
  :class:`~neurofuzzy.analysis.ensemble.IdentifiabilityConfig`, with the reconstruction-sensitivity
  check's ``reconstruction_variants`` and ``max_reconstruction_change``, which ``analyse`` runs
  as its ``sensitivity`` stage, and the local-slope check's ``max_local_slope_difference`` and
  ``local_slope_steps``);
- ``windshear``: :class:`~neurofuzzy.analysis.windshear.WindshearConfig`;
- ``threads``: torch's intra-op threads (``null``: chosen per problem from the free cores).

Every section is a dataclass checked by :func:`neurofuzzy.config.from_mapping`: an unknown key or
a wrong type is a :class:`~neurofuzzy.config.ConfigError` naming its key path
(``compat.gate_sigma: expected float, got 'x'``) before any stage runs. The resolved config
(:func:`config_to_dict`) is plain YAML that :func:`load_pipeline_config` reads back to an equal
config, so a run folder's ``config.yaml`` reproduces its run.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal, Union

from neurofuzzy._paths import CONFIG_DIR
from neurofuzzy.analysis.report import AnalysisConfig
from neurofuzzy.analysis.windshear import WindshearConfig
from neurofuzzy.config import ConfigError, apply_overrides, from_mapping, onto_defaults, read_yaml, to_plain
from neurofuzzy.flight.coefficients import CoefficientOptions
from neurofuzzy.flight.compat import CompatOptions
from neurofuzzy.trainer.config import FitConfig, ModelConfig, StructureConfig

__all__ = [
    "DEFAULT_CONFIG",
    "COEFFICIENTS",
    "RecordConfig",
    "ModelRunTemplate",
    "ModelsConfig",
    "EnsemblesConfig",
    "PipelineConfig",
    "load_pipeline_config",
    "config_to_dict",
]

DEFAULT_CONFIG = CONFIG_DIR / "pipeline.yaml"
#: The six aerodynamic coefficients, in the paper's order (longitudinal, then lateral).
COEFFICIENTS = ("Cx", "CN", "Cm", "Cy", "Cl", "Cn")
# The paper's Eq. 1 (longitudinal) and Eq. 2 (lateral-directional) inputs, as processed-table
# columns. Stabilizer and flap are left out by default: the JSBSim 737 has no stabilizer and flies
# the approach at one flap setting (constant columns); h enters as h/b.
_EQ1 = ["alpha", "alpha_dot", "q", "k1", "beta", "de", "mach", "p", "h_b", "hdot"]
_EQ2 = ["alpha", "beta", "phi", "p", "r", "k2", "da", "dr", "mach", "alpha_dot", "beta_dot", "h_b", "hdot"]


@dataclass(frozen=True)
class RecordConfig:
    """Reading the FDR file, and the facts about the flight that the file does not hold.

    ``mapping``: a built-in mapping name (``configs/fdr/<name>.yaml``) or a YAML path; ``None``
    detects the project's own layout. ``aircraft``: an aircraft config name
    (``configs/aircraft/<name>.yaml``) or a YAML path; ``None``: the JSBSim 737. Values given here
    take precedence over the mapping's and the file's own. ``allow_aircraft_mismatch``: process a
    record whose mapping names another aircraft type than the aircraft config (an error
    otherwise).
    """

    mapping: Union[str, None] = None
    aircraft: Union[str, None] = None
    runway_heading_deg: Union[float, None] = None
    field_elevation_ft: Union[float, None] = None
    magnetic_variation_deg: Union[float, None] = None
    touchdown_time_s: Union[float, None] = None
    allow_aircraft_mismatch: bool = False


def _flm_template() -> ModelRunTemplate:
    return ModelRunTemplate(
        model=ModelConfig(kind="flm"),
        structure=StructureConfig(min_gain=1e-3, max_cells=256, max_mfs=4, score="val", ridge=1e-6),
        fit=FitConfig(method="lstsq", ridge=1e-6),
    )


def _ffnn_template() -> ModelRunTemplate:
    return ModelRunTemplate(
        model=ModelConfig(kind="ffnn", hidden=[16, 16], activation="tanh", dtype="float64"),
        structure=StructureConfig(enabled=False),
        fit=FitConfig(method="lbfgs", iterations=300, lr=1.0, patience=30, weight_decay=1e-5,
                      checkpoint_every=100),
    )


@dataclass(frozen=True)
class ModelRunTemplate:
    """The training run of one model kind, shared by the six coefficients: the sections of a run
    config (:mod:`neurofuzzy.trainer.config`) without its data source, inputs and target."""

    model: ModelConfig = field(default_factory=ModelConfig)
    structure: StructureConfig = field(default_factory=StructureConfig)
    fit: FitConfig = field(default_factory=FitConfig)
    seed: int = 0
    split: Literal["blocks", "random"] = "blocks"
    val_fraction: float = 0.2
    n_blocks: int = 5
    tensorboard: bool = True


@dataclass(frozen=True)
class ModelsConfig:
    """The coefficient models: ``input_sets`` name each input list once; ``coefficients`` maps each
    coefficient to the name of its input set; ``kinds`` the model kinds trained for each
    (``flm``, ``ffnn``); ``rows``: the boolean processed-table column selecting the modelled rows
    (``model_row``: airborne, and clear of the spikes and stuck stretches the quality screening
    found)."""

    input_sets: dict[str, list[str]] = field(default_factory=lambda: {"eq1": list(_EQ1), "eq2": list(_EQ2)})
    coefficients: dict[str, str] = field(
        default_factory=lambda: {"Cx": "eq1", "CN": "eq1", "Cm": "eq1", "Cy": "eq2", "Cl": "eq2", "Cn": "eq2"})
    kinds: tuple[Literal["flm", "ffnn"], ...] = ("flm", "ffnn")
    rows: str = "model_row"
    flm: ModelRunTemplate = field(default_factory=_flm_template)
    ffnn: ModelRunTemplate = field(default_factory=_ffnn_template)

    def __post_init__(self):
        unknown = sorted(set(self.coefficients) - set(COEFFICIENTS))
        if unknown:
            raise ValueError(f"coefficients: unknown coefficient(s) {unknown}; expected some of {list(COEFFICIENTS)}")
        for coefficient, name in self.coefficients.items():
            if name not in self.input_sets:
                raise ValueError(f"coefficients.{coefficient}: input set {name!r} is not one of "
                                  f"input_sets {sorted(self.input_sets)}")
        for name, inputs in self.input_sets.items():
            if not inputs or len(set(inputs)) != len(inputs):
                raise ValueError(f"input_sets.{name}: expected distinct input columns, got {inputs!r}")
        for kind in ("flm", "ffnn"):
            if getattr(self, kind).model.kind != kind:
                raise ValueError(f"{kind}.model.kind: the {kind} template must have kind {kind!r}")
        if not self.kinds or len(set(self.kinds)) != len(self.kinds):
            raise ValueError(f"kinds: expected distinct model kinds, got {list(self.kinds)!r}")


@dataclass(frozen=True)
class EnsemblesConfig:
    """Ensemble sizes behind the derivative bands: FLM block-bootstrap refits, FFNN seeds."""

    flm_members: int = 20
    ffnn_members: int = 4

    def __post_init__(self):
        for name in ("flm_members", "ffnn_members"):
            if getattr(self, name) < 2:
                raise ValueError(f"{name}: expected at least 2 members for a band, got {getattr(self, name)}")


@dataclass(frozen=True)
class PipelineConfig:
    """The whole ``analyse`` chain; see the module docstring for the sections."""

    record: RecordConfig = field(default_factory=RecordConfig)
    compat: CompatOptions = field(default_factory=CompatOptions)
    coefficients: CoefficientOptions = field(default_factory=CoefficientOptions)
    models: ModelsConfig = field(default_factory=ModelsConfig)
    ensembles: EnsemblesConfig = field(default_factory=EnsemblesConfig)
    analysis: AnalysisConfig = field(default_factory=AnalysisConfig)
    windshear: WindshearConfig = field(default_factory=WindshearConfig)
    threads: Union[int, None] = None

    def __post_init__(self):
        if self.threads is not None and self.threads < 1:
            raise ValueError(f"threads: expected a positive integer or null, got {self.threads!r}")

    def replace(self, **sections) -> PipelineConfig:
        """A copy with whole sections replaced (``config.replace(record=...)``)."""
        return dataclasses.replace(self, **sections)


def load_pipeline_config(source=None, overrides: list[str] | tuple[str, ...] = ()) -> PipelineConfig:
    """Resolve ``source`` into a checked :class:`PipelineConfig`.

    Args:
        source: a YAML path, a mapping of sections, a :class:`PipelineConfig`, or ``None`` for the
            defaults (``configs/pipeline.yaml`` holds them, written out key by key).
        overrides: ``SECTION.KEY=VALUE`` strings (``--set compat.gate_sigma=4``), applied before
            the check.

    Raises:
        ConfigError: an unknown key, a wrong type or a bad value, naming its key path.
        FileNotFoundError: no such file.
    """
    if isinstance(source, PipelineConfig):
        raw = config_to_dict(source)
    elif source is None:
        raw = {}
    elif isinstance(source, dict):
        raw = source
    elif isinstance(source, (str, Path)):
        raw = read_yaml(source, "pipeline config")
    else:
        raise ConfigError(f"pipeline config: expected a YAML path, a mapping or a PipelineConfig, "
                          f"got {type(source).__name__}")
    # a partial section keeps the defaults of the keys it leaves out (the FFNN template's kind, ...)
    raw = onto_defaults(PipelineConfig(), apply_overrides(raw, list(overrides)))
    return from_mapping(PipelineConfig, raw, "")


def config_to_dict(config: PipelineConfig) -> dict:
    """The resolved config as plain YAML-ready data (every default written out)."""
    return to_plain(config)
