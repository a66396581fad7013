"""Controller gains of the paper's ESO + DSC, and the project's working presets.

The paper prints beta = (30, 15, 5), alpha = 0.25, delta = 0.1,
Lambda1 = diag(0.05), T = diag(0.1), K_D = 1e4 diag(6.5). How each value is
read, and why the default departs from the printed ``K_D``, is measured in
``docs/reproduction.md``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from .. import _checks

FAL_VARIANTS = ("continuous", "paper")
ESO_INTEGRATORS = ("imex", "euler")


def _triple(owner: str, name: str, value, positive: bool = True, low: float = 0.0) -> tuple[float, float, float]:
    """One number (broadcast) or three, finite and ``> low`` (``positive``) or ``>= low``."""
    return tuple(float(x) for x in _checks.vector(f"{owner}.{name}", value, 3, low, strict=positive))


@dataclass(frozen=True)
class ESOGains:
    """Extended state observer (eqs. 13-14), per DOF.

    ``beta``: (beta1, beta2, beta3). ``alpha``: exponent of fal_1, fal_2, fal_3
    (one number for all, as the paper; Han's per-channel choice is (1, 0.5, 0.25)).
    ``delta``: width of fal's linear zone. ``fal``: ``"continuous"`` (Han's,
    ``z / delta^(1 - alpha)`` inside) or ``"paper"`` (the printed ``z / delta^(alpha - 1)``,
    discontinuous at ``|z| = delta``). ``integrator``: ``"imex"`` (the stiff output
    injection implicit, the rest explicit; stable at any step) or ``"euler"``.
    """

    beta: tuple[float, float, float] = (30.0, 15.0, 5.0)
    alpha: tuple[float, float, float] = (0.25, 0.25, 0.25)
    delta: float = 0.1
    fal: str = "continuous"
    integrator: str = "imex"

    def __post_init__(self):
        object.__setattr__(self, "beta", _triple("ESOGains", "beta", self.beta, positive=False))
        alpha = _triple("ESOGains", "alpha", self.alpha)
        if max(alpha) > 1:
            raise ValueError(f"ESOGains.alpha must lie in (0, 1], got {self.alpha!r}")
        object.__setattr__(self, "alpha", alpha)
        object.__setattr__(self, "delta", _checks.positive("ESOGains.delta", self.delta))
        _checks.choice("ESOGains.fal", self.fal, FAL_VARIANTS)
        _checks.choice("ESOGains.integrator", self.integrator, ESO_INTEGRATORS)


@dataclass(frozen=True)
class DSCGains:
    """Dynamic surface control (eqs. 18-27), diagonal gains per DOF.

    ``Lambda1`` [1/s]: first surface. ``T`` [s]: filter time constants.
    ``K_D`` [1/s]: second-surface gain, an acceleration gain (it multiplies
    ``S2`` inside ``u``, which ``M_n`` turns into force).
    """

    Lambda1: tuple[float, float, float] = (0.05, 0.05, 0.05)
    T: tuple[float, float, float] = (0.1, 0.1, 0.1)
    K_D: tuple[float, float, float] = (0.5, 0.5, 0.5)

    def __post_init__(self):
        for name in ("Lambda1", "T", "K_D"):
            object.__setattr__(self, name, _triple("DSCGains", name, getattr(self, name)))


@dataclass(frozen=True)
class ESODSCGains:
    eso: ESOGains = ESOGains()
    dsc: DSCGains = DSCGains()

    def replace(self, **changes) -> "ESODSCGains":
        eso = {k: v for k, v in changes.items() if k in ESOGains.__dataclass_fields__}
        dsc = {k: v for k, v in changes.items() if k in DSCGains.__dataclass_fields__}
        unknown = set(changes) - set(eso) - set(dsc)
        if unknown:
            raise ValueError(f"unknown gain(s) {sorted(unknown)}; ESO: {list(ESOGains.__dataclass_fields__)}, "
                             f"DSC: {list(DSCGains.__dataclass_fields__)}")
        return ESODSCGains(replace(self.eso, **eso), replace(self.dsc, **dsc))


#: The printed values, K_D read as an acceleration gain 6.5e4 1/s (diverges; see docs/reproduction.md).
PAPER_GAINS = ESODSCGains(ESOGains(), DSCGains(K_D=(6.5e4, 6.5e4, 6.5e4)))

#: The project's default: the printed observer, Lambda1 and T, with K_D = 0.5 1/s.
DEFAULT_GAINS = ESODSCGains()

#: The robust tuning (docs/tuning.md, ``experiments/scripts/tune_robust.py``): the ESO linear (alpha = 1) with a triple
#: pole at -0.15 rad/s (beta = 3w, 3w^2, w^3), Lambda1 = 0.07 1/s, T = 3 s, K_D = 0.07 1/s; used by
#: ``ESODSCRobust`` with the sample-aware observer.
ROBUST_OMEGA = 0.15
ROBUST_GAINS = ESODSCGains(
    ESOGains(beta=(3 * ROBUST_OMEGA, 3 * ROBUST_OMEGA ** 2, ROBUST_OMEGA ** 3), alpha=(1.0, 1.0, 1.0)),
    DSCGains(Lambda1=(0.07, 0.07, 0.07), T=(3.0, 3.0, 3.0), K_D=(0.07, 0.07, 0.07)))

GAIN_PRESETS = {"paper": PAPER_GAINS, "default": DEFAULT_GAINS, "robust": ROBUST_GAINS}


def froude_scaled(gains: ESODSCGains, froude_scale: float) -> ESODSCGains:
    """A full-scale design's gains for a 1:``froude_scale`` model ship. Under Froude similarity times scale with
    ``1 / sqrt(lambda)``, so a rate of ``1/s^k`` with ``lambda^(k/2)``: the linear observer's ``beta_k``
    (``1/s^k``) by ``lambda^(k/2)``, ``Lambda1`` and ``K_D`` (1/s) by ``sqrt(lambda)``, ``T`` (s) by
    ``1 / sqrt(lambda)``; the closed loop's poles move with the model's time scale, and every error in metres
    scales with ``1 / lambda`` (issue 41: CyberShip II under the full-scale robust gains lost the formation,
    23.9 m full-scale equivalent against the supply vessel's 0.13 m).

    Only for a linear observer (``alpha = 1``): ``fal``'s linear zone ``delta`` is a length on surge and sway and
    an angle on yaw, so one ``delta`` cannot scale for all three channels."""
    lam = _checks.positive("froude_scale", froude_scale)
    if lam == 1.0:
        return gains
    if any(a != 1.0 for a in gains.eso.alpha):
        raise ValueError(f"froude_scaled needs a linear observer (alpha = 1), got alpha = {gains.eso.alpha}")
    r = lam ** 0.5
    beta = tuple(b * r ** (k + 1) for k, b in enumerate(gains.eso.beta))
    dsc = gains.dsc
    return ESODSCGains(replace(gains.eso, beta=beta), DSCGains(Lambda1=tuple(x * r for x in dsc.Lambda1),
                                                            T=tuple(x / r for x in dsc.T),
                                                            K_D=tuple(x * r for x in dsc.K_D)))


def get_gains(spec) -> ESODSCGains:
    if isinstance(spec, ESODSCGains):
        return spec
    if not isinstance(spec, str) or spec not in GAIN_PRESETS:
        raise ValueError(f"expert_gains must be one of {sorted(GAIN_PRESETS)} or an ESODSCGains, got {spec!r}")
    return GAIN_PRESETS[spec]
