"""Figures in the manner of the paper's Figs 6-10 (matplotlib, written as PNG)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..params import Stroke
from ..results import atomic_path  # noqa: E402
from ..sim.scenario_config import Scenario

if TYPE_CHECKING:
    import xarray as xr


def _save(fig, path: Path, tight: bool = True) -> Path:
    """``tight`` crops the margins, at the cost of drawing the figure twice."""
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120, bbox_inches="tight" if tight else None, format="png")
    plt.close(fig)
    return path


def _phase(h: xr.Dataset) -> np.ndarray:
    """t / T of each sample of a one-cycle history."""
    return np.arange(h.sizes["t"]) / h.sizes["t"]


def stroke_figure(histories: list[tuple[str, xr.Dataset]], title: str, path: Path, normal_tangential: bool = False):
    """Fig 6 (one history, with normal/tangential) or Figs 7-8 (several, labelled)."""
    panels = 3
    fig, axes = plt.subplots(panels, 1, figsize=(7, 8.5), sharex=True)
    for label, h in histories:
        axes[0].plot(_phase(h), h.psi, label=f"psi {label}".strip())
    h0 = histories[0][1]
    phase0 = _phase(h0)
    axes[0].plot(phase0, h0.phi, "k--", label="phi (stroke)")
    axes[0].set_ylabel("angle [deg]")
    axes[0].legend(fontsize=8, ncol=2)
    if normal_tangential:
        axes[1].plot(phase0, h0.F_N, label="F_N")
        axes[1].plot(phase0, h0.F_Tn, label="F_Tn")
        axes[1].set_ylabel("force / weight")
        axes[1].legend(fontsize=8)
        axes[2].plot(phase0, h0.F_L, label=f"F_L (mean {float(h0.F_L.mean()):.4f})")
        axes[2].plot(phase0, h0.F_T, label=f"F_T (mean {float(h0.F_T.mean()):.2e})")
        axes[2].set_ylabel("force / weight")
        axes[2].legend(fontsize=8)
    else:
        for label, h in histories:
            phase = _phase(h)
            axes[1].plot(phase, h.F_L, label=f"{label}: mean {float(h.F_L.mean()):.3f}")
            axes[2].plot(phase, h.F_T, label=f"{label}: mean {float(h.F_T.mean()):+.3f}")
        axes[1].set_ylabel("lift / weight")
        axes[2].set_ylabel("thrust / weight")
        axes[1].legend(fontsize=8)
        axes[2].legend(fontsize=8)
    for ax, letter in zip(axes, "abc"):
        ax.grid(alpha=0.3)
        ax.set_title(f"({letter})", loc="left", fontsize=9)
    axes[-1].set_xlabel("stroke phase t / T")
    fig.suptitle(title, fontsize=10)
    return _save(fig, path)


def forcemap_figures(ds: xr.Dataset, out_dir: Path, k_star: float = 1.4e-3) -> list[Path]:
    """Fig 9 (maps of mean lift and thrust over psi_0 and k_rot) and Fig 10 (cross-sections)."""
    out_dir = Path(out_dir)
    k, p = ds.k_rot.values, ds.psi0.values
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.4), layout="constrained")
    for ax, name, cmap in zip(axes, ("mean_lift_per_weight", "mean_thrust_per_weight"), ("viridis", "RdBu_r")):
        z = ds[name].values
        lim = np.nanmax(np.abs(z)) if cmap == "RdBu_r" else None
        mesh = ax.pcolormesh(p, k, z, shading="auto", cmap=cmap,
                             vmin=-lim if lim else None, vmax=lim)
        ax.contour(p, k, z, levels=[0.5] if name.startswith("mean_lift") else [0.0], colors="k", linewidths=0.8)
        ax.set_yscale("log")
        ax.set_xlabel("set point psi_0 [deg]")
        ax.set_ylabel("stiffness k_rot [N m/rad]")
        fig.colorbar(mesh, ax=ax, label=f"{name.split('_')[1]} per wing / body weight")
    axes[0].set_title("(a) average lift (black: 0.5, hover with two wings)", fontsize=9, loc="left")
    axes[1].set_title("(b) average thrust", fontsize=9, loc="left")
    paths = [_save(fig, out_dir / "fig09_forcemap.png")]

    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    at0 = ds.sel(psi0=0.0, method="nearest")
    axes[0].semilogx(k, at0.mean_lift_per_weight, label="lift")
    axes[0].semilogx(k, at0.mean_thrust_per_weight, label="thrust")
    axes[0].axvline(k_star, color="gray", ls=":", label=f"k* = {k_star:g}")
    axes[0].set_xlabel("k_rot [N m/rad]")
    axes[0].set_title(f"(a) psi_0 = {float(at0.psi0):g} deg", fontsize=9, loc="left")
    atk = ds.sel(k_rot=k_star, method="nearest")
    axes[1].plot(p, atk.mean_lift_per_weight, label="lift")
    axes[1].plot(p, atk.mean_thrust_per_weight, label="thrust")
    axes[1].set_xlabel("psi_0 [deg]")
    axes[1].set_title(f"(b) k_rot = {float(atk.k_rot):.3g} N m/rad", fontsize=9, loc="left")
    for ax in axes:
        ax.set_ylabel("force per wing / body weight")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    paths.append(_save(fig, out_dir / "fig10_sections.png"))
    return paths


PAPER_FIGURES = {"hover-takeoff": "Fig 13", "pitch-tracking": "Fig 14", "target-seek": "Figs 15-16",
                 "perturbation": "Fig 17"}


def flight_title(scenario: dict, controller: str = "mahjoubi2012", stroke: dict | None = None) -> str:
    """What was flown: the experiment, its target or impulse, the noise and seed, a controller other
    than the paper's and a stroke other than its sinusoid (``stroke``: the parameters' section); the
    paper's figure only when all of it is the paper's own."""
    name = scenario["name"]
    parts = [name]
    if name in ("hover-takeoff", "target-seek"):
        parts[0] += " to ({:g}, {:g}, {:g}) m".format(*scenario["target_m"])
    if name == "perturbation":
        parts.append(f"impulse {np.linalg.norm(scenario['impulse_force_N']):.3g} N, "
                     f"{np.linalg.norm(scenario['impulse_torque_Nm']):.3g} N m at {scenario['event_time_s']:g} s")
    noisy = scenario["noise_pos_mm"] or scenario["noise_ang_deg"]
    parts.append(f"noise {scenario['noise_pos_mm']:g} mm / {scenario['noise_ang_deg']:g} deg, seed {scenario['seed']}"
                 if noisy else "no noise")
    if controller != "mahjoubi2012":
        parts.append(f"controller {controller}")
    shaped = stroke is not None and not Stroke(**stroke).sinusoidal
    if shaped:
        parts.append(f"stroke split {stroke['split_cycle']:g}" + "".join(
            f", {name} {stroke[key]:+g}" for name, key in (("amplitude offset", "amplitude_offset_deg"),
                                                          ("split offset", "split_offset")) if stroke[key]))
    paper = Scenario(name=name, duration_s=scenario["duration_s"]).model_dump(mode="json")
    same = all(paper[k] == scenario[k] for k in paper if k != "seed" or noisy) and controller == "mahjoubi2012" and not shaped
    return ", ".join(parts) + (f" (as {PAPER_FIGURES[name]})" if same else "")


def stroke_map_figure(ds, path: Path) -> Path:
    """Mean lift, thrust and stroke power of one wing over (split cycle, amplitude)."""
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.2), layout="constrained")
    for ax, name, label, cmap in zip(axes, ("mean_lift_per_weight", "mean_thrust_per_weight", "mean_stroke_power_per_weight"),
                                     ("mean lift [weights]", "mean thrust [weights]", "mean stroke power [W/N]"),
                                     ("viridis", "RdBu_r", "magma")):
        z = ds[name].values
        lim = np.nanmax(np.abs(z)) if cmap == "RdBu_r" else None
        mesh = ax.pcolormesh(ds.amplitude.values, ds.split.values, z, shading="auto", cmap=cmap,
                             vmin=-lim if lim else None, vmax=lim)
        ax.contour(ds.amplitude.values, ds.split.values, ds.mean_lift_per_weight.values, levels=[0.5], colors="w",
                   linewidths=1.0)
        fig.colorbar(mesh, ax=ax, label=label)
        ax.set_xlabel("stroke amplitude [deg]")
        ax.set_ylabel("split cycle (downstroke fraction)")
    fig.suptitle(f"One wing, joint fixed at k_rot = {ds.attrs['k_rot']:.3g} N m/rad, psi_0 = 0: "
                 "the split-cycle stroke map (white: half the weight)")
    return _save(fig, path, tight=False)


def flight_figure(ds: xr.Dataset, path: Path | None, title: str | None = None):
    """The eight panels (a-h) of the paper's Figs 13-17 from a trajectory.nc dataset (or a
    :class:`wingbeat.sim.scenarios.Trajectory`: anything with ``ds[name]`` and ``ds.attrs``).

    Written as PNG to ``path`` (returned); with no path, the open matplotlib Figure is returned."""
    import json

    scenario = json.loads(ds.attrs["scenario"])["name"]
    t, pos, tgt, ang, beta, k_rot, psi0, pitch_ref = (np.asarray(ds[name]) for name in (
        "time", "position", "target", "angles_deg", "beta_deg", "k_rot", "psi0_deg", "pitch_ref_deg"))
    n = int(ds.attrs.get("samples_per_stroke", 1))

    def stroke_mean(x):  # the body shakes at the wing beat: lines are means over one stroke
        x = np.pad(np.asarray(x, float), (n // 2, n - 1 - n // 2), mode="edge")
        return np.convolve(x, np.ones(n) / n, mode="valid")

    fig, ax = plt.subplots(4, 2, figsize=(11, 11), sharex=True)
    ax = ax.ravel()
    for i, (name, style) in enumerate((("X", "C0"), ("Y", "C1"))):
        ax[0].plot(t, stroke_mean(pos[:, i]), style, label=name)
        ax[0].plot(t, tgt[:, i], style + "--", lw=0.8)
    ax[0].set_ylabel("a  X, Y [m]")
    ax[1].plot(t, stroke_mean(pos[:, 2]), "C2", label="Z")
    ax[1].plot(t, tgt[:, 2], "C2--", lw=0.8, label="reference")
    ax[1].set_ylabel("b  Z [m]")

    ax[2].plot(t, ang[:, 1], "C0", lw=0.5, alpha=0.35)
    ax[2].plot(t, stroke_mean(ang[:, 1]), "C0", label="pitch (stroke mean)")
    ax[2].plot(t, pitch_ref, "k--", lw=0.8, label="pitch reference")
    if scenario in ("target-seek", "perturbation"):  # Figs 15-17: c pitch and roll, d yaw
        ax[2].plot(t, stroke_mean(ang[:, 0]), "C3", label="roll")
        ax[3].plot(t, ang[:, 2], "C1", label="yaw")
        ax[2].set_ylabel("c  pitch, roll [deg]")
        ax[3].set_ylabel("d  yaw [deg]")
    else:  # Figs 13-14: c pitch, d yaw and roll
        ax[3].plot(t, ang[:, 2], "C1", label="yaw")
        ax[3].plot(t, stroke_mean(ang[:, 0]), "C3", label="roll")
        ax[2].set_ylabel("c  pitch [deg]")
        ax[3].set_ylabel("d  yaw, roll [deg]")
    ax[4].plot(t, beta, "C4")
    ax[4].set_ylabel("e  stroke bias beta [deg]")
    if "amplitude_deg" in ds:  # the split-cycle vehicle: its joints are fixed, its strokes change shape
        amplitude, split = np.asarray(ds["amplitude_deg"]), np.asarray(ds["split"])
        ax[5].plot(t, amplitude[:, 0], "C0", label="left")
        ax[5].plot(t, amplitude[:, 1], "C1--", label="right")
        ax[5].set_ylabel("f  stroke amplitude [deg]")
        ax[6].plot(t, split[:, 0], "C0")
        ax[6].set_ylabel("g  split cycle left [1]")
        ax[7].plot(t, split[:, 1], "C1")
        ax[7].set_ylabel("h  split cycle right [1]")
    else:
        ax[5].plot(t, k_rot[:, 0] * 1e3, "C0", label="left")
        ax[5].plot(t, k_rot[:, 1] * 1e3, "C1--", label="right")
        ax[5].set_ylabel("f  k_rot [1e-3 N m/rad]")
        ax[6].plot(t, psi0[:, 0], "C0")
        ax[6].set_ylabel("g  psi_0 left [deg]")
        ax[7].plot(t, psi0[:, 1], "C1")
        ax[7].set_ylabel("h  psi_0 right [deg]")
    for a in ax:
        a.grid(alpha=0.3)
        if a.get_legend_handles_labels()[0]:
            a.legend(fontsize=8, loc="best")
    for a in ax[6:]:
        a.set_xlabel("time [s]")
    stroke = json.loads(ds.attrs["parameters"])["stroke"] if "parameters" in ds.attrs else None
    fig.suptitle(title or flight_title(json.loads(ds.attrs["scenario"]), ds.attrs.get("controller", "mahjoubi2012"), stroke))
    # fixed margins: tight_layout and a tight bounding box would draw the figure three times (0.5 s)
    fig.subplots_adjust(left=0.07, right=0.985, bottom=0.05, top=0.95, wspace=0.2, hspace=0.1)
    return fig if path is None else _save(fig, path, tight=False)


def study_figure(ds: xr.Dataset, summary: dict, kind: str, path: Path) -> Path:
    """success.png: success rate over the noise grid, over wind level and direction, or recovery rate
    and time over impulse size."""
    if kind == "wind":
        fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
        for key, ax, what in (("success", axes[0], "arrived within 5 cm by the end"),
                              ("held", axes[1], "held within 5 cm throughout")):
            for heading in sorted({p["direction_deg"] for p in summary["pairs"]}):
                rows = [p for p in summary["pairs"] if p["direction_deg"] == heading]
                level = np.array([p["wind_m_s"] for p in rows])
                rate = np.array([p[f"{key}_rate"] for p in rows])
                ci = np.array([p[f"{key}_ci95"] for p in rows])
                # one run per cell (nothing random): its interval says nothing, so none is drawn
                yerr = [rate - ci[:, 0], ci[:, 1] - rate] if summary["runs"] > 1 else None
                ax.errorbar(level, rate, yerr=yerr, fmt="o-", capsize=3, label=f"towards {heading:g} deg", alpha=0.8)
            ax.set_xlabel(f"{summary['disturbance']} {'peak' if summary['disturbance'] == 'gust' else 'intensity'} [m/s]")
            ax.set_title(what, fontsize=10)
            ax.set_ylim(-0.05, 1.05)
            ax.grid(alpha=0.3)
        axes[0].set_ylabel("rate" + (" (95 % Wilson interval)" if summary["runs"] > 1 else ""))
        axes[1].legend(fontsize=8)
        fig.suptitle(f"{summary['scenario']} in wind: {summary['runs']} runs per cell", fontsize=10)
    elif kind == "noise":
        pos = sorted({p["noise_pos_mm"] for p in summary["pairs"]})
        ang = sorted({p["noise_ang_deg"] for p in summary["pairs"]})
        grid = np.full((len(ang), len(pos)), np.nan)
        for p in summary["pairs"]:
            grid[ang.index(p["noise_ang_deg"]), pos.index(p["noise_pos_mm"])] = p["success_rate"]
        fig, ax = plt.subplots(figsize=(6, 4.8))
        im = ax.imshow(grid, origin="lower", vmin=0, vmax=1, cmap="viridis", aspect="auto")
        ax.set_xticks(range(len(pos)), [f"{p:g}" for p in pos])
        ax.set_yticks(range(len(ang)), [f"{a:g}" for a in ang])
        for p in summary["pairs"]:
            i, j = ang.index(p["noise_ang_deg"]), pos.index(p["noise_pos_mm"])
            lo, hi = p["success_ci95"]
            ax.text(j, i, f"{p['success_rate']:.0%}\n[{lo:.0%}, {hi:.0%}]", ha="center", va="center", fontsize=8,
                    color="w" if p["success_rate"] < 0.6 else "k")
        ax.set_xlabel("position noise [mm]")
        ax.set_ylabel("angle noise [deg]")
        fig.colorbar(im, label="success rate")
        ax.set_title(f"{summary['scenario']}: arrived within 5 cm, no crash\n"
                     f"({summary['runs']} runs per cell; brackets: 95 % Wilson interval)", fontsize=10)
    else:
        force = np.linalg.norm(ds.impulse_force_N.values, axis=1)
        ok = ds.success.values.astype(bool)
        fig, (a, b) = plt.subplots(2, 1, figsize=(6, 6), sharex=True)
        bins = summary.get("by_force", [])
        if bins:
            mid = [0.5 * sum(x["force_N"]) for x in bins]
            rate = np.array([x["success_rate"] for x in bins])
            ci = np.array([x["success_ci95"] for x in bins])
            a.errorbar(mid, rate, yerr=[rate - ci[:, 0], ci[:, 1] - rate], fmt="o-", capsize=3,
                       label="recovery rate, 95 % Wilson interval")
            a.legend(fontsize=8, loc="best")
        a.set_ylabel("recovery rate")
        a.set_ylim(-0.05, 1.05)
        b.plot(force[ok], ds.arrival_time_s.values[ok], ".", label="recovered")
        b.set_ylabel("back within 5 cm at [s]")
        b.set_xlabel("impulse force [N] (held 7 ms)")
        a.set_title(f"perturbation recovery, {summary['flights']} flights")
        for ax_ in (a, b):
            ax_.grid(alpha=0.3)
    fig.tight_layout()
    return _save(fig, path)


def tornado_figure(ds: xr.Dataset, outcomes, config, path: Path) -> Path:
    """tornado.png: for each Section 7 outcome, its change when each value is scaled down (blue) or up (orange).

    Values are sorted by the larger of the two changes; a time never reached is drawn at the flight's end."""
    fig, axes = plt.subplots(2, 3, figsize=(13, 7.5))
    labels = [str(x) for x in ds.label.values[1::2]]
    for ax, (name, title, unit) in zip(axes.ravel(), outcomes):
        values = ds[name].values.astype(float)
        if unit == "s":
            values = np.where(np.isnan(values), config.duration_s, values)
        base, lo, hi = values[0], values[1::2] - values[0], values[2::2] - values[0]
        order = np.argsort(np.maximum(np.abs(lo), np.abs(hi)))
        y = np.arange(len(order))
        ax.barh(y, lo[order], color="C0", label=f"x {1 - config.change:g}")
        ax.barh(y, hi[order], color="C1", alpha=0.7, label=f"x {1 + config.change:g}")
        ax.axvline(0.0, color="k", lw=0.8)
        ax.set_yticks(y, [labels[i] for i in order], fontsize=8)
        shown = f"{base:.0%}" if unit == "1" else f"{base:.3g} {unit}"
        ax.set_title(f"{title} (preset: {shown})", fontsize=10)
        ax.set_xlabel(f"change [{'share' if unit == '1' else unit}]")
        ax.grid(alpha=0.3, axis="x")
    axes[0, 0].legend(fontsize=8, loc="lower right")
    fig.suptitle(f"Sensitivity of Section 7 to unprinted and chosen values ({config.seeds} seeds for 7.4; "
                 f"a time never reached is drawn at {config.duration_s:g} s)", fontsize=11)
    fig.tight_layout()
    return _save(fig, path)
