"""Naming the mineral: a Bayes ranking of the minerals in `tsjax.data.MINERALS` (uniaxial
and isotropic) and `tsjax.data.BIAXIAL_MINERALS` from what the microscope measured —
retardations of grains, a lower bound for high-order white, a birefringence or a
birefringence·thickness product from an interference figure, a mean index, the optic sign,
the 2V.

What each item says is `fitting.identification._evidence`'s (`Evidence`); the
likelihood of each kind of evidence against each mineral, on fixed grids of composition
and orientation, is `fitting.identification._likelihood`'s (its docstring sums them up;
`identify` states them in full).

Grains multiply their likelihoods (a sum of logs), each marginalised on its own; the prior
is uniform over the candidates.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

import numpy as np
from scipy.special import gammaincc, logsumexp

import tsjax
from tsjax.data import BIAXIAL_MINERALS, MINERALS

from ._evidence import Evidence, _as_evidence, _check_sign, _number
from ._likelihood import (
    _birefringence_logl,
    _bound_logl,
    _Item,
    _n_mean_logl,
    _pleochroic_logl,
    _product_logl,
    _retardation_logl,
    _sign_logl,
    _support_chi2,
    _table,
    _tilt_logl,
    _two_e_logl,
    _two_v_logl,
    entry,
)

__all__ = ["Identification", "identify", "bayes_classifier"]

DEFAULT_THICKNESS_UM = (30.0, 3.0)
"""The standard thin section, used where neither the call nor the evidence gives one."""
NO_MATCH_P = 1e-3
"""`Identification.no_good_match` is set when the best mineral's support test gives a
p-value below this."""

# ------------------------------------------------------------------------------------------
# The result


def _sign_label(e):
    if e.optic_class == "isotropic":
        return "iso"
    return "±" if e.sign_varies else e.sign


def _two_v_label(e):
    if e.optic_class == "isotropic":
        return "-"
    if e.optic_class != "biaxial":
        return "0"
    lo, hi = (float(v) for v in e.two_v_handbook_deg)
    return f"{lo:.0f}" if lo == hi else f"{lo:.0f}-{hi:.0f}"


@dataclass(frozen=True)
class Identification:
    """The candidate minerals ranked by posterior probability.

    Attributes:
        ranking: ``[(name, probability), ...]``, best first; the probabilities sum to 1.
        no_good_match: True when even the best mineral cannot explain the evidence: the
            distances from each measurement to the nearest value the mineral can give (any
            orientation, composition in range, thickness at its estimate), in standard
            errors, sum in squares to a χ² whose p-value (with one degree of freedom per
            measurement) is below `NO_MATCH_P` — or a measured optic sign contradicts it.
        p_value: that p-value for the best mineral (1 when every measurement lies within
            its range).
        log_likelihood: ``{name: log-likelihood}`` of the whole evidence.
        evidence: the evidence as read, one `Evidence` per item.
        thickness: how the thickness was set, in words.
        mismatch: why `no_good_match` is set, in words ("" when it is not).
        notes: caveats, in words.
    """

    ranking: list
    no_good_match: bool
    p_value: float
    log_likelihood: dict
    evidence: tuple = ()
    thickness: str = ""
    mismatch: str = ""
    notes: tuple = field(default=())

    @property
    def best(self) -> str:
        """The most probable mineral."""
        return self.ranking[0][0]

    def probability(self, name: str) -> float:
        """The posterior probability of ``name`` (0 if it was not a candidate)."""
        key = name.strip().lower()
        return next((p for n, p in self.ranking if n == key), 0.0)

    def table(self, n: int = 10) -> str:
        """The ``n`` most probable minerals as a text table: probability, the data's
        birefringence range (|n_e − n_o|, or n_γ − n_α for a biaxial mineral), optic sign
        (``iso`` for isotropic, ``±`` where it varies) and acute 2V (degrees; 0 for
        uniaxial minerals)."""
        lines = [f"{'':>3} {'mineral':<16} {'probability':>11}   {'birefringence':<15} "
                 f"sign  2V", "-" * 62]
        for i, (name, p) in enumerate(self.ranking[:n]):
            e = entry(name)
            lo, hi = e.birefringence_bounds()
            rng = f"{lo:.4f}" if lo == hi else f"{lo:.4f}-{hi:.4f}"
            lines.append(f"{i + 1:>3} {name:<16} {p:>11.4g}   {rng:<15} "
                         f"{_sign_label(e):<4}  {_two_v_label(e)}")
        if self.no_good_match:
            lines.append(f"no good match: {self.mismatch}")
        lines += [f"note: {t}" for t in self.notes]
        return "\n".join(lines)

    def __str__(self):
        return self.table()

    def to_dict(self) -> dict:
        """A JSON-ready summary."""
        d = dict(
            ranking=[[n, float(p)] for n, p in self.ranking],
            no_good_match=bool(self.no_good_match), p_value=float(self.p_value),
            log_likelihood={n: (float(v) if math.isfinite(v) else None)
                            for n, v in self.log_likelihood.items()},
            evidence=[e.to_dict() for e in self.evidence], thickness=self.thickness,
            mismatch=self.mismatch, notes=list(self.notes),
        )
        json.dumps(d)  # fail here, not in the caller's serialiser
        return d


# ------------------------------------------------------------------------------------------
# Entry points


def _candidate_name(name):
    """A candidate's key in the data (any case; the biaxial aliases too)."""
    try:
        return tsjax.mineral(name).name
    except ValueError:
        pass
    try:
        return tsjax.biaxial_mineral(name).name
    except ValueError:
        raise ValueError(f"minerals: unknown mineral {name!r}; known: tsjax.minerals() and "
                         "tsjax.biaxial_minerals()") from None


