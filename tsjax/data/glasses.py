"""Isotropic media of a mounted thin section, each entry with its source and valid range."""

from __future__ import annotations

from typing import NamedTuple

from ..materials._dispersion import Sellmeier

__all__ = ["GlassEntry", "GLASSES"]


class GlassEntry(NamedTuple):
    n: object
    source: str
    valid_range_nm: tuple[float, float]


GLASSES: dict[str, GlassEntry] = {
    # SCHOTT optical glass data sheet N-BK7: n² − 1 = Σ B_i λ²/(λ² − C_i), λ in µm.
    "N-BK7": GlassEntry(
        n=Sellmeier(a=1.0, b=(1.03961212, 0.231792344, 1.01046945),
                    c=(0.00600069867, 0.0200179144, 103.560653)),
        source="SCHOTT optical glass data sheet, N-BK7 (a typical slide and cover glass)",
        valid_range_nm=(300.0, 2500.0),
    ),
    # Canada balsam, the classic mounting resin: n_D ≈ 1.54 once cured (handbooks give
    # 1.53–1.54); no dispersion data, so a constant.
    "canada_balsam": GlassEntry(
        n=1.54,
        source="W. D. Nesse, Introduction to Optical Mineralogy (4th ed., 2012): "
        "Canada balsam n ≈ 1.54; no dispersion",
        valid_range_nm=(589.3, 589.3),
    ),
}
