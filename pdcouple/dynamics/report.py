"""The numbers and figures of docs/dynamics.md, regenerated from the toolkit itself.

    python -m pdcouple.dynamics.report --doc docs/dynamics.md --img docs/img

rewrites the block between ``<!-- numbers:begin -->`` and ``<!-- numbers:end -->`` of the page
(tables of R per method, m and θ; flux balance; spectra on a finite bar; packet budgets) and
draws ``dynamics_reflection.{png,pdf}`` (R(θ) per method for m = 2, 4, 8, patch W = 4δ) and
``dynamics_spacetime.{png,pdf}`` (a packet through a VHCM patch). Main entry point: :func:`main`.
"""
from __future__ import annotations

import argparse
import math
import re
from pathlib import Path

import numpy as np

METHODS = (("MDCM", None), ("MSCM", "text"), ("MSCM", "published"), ("MSCM", "table3"), ("VHCM", None))
MS = (2, 4, 8)
THETAS = (("π/64", math.pi / 64), ("π/32", math.pi / 32), ("π/16", math.pi / 16), ("π/8", math.pi / 8),
          ("π/4", math.pi / 4), ("π/2", math.pi / 2))
BEGIN, END = "<!-- numbers:begin -->", "<!-- numbers:end -->"


def label(method, variant) -> str:
    return f"{method} {variant}" if variant else method


def reflection_table() -> str:
    from .reflection import sweep
    lines = []
    for m in MS:
        rows = {label(*mv): np.abs(sweep(*mv[:1], m, 4 * m, [t for _, t in THETAS], mv[1])[0]) ** 2 for mv in METHODS}
        head = "| method | " + " | ".join(f"θ = {name}" for name, _ in THETAS) + " |"
        lines += [f"**m = {m}** (patch W = 4δ = {4 * m}h; FD cutoff of the patch θ_c = {_cutoff(m):.4f})", "",
                  head, "|" + "---|" * (len(THETAS) + 1)]
        for name, R in rows.items():
            lines.append(f"| {name} | " + " | ".join(f"{v:.2e}" for v in R) + " |")
        best = [min((R[i], name) for name, R in rows.items() if not name.endswith("table3"))[1]
                for i in range(len(THETAS))]
        lines += ["| least (energy-conserving) | " + " | ".join(best) + " |", ""]
    return "\n".join(lines)


def band_table() -> str:
    """Mean R over bands of θ (uniform weight): robust to the Fabry–Perot zeros of R(θ)."""
    from .reflection import sweep
    lines = []
    for m in MS:
        tc = _cutoff(m)
        edges = [e for e in (0.0, math.pi / 32, math.pi / 16, math.pi / 8, math.pi / 4) if e < tc] + [tc]
        names = [f"({a:.3f}, {b:.3f}]" for a, b in zip(edges, edges[1:])]
        lines += [f"**m = {m}** (mean R over θ in each band; the last band ends at the cutoff θ_c)", "",
                  "| method | " + " | ".join(names) + " |", "|" + "---|" * (len(names) + 1)]
        means = {}
        for method, variant in METHODS:
            row = []
            for a, b in zip(edges, edges[1:]):
                th = np.linspace(a, b, 402)[1:-1]
                row.append(float(np.mean(np.abs(sweep(method, m, 4 * m, th, variant)[0]) ** 2)))
            means[label(method, variant)] = row
            lines.append(f"| {label(method, variant)} | " + " | ".join(f"{v:.2e}" for v in row) + " |")
        best = [min((row[i], name) for name, row in means.items() if not name.endswith("table3"))[1]
                for i in range(len(names))]
        lines += ["| least (energy-conserving) | " + " | ".join(best) + " |", ""]
    return "\n".join(lines)


def _cutoff(m: int) -> float:
    from pdcouple.symbolic.dispersion import cutoff
    return float(cutoff(m))


def balance_table() -> str:
    from .reflection import sweep
    thetas = np.linspace(0.02, 3.1, 200)
    lines = ["| method | m | max |R + T − 1| over 200 θ in (0, π) |", "|---|---|---|"]
    for m in MS:
        for method, variant in METHODS:
            r, t = sweep(method, m, 4 * m, thetas, variant)
            bal = np.abs(r) ** 2 + np.abs(t) ** 2 - 1
            i = int(np.argmax(np.abs(bal)))
            lines.append(f"| {label(method, variant)} | {m} | {abs(bal[i]):.1e} (at θ = {thetas[i]:.3f}, "
                         f"R + T − 1 = {bal[i]:+.3g}) |")
    return "\n".join(lines)