def _candidates(minerals):
    if minerals is None:
        return tuple(n for table in (MINERALS, BIAXIAL_MINERALS)
                     for n, e in table.items() if not e.members)
    if isinstance(minerals, str):
        minerals = [minerals]
    try:
        names = list(minerals)
    except TypeError:
        raise ValueError(f"minerals: expected a list of mineral names, got {minerals!r}") \
            from None
    out = []
    for n in names:
        key = _candidate_name(n)
        if key not in out:
            out.append(key)
    if not out:
        raise ValueError("minerals: the candidate list is empty")
    return tuple(out)


def _thickness(thickness_um):
    if thickness_um is None:
        return None
    if isinstance(thickness_um, tuple | list) and len(thickness_um) == 2:
        d = _number("thickness_um", thickness_um[0], positive=True)
        return d, _number("thickness_um (sigma)", thickness_um[1])
    return _number("thickness_um", thickness_um, positive=True), 0.0


def _optic_angle(name, value, top, what):
    """An optic angle given exact or as ``(value, sigma)``, in [0, ``top``] degrees:
    ``(value, sigma)`` or None."""
    if value is None:
        return None
    if isinstance(value, tuple | list) and len(value) == 2:
        v, s = _number(name, value[0]), _number(f"{name} (sigma)", value[1])
    else:
        v, s = _number(name, value), 0.0
    if v > top:
        raise ValueError(f"{name}: {what} must be in [0, {top:g}], got {v!r}")
    return v, s


def _two_v(two_v_deg):
    return _optic_angle("two_v_deg", two_v_deg, 90.0, "the acute 2V")


def _two_e(two_e_deg):
    return _optic_angle("two_e_deg", two_e_deg, 180.0, "2E")


