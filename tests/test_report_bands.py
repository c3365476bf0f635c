"""Bands that contain their own estimate: the band of an ensemble is built around its primary model."""

import numpy as np
import pytest

from _analytic import Analytic
from neurofuzzy.analysis.derivatives import derivative
from neurofuzzy.analysis.ensemble import BandConfig, ModelEnsemble


def test_interval_is_widened_to_the_centre_only_where_it_lies_outside():
    samples = np.array([[1.0, 1.0, 1.0], [2.0, 2.0, 2.0], [3.0, 3.0, 3.0]])  # (M=3, B=3)
    plain = BandConfig().interval(samples)
    lower, upper = BandConfig().interval(samples, centre=np.array([0.5, 2.0, 4.0]))
    np.testing.assert_allclose(plain[0], 1.1)
    np.testing.assert_allclose(plain[1], 2.9)
    np.testing.assert_allclose(lower, [0.5, 1.1, 1.1])
    np.testing.assert_allclose(upper, [2.9, 2.9, 4.0])
    lower, upper = BandConfig(kind="sigma", n_sigma=1.0).interval(samples, centre=np.array([5.0, 2.0, 2.0]))
    np.testing.assert_allclose(lower, [1.0, 1.0, 1.0])
    np.testing.assert_allclose(upper, [5.0, 3.0, 3.0])
    with pytest.raises(ValueError, match="centre has shape"):
        BandConfig().interval(samples, centre=np.zeros(2))


def test_a_primary_model_beside_its_refits_lies_inside_its_band():
    """A central slope of 4.1 beside refits of 3.7-4.09 (the FFNN's CNa of issue 13): the band
    reaches 4.1; the refits' own spread is kept on the other side."""
    def model(slope):
        return Analytic(["alpha"], lambda c: slope * c["alpha"], {"alpha": (-0.1, 0.2)})

    ensemble = ModelEnsemble([model(s) for s in (3.70, 3.80, 3.95, 4.09)], central=model(4.10))
    out = derivative(ensemble, {"alpha": [0.0, 0.05]}, "CNa")
    np.testing.assert_allclose(out["estimate"], 4.10, rtol=1e-9)
    np.testing.assert_allclose(out["upper"], 4.10, rtol=1e-9)
    np.testing.assert_allclose(out["lower"], np.quantile([3.70, 3.80, 3.95, 4.09], 0.05), rtol=1e-9)
    assert (out["lower"] <= out["estimate"]).all() and (out["estimate"] <= out["upper"]).all()