def spectrum_table() -> str:
    from .simulate import prepare
    lines = ["| method | m | λ_max h²ρ/E | max |Im λ| h²ρ/E | central differences |", "|---|---|---|---|---|"]
    for m in MS:
        for method, variant in METHODS:
            model = prepare(method, m, (100, 4 * m, 100), variant=variant, unstable="warn")
            s = model.spectrum
            lines.append(f"| {label(method, variant)} | {m} | {s.lambda_max:.6f} | {s.max_imag:.2e} | "
                         f"{'stable for Δt ≤ 2/√λ_max' if s.real_nonnegative else 'refused: eigenvalues off the real axis'} |")
    return "\n".join(lines)


PACKETS = (("MDCM", None, 2, 0.3, 0.01), ("MDCM", None, 2, math.pi / 8, 0.04), ("MSCM", "text", 4, 0.5, 0.03),
           ("VHCM", None, 4, 0.3, 0.02), ("VHCM", None, 4, math.pi / 8, 0.03), ("MDCM", None, 4, 0.78, 0.005))


def packet_table() -> str:
    from .packets import experiment
    lines = ["| method | m | θ₀ | σ | E_R/E_I simulated | ⟨R⟩ weighted | R(θ₀) | E_T/E_I simulated | ⟨T⟩ weighted | "
             "left in the patch (amplitude) |", "|---|---|---|---|---|---|---|---|---|---|"]
    for method, variant, m, th, sig in PACKETS:
        e = experiment(method, m, 4 * m, th, sig, variant=variant).record()
        lines.append(f"| {label(method, variant)} | {m} | {th:.4f} | {sig} | {e['E_reflected']:.8e} | {e['R_mean']:.8e} | "
                     f"{e['R_theta0']:.3e} | {e['E_transmitted']:.8f} | {e['T_mean']:.8f} | {e['residual_amplitude']:.1e} |")
    return "\n".join(lines)


def reflection_figure(img: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from .reflection import sweep
    thetas = np.linspace(0.01, math.pi - 0.01, 600)
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8), sharey=True)
    for ax, m in zip(axes, MS):
        for method, variant in METHODS:
            R = np.abs(sweep(method, m, 4 * m, thetas, variant)[0]) ** 2
            ax.semilogy(thetas, np.maximum(R, 1e-16), label=label(method, variant), lw=1)
        ax.axvline(_cutoff(m), color="k", ls=":", lw=0.8)
        ax.set_title(f"m = {m}, W = 4δ")
        ax.set_xlabel("θ = k h")
        ax.set_ylim(1e-14, 10)
    axes[0].set_ylabel("R = |r|²")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    for ext in ("png", "pdf"):
        fig.savefig(img / f"dynamics_reflection.{ext}", dpi=130)
    plt.close(fig)


def spacetime_figure(img: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from .packets import packet
    from .simulate import prepare, run, stable_step
    m, width, n1 = 4, 16, 500
    model = prepare("VHCM", m, (n1, width, n1))
    dt = stable_step(model)
    u0, u1 = packet(model.n, n1 - 250, 0.6, 0.04, dt)
    hist = run(model, model.from_grid(u0), model.from_grid(u1), dt, int(560 / dt), snapshot_every=4)
    data = np.array(hist.snapshots)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    ax.imshow(data, aspect="auto", origin="lower", cmap="RdBu_r", vmin=-1, vmax=1,
              extent=(0, model.n, 0, hist.snapshot_times[-1]))
    ax.axvspan(n1, n1 + width, color="k", alpha=0.15)
    ax.set_xlabel("node k (patch shaded)")
    ax.set_ylabel("t √(E/ρ)/h")
    ax.set_title("VHCM, m = 4: packet θ₀ = 0.6, σ = 0.04")
    fig.tight_layout()
    for ext in ("png", "pdf"):
        fig.savefig(img / f"dynamics_spacetime.{ext}", dpi=130)
    plt.close(fig)


def numbers() -> str:
    return "\n\n".join(["### R per method, m and θ", reflection_table(), "### Mean R per band of wavenumbers",
                        band_table(), "### Flux balance R + T − 1",
                        balance_table(), "### Spectrum of the reduced operator (bar of 100 + 4m + 100 spacings)",
                        spectrum_table(), "### Packets: simulated energy budget against the frequency domain",
                        packet_table()])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description="regenerate the numbers and figures of docs/dynamics.md")
    parser.add_argument("--doc", type=Path, default=None, help="page whose numbers block to rewrite")
    parser.add_argument("--img", type=Path, default=None, help="directory for the figures")
    args = parser.parse_args(argv)
    block = numbers()
    if args.doc is None:
        print(block)
    else:
        text = args.doc.read_text()
        pattern = re.compile(re.escape(BEGIN) + ".*?" + re.escape(END), re.S)
        args.doc.write_text(pattern.sub(lambda _: f"{BEGIN}\n{block}\n{END}", text))
    if args.img is not None:
        args.img.mkdir(parents=True, exist_ok=True)
        reflection_figure(args.img)
        spacetime_figure(args.img)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
