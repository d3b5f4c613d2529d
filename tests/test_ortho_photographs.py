"""Orthoscopic stacks as cameras give them (issue 13 §7): targets made by another path than
`fit_orthoscopic`'s model (tests/photographs.py: Monte Carlo renders of a slight wedge under
a halogen or LED lamp, a Cauchy-dispersed plate, stage angles off by up to 0.5°, a partial
white balance, a vivid S-curve with a saturation boost, JPEG), and the rich camera's look
against `fitting.degrade`'s.
"""

from __future__ import annotations

import numpy as np
import pytest
from photographs import ORTHO_PLATES, ORTHO_STAGES, orthoscopic_photograph

import fitting
from fitting.core import _engine

pytestmark = pytest.mark.filterwarnings("ignore::tsjax.ValidRangeWarning")

_ACCESSORY = ["gypsum" if p else None for p in ORTHO_PLATES]


def test_the_rich_camera_s_look_is_the_camera_s():
    """Gains before the tone curve, the S-curve and the saturation boost of the fit's rich
    camera are `fitting.degrade`'s camera, step for step (an independent implementation
    in numpy)."""
    rng = np.random.default_rng(0)
    colours = rng.uniform(0.05, 0.8, (64, 3))
    gains, tone, sat = np.array([0.9, 0.7, 1.1]), 0.4, 1.35
    expected = fitting.degrade(colours[:, None, :], gains=gains, s_curve=tone,
                               saturation=sat)[:, 0, :]
    values = {"log_gain_r": np.log(gains[0]), "log_gain_g": np.log(gains[1]),
              "log_gain_b": np.log(gains[2]), "tone": tone, "saturation": sat}
    got, _ = _engine.camera_response(_engine.Prediction(colours), values, None, None,
                                     _engine.Camera("none", background=False))
    # the model's soft clip at 0 shifts a colour c by ~(1e-3)²/4c: 5e-6 at c = 0.05
    atol = 1e-5 + 8 * np.finfo(expected.dtype).eps
    np.testing.assert_allclose(np.asarray(got), expected, atol=atol)


@pytest.mark.parametrize("seed", [0, 2, 3])
def test_photographed_stacks_are_fitted_with_the_rich_camera(seed):
    images, truth = orthoscopic_photograph(seed)
    fit = fitting.fit_orthoscopic(images, stage_deg=ORTHO_STAGES, accessory=_ACCESSORY)
    assert any("rich camera" in n for n in fit.notes), fit.notes
    err = abs(fit.retardation_nm - truth["retardation_nm"])
    assert err <= max(0.03 * truth["retardation_nm"], 3 * fit.uncertainty["retardation_nm"])
    slow = abs((fit.slow_axis_deg - truth["slow_axis_deg"] + 90) % 180 - 90)
    assert slow < 1.0


def test_a_plain_stack_keeps_the_simple_camera():
    images, truth = orthoscopic_photograph(1, nuisances=())
    fit = fitting.fit_orthoscopic(images, stage_deg=ORTHO_STAGES, accessory=_ACCESSORY)
    assert not any("rich camera" in n for n in fit.notes)
    assert "tone" not in fit.params
    err = abs(fit.retardation_nm - truth["retardation_nm"])
    assert err <= max(0.02 * truth["retardation_nm"], 3 * fit.uncertainty["retardation_nm"])


def test_an_ambiguous_order_is_reported_and_covered():
    """Where another order fits as well with another look, the fit says so and its
    uncertainty reaches the alternatives."""
    images, truth = orthoscopic_photograph(7)
    fit = fitting.fit_orthoscopic(images, stage_deg=ORTHO_STAGES, accessory=_ACCESSORY,
                                  camera="rich")
    notes = [n for n in fit.notes if n.startswith("order ambiguous")]
    assert notes, fit.notes
    assert abs(fit.retardation_nm - truth["retardation_nm"]) <= \
        3 * fit.uncertainty["retardation_nm"]


def test_fit_orthoscopic_refuses_an_unknown_camera():
    images, _ = orthoscopic_photograph(0, nuisances=(), shape=(4, 4), rays_per_px=48)
    with pytest.raises(ValueError, match="camera"):
        fitting.fit_orthoscopic(images, stage_deg=ORTHO_STAGES, accessory=_ACCESSORY,
                                camera="vivid")
