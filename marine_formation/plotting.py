"""Figures equivalent to the paper's Figures 2-10 (matplotlib, the ``[plot]`` extra)."""

from __future__ import annotations

from pathlib import Path

from .extras import require_matplotlib
from .frames import ned_to_body
from .runner import Rollout

__all__ = ["eso_figures", "formation_figures", "require_matplotlib"]


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    import matplotlib.pyplot as plt

    plt.close(fig)
    return path


def _three_panels(plt, t, truth, estimate, legend, ylabels, title, path: Path) -> Path:
    """One panel per DOF: ``truth`` and ``estimate`` ``(n_records, 3)`` against ``t``."""
    fig, axes = plt.subplots(3, 1, figsize=(7, 7), sharex=True)
    for j, (ax, lab) in enumerate(zip(axes, ylabels)):
        ax.plot(t, truth[:, j], label=legend[0])
        ax.plot(t, estimate[:, j], "--", label=legend[1])
        ax.set_ylabel(lab)
    axes[0].legend()
    axes[0].set_title(title)
    axes[-1].set_xlabel("t [s]")
    return _save(fig, path)


def eso_figures(r: Rollout, out: Path) -> list[Path]:
    """Figures 2-5: path, positions vs estimates, velocities vs estimates, K_hat vs K."""
    plt = require_matplotlib()
    est = r.estimates
    paths = []
    fig, ax = plt.subplots(figsize=(5, 5))
    ax.plot(r.eta_ref[:, 0, 1], r.eta_ref[:, 0, 0], "k--", label="desired")
    ax.plot(r.eta[:, 0, 1], r.eta[:, 0, 0], label="vessel")
    ax.set(xlabel="east [m]", ylabel="north [m]", title="Fig. 2: movement of the vessel in the plane")
    ax.legend()
    paths.append(_save(fig, out / "fig02_eso_path.png"))

    paths.append(_three_panels(plt, r.t, r.eta[:, 0], est["eta_hat"][:, 0], ("practical", "estimated"),
                               ["north n [m]", "east e [m]", "heading psi [rad]"],
                               "Fig. 3: practical and estimated positions", out / "fig03_eso_positions.png"))

    nu_hat = ned_to_body(r.eta[..., 2], est["v_hat"])
    paths.append(_three_panels(plt, r.t, r.nu[:, 0], nu_hat[:, 0], ("practical", "estimated (R^T v_hat)"),
                               ["surge u [m/s]", "sway v [m/s]", "yaw rate r [rad/s]"],
                               "Fig. 4: practical and estimated velocities", out / "fig04_eso_velocities.png"))
    paths.append(_three_panels(plt, r.t, r.K_true[:, 0], est["K_hat"][:, 0], ("true K (eq. 12)", "K_hat"),
                               ["K_n [m/s^2]", "K_e [m/s^2]", "K_psi [rad/s^2]"],
                               "Fig. 5: estimated disturbances (extended state)", out / "fig05_eso_disturbance.png"))
    return paths


def formation_figures(r: Rollout, out: Path) -> list[Path]:
    """Figures 6-10: paths in the plane, headings, surge, sway and yaw rate of each vessel."""
    plt = require_matplotlib()
    V = r.eta.shape[1]
    paths = []
    fig, ax = plt.subplots(figsize=(6, 6))
    for i in range(V):
        line, = ax.plot(r.eta[:, i, 1], r.eta[:, i, 0], label=f"vessel {i + 1}")
        ax.plot(r.eta_ref[:, i, 1], r.eta_ref[:, i, 0], "--", color=line.get_color(), lw=0.8)
        ax.plot(r.eta[0, i, 1], r.eta[0, i, 0], "o", color=line.get_color())
    ax.set(xlabel="east [m]", ylabel="north [m]", title="Fig. 6: coordinated trajectory tracking (dashed: slots)")
    ax.legend()
    paths.append(_save(fig, out / "fig06_formation_paths.png"))
    series = [
        ("fig07_headings.png", "Fig. 7: heading of the vessels", "psi [rad]", r.eta[..., 2]),
        ("fig08_surge.png", "Fig. 8: surge velocity", "u [m/s]", r.nu[..., 0]),
        ("fig09_sway.png", "Fig. 9: sway velocity", "v [m/s]", r.nu[..., 1]),
        ("fig10_yaw_rate.png", "Fig. 10: angular velocity", "r [rad/s]", r.nu[..., 2]),
    ]
    for fname, title, ylabel, y in series:
        fig, ax = plt.subplots(figsize=(7, 3.5))
        for i in range(V):
            ax.plot(r.t, y[:, i], label=f"vessel {i + 1}")
        if fname == "fig07_headings.png":
            ax.plot(r.t, r.eta_ref[:, 0, 2], "k--", lw=0.8, label="psi_d")
        ax.set(xlabel="t [s]", ylabel=ylabel, title=title)
        ax.legend()
        paths.append(_save(fig, out / fname))
    return paths