def identify(*evidence, thickness_um=None, sign=None, two_v_deg=None, two_e_deg=None,
             pleochroic=None, minerals=None) -> Identification:
    """Rank the candidate minerals by their posterior probability given the evidence.

    Arguments:
        *evidence: one or more items, each a fit result (anything with ``.params`` and
            ``.uncertainty`` dicts in API units, and optionally ``.kind``, ``.sign``,
            ``.high_order``, ``.fitted`` — e.g. a `fitting.FitResult`), an `Evidence`, or a
            dict of `Evidence` fields. Several items are several grains of one phase.
        thickness_um: the section's thickness in µm, exact (a number) or
            ``(value, sigma)``; it overrides the evidence's. Else each item's own, else
            the standard section, 30 ± 3 µm (`DEFAULT_THICKNESS_UM`), folded in.
        sign: the optic sign, ``"+"`` or ``"-"``, measured once for the phase.
        two_v_deg: the acute optic angle 2V in degrees (0–90; 0 for a uniaxial figure),
            exact or ``(value, sigma)``, measured once for the phase (an item's own
            ``two_v_deg`` counts too).
        two_e_deg: the apparent optic angle 2E in air in degrees (0–180; sin E = n_β sin
            V), exact or ``(value, sigma)``: what an acute-bisectrix figure measures
            without the mean index (a biaxial fit of an unknown material gives it, and
            its item counts it instead of its 2V).
        pleochroic: True if the phase's grains change colour in plane-polarised light as
            the stage turns (`tsjax.Microscope(analyzer_deg=None)`), False if they keep one
            colour (or are colourless), None (the default) if not looked at.
        minerals: candidate names (case-insensitive); default every species in
            `tsjax.data.MINERALS` (uniaxial and isotropic) and
            `tsjax.data.BIAXIAL_MINERALS` (the group entries ``tourmaline``,
            ``scapolite``, ``melilite``, ``garnet``, ``olivine``, ``plagioclase``,
            ``orthopyroxene``, ``k-feldspar``, ``chlorite`` and ``serpentine`` only when
            named, since their members stand for them).

    Returns:
        an `Identification`.

    The likelihood of mineral m, per item (logs add over items and over kinds of
    measurement in one item):

    - apparent retardation Γ ± σ: ``∫∫∫ N(Γ; d·δ(t; c), σ') sin t dt p(c) dc p(d) dd``,
      with δ(t) = |n_e(t) − n_o|, 1/n_e(t)² = cos²t/n_o² + sin²t/n_e² (exact, not
      δ·sin²t), t ∈ [0°, 90°] the c-axis' angle to the normal (uniform on the sphere:
      density sin t); c the composition, uniform between the ends of the mineral's
      birefringence range (widened by `DATA_TOLERANCE` on each side), n_o moving linearly
      across its range with it and n_e = n_o ± δ by the mineral's sign; d ~ N(d₀, σ_d).
      σ'² = σ² + (1 nm)² (`SIGMA_FLOOR_NM`: exact evidence stays finite). Numerically:
      12 composition nodes × 32 equal-probability segments in cos t, the model uniform
      within each segment and the Gaussian integrated exactly over it (error functions),
      the thickness folded in per segment as an extra variance (σ_d·δ)² — exact for a
      Gaussian thickness at a given orientation and composition. With ``tilt_deg`` known,
      δ is taken at that tilt instead (its uncertainty propagated linearly).
    - lower bound Γ₀ (high-order white): ``P(d·δ(t; c) + ε > Γ₀)``, ε ~ N(0, σ'), the same
      averages.
    - birefringence b ± σ: ``N(b; δ, σ')`` averaged over δ uniform in the (widened) range;
      σ'² = σ² + `BIREFRINGENCE_FLOOR`².
    - birefringence·thickness B ± σ (nm): ``N(B; d·δ, σ')`` averaged over δ and d as above.
    - mean index n̄ ± σ: ``N(n̄; (n_o + n_e)/2, σ')`` averaged over the range of
      (n_o + n_e)/2, σ'² = σ² + (2·`DATA_TOLERANCE`)².
    - optic sign: 1 where it agrees or the mineral's sign varies with composition,
      `SIGN_FLOOR` (0.02) where it contradicts or the mineral is isotropic.
    - acute 2V ± σ (degrees): ``N(2V; v, σ')`` averaged over v uniform in the mineral's
      handbook range of the acute 2V, widened by `TWO_V_TOLERANCE_DEG` (3°) on each side
      within 0–90° (uniaxial minerals: 0–3°); σ'² = σ² + (2°)² (`TWO_V_FLOOR_DEG`);
      isotropic minerals `SIGN_FLOOR` / 90°.
    - 2E ± σ (degrees): the same against the mineral's range of 2 asin(n_β sin V) over its
      2V and n_β ranges (180° where the optic axes do not leave into air), widened by
      `TWO_E_TOLERANCE_DEG` (5°).
    - pleochroism seen (or not): p (or 1 − p), p the chance that a grain of the mineral
      changes colour in plane-polarised light, by the strength of the handbook's
      pleochroism (`PLEOCHROIC_P`: none 0.03, none-to-weak or only in coloured varieties
      0.3, weak 0.6, moderate 0.85, strong 0.9; isotropic minerals 0.03).

    Biaxial minerals enter as the uniaxial ones do, with the apparent birefringence
    δ(k) = n_slow − n_fast of the indicatrix's section normal to the wave normal k (exact:
    the 2 × 2 eigenvalues of the impermeability on that section) in place of the closed
    form: its 32 equal-probability quantiles over 4096 wave normals uniform on the sphere,
    at 12 composition nodes across the birefringence range (n_α and n_β moving linearly
    across their ranges, n_γ = n_α + δ), stand for the orientation segments. A known tilt
    (``tilt_deg``) is a uniaxial optic axis' and leaves biaxial minerals over random
    orientations; their mean index is (n_α + n_γ)/2.

    Isotropic minerals have δ = 0 in every orientation, so a retardation is compared with
    N(Γ; 0, σ'). Grains are independent draws (each marginalised over orientation,
    composition and thickness on its own), which ignores that grains of one section share
    a thickness and usually a composition. The prior is uniform over ``minerals``; the
    posterior is computed with log-sum-exp, so far-off or exact evidence gives no NaN.
    Against the whole database: ~3 ms for one grain, ~30 ms for ten (2-core VM), after a
    one-off ~0.6 s that evaluates the dispersion formulas and builds the grids.
    """
    if not evidence:
        raise ValueError("evidence: give at least one measurement (a fit result, an "
                         "Evidence or a dict of its fields)")
    sign = _check_sign("sign", sign)
    if pleochroic not in (None, True, False):
        raise ValueError(f"pleochroic: must be True, False or None, got {pleochroic!r}")
    names = _candidates(minerals)
    given = _thickness(thickness_um)
    evs = tuple(_as_evidence(e, f"evidence[{i}]") for i, e in enumerate(evidence))

    items, sources = [], set()
    for ev in evs:
        if given is not None:
            d, sd = given
            sources.add("given")
        elif ev.thickness_um is not None:
            d, sd = ev.thickness_um, ev.thickness_sigma_um or 0.0
            sources.add("evidence")
        else:
            d, sd = DEFAULT_THICKNESS_UM
            sources.add("default")
        items.append(_Item(ev, d, sd))
    if given is not None:
        thickness = f"{given[0]:g} ± {given[1]:g} µm (given)"
    elif sources == {"default"}:
        thickness = "{:g} ± {:g} µm (standard section, assumed)".format(*DEFAULT_THICKNESS_UM)
    elif sources == {"evidence"}:
        thickness = "from the evidence"
    else:
        thickness = "from the evidence where given, else {:g} ± {:g} µm".format(
            *DEFAULT_THICKNESS_UM)

    tab = _table(tuple((n, id(entry(n))) for n in names))
    logl = np.zeros(len(names))
    free = [it for it in items if it.ev.retardation_nm is not None and it.ev.tilt_deg is None]
    if free:
        logl += _retardation_logl(free, tab).sum(axis=0)
    bounds = [it for it in items if it.ev.lower_bound_nm is not None]
    if bounds:
        logl += _bound_logl(bounds, tab).sum(axis=0)
    for it in items:
        ev = it.ev
        if ev.retardation_nm is not None and ev.tilt_deg is not None:
            logl += _tilt_logl(it, tab)
        if ev.birefringence is not None:
            logl += _birefringence_logl(ev, tab)
        if ev.birefringence_thickness_nm is not None:
            logl += _product_logl(it, tab)
        if ev.n_mean is not None:
            logl += _n_mean_logl(ev, tab)
    signs = [ev.sign for ev in evs] + [sign]
    for s in signs:
        if s is not None:
            logl += _sign_logl(s, tab)
    def angles(field, given):  # the items' measured angle and the phase's own
        out = [(getattr(ev, field), getattr(ev, field.replace("_deg", "_sigma_deg")))
               for ev in evs if getattr(ev, field) is not None]
        return out + ([given] if given is not None else [])

    two_vs = angles("two_v_deg", _two_v(two_v_deg))
    two_es = angles("two_e_deg", _two_e(two_e_deg))
    for v, s in two_vs:
        logl += _two_v_logl(v, s, tab)
    for v, s in two_es:
        logl += _two_e_logl(v, s, tab)
    if pleochroic is not None:
        logl += _pleochroic_logl(bool(pleochroic), names)

    post = np.exp(logl - logsumexp(logl))
    order = np.argsort(-post, kind="stable")
    b = int(order[0])
    z2, k, contradicted = _support_chi2(items, signs, tab, b, two_vs, two_es)
    p = float(gammaincc(0.5 * k, 0.5 * z2)) if k else 1.0
    best = names[b]
    if contradicted:
        what = ("optic sign" if any(s is not None for s in signs) else
                "2V" if two_vs else "2E")
        mismatch = f"the measured {what} contradicts the best candidate, {best}"
    elif p < NO_MATCH_P:
        mismatch = (f"the evidence lies outside what the best candidate, {best}, can give "
                    f"(p = {p:.2g})")
    else:
        mismatch = ""
    notes = []
    if sign is None and all(ev.sign is None for ev in evs):
        notes.append("no optic sign given: minerals of either sign compete")
    return Identification(
        ranking=[(names[i], float(post[i])) for i in order],
        no_good_match=bool(mismatch),
        p_value=p,
        log_likelihood={n: float(v) for n, v in zip(names, logl, strict=True)},
        evidence=evs,
        thickness=thickness,
        mismatch=mismatch,
        notes=tuple(notes),
    )


def bayes_classifier(retardations_nm, thickness_um, *, sign=None, minerals=None):
    """The posterior of a Bayes classifier that knows the true retardations (nm) of some
    grains and the true thickness (µm): `identify` with exact evidence (σ = 0, so only
    the 1 nm floor `SIGMA_FLOOR_NM` remains) and an exact thickness. The benchmark's
    reference for "true mineral in the top 3"."""
    r = np.atleast_1d(np.asarray(retardations_nm, dtype=float)).ravel()
    evs = [Evidence(retardation_nm=float(x), retardation_sigma_nm=0.0) for x in r]
    return identify(*evs, thickness_um=(thickness_um, 0.0), sign=sign, minerals=minerals)
