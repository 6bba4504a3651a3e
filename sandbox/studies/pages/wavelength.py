"""The wavelength study's page (:mod:`sandbox.studies.wavelength`): the measured degree
and scale against the linear theory and Eqs. (47b), (57), and whether the curvature shift
is resolved."""

from __future__ import annotations

import numpy as np

from . import rerun_in_words

__all__ = ["check_findings", "figure", "findings"]


def findings(result) -> list[str]:
    table = result.table
    n = len(table)
    match = int(np.sum(table["degree"] == table["degree_linear"]))
    near = int(np.sum(np.abs(table["degree"] - table["degree_linear"]) <= 1))
    findings = [
        f"The measured degree equals the linear theory's degree (Eq. 43 linearised, Table I "
        f"γ0) on {match} of {n} radii and is within one degree on {near} of {n}.",
    ]
    relative = (table["wavelength_spectral"] - table["lambda_47b"]) / table["lambda_47b"]
    findings.append(
        f"Measured spectral wavelength against Eq. (47b) with the runs' γ0: relative "
        f"difference {relative.min():+.2%} to {relative.max():+.2%}."
    )
    if "resolved" in table:
        visible = table[np.abs(table["shift_47b"]) > table["uncertainty"]]
        hidden = table[np.abs(table["shift_47b"]) <= table["uncertainty"]]
        if len(visible):
            findings.append(
                f"Eq. (47b) predicts a curvature shift of the wavelength (planar λc − λc(κ)) "
                f"larger than the uncertainty of a measurement (the degree quantisation and "
                f"the spread over the seeds) for R = "
                f"{', '.join(f'{r:g}' for r in visible['radius'])} h; there the measured "
                f"shift is resolved (beyond its uncertainty, with the predicted sign) on "
                f"{int(visible['resolved'].sum())} of {len(visible)} radii and agrees with "
                f"Eq. (47b) within it on {int(visible['agrees'].sum())} of {len(visible)} "
                f"(R = {visible['radius'].iloc[0]:g} h: {visible['shift'].iloc[0]:.2f} ± "
                f"{visible['uncertainty'].iloc[0]:.2f} h measured, "
                f"{visible['shift_47b'].iloc[0]:.2f} h predicted)."
            )
        if len(hidden):
            findings.append(
                f"For R = {', '.join(f'{r:g}' for r in hidden['radius'])} h the predicted "
                f"shift ({hidden['shift_47b'].abs().max():.3f} h at most) is below the "
                f"uncertainty: a measured difference there is the selection of the degree "
                f"by the saturated pattern, not curvature."
            )
        above = int(np.sum(table["degree"] > table["degree_linear"]))
        below = int(np.sum(table["degree"] < table["degree_linear"]))
        findings.append(
            f"The measured degree lies above the linear theory's on {above} of {n} radii, "
            f"below on {below}: the saturated pattern settles at a slightly shorter "
            f"wavelength than the fastest-growing mode."
        )
        gap = (table["lambda_57"] - table["lambda_47b"]).abs().max()
        smallest = table["uncertainty"].min()
        findings.append(
            f"Eq. (57) and Table I's O(κ²) γ0 differ in λc by at most {gap:.3f} h, below the "
            f"smallest uncertainty ({smallest:.3f} h): the runs cannot tell them apart."
            if gap < smallest
            else f"Eq. (57) and Table I's O(κ²) γ0 differ in λc by up to {gap:.3f} h "
            f"(smallest uncertainty {smallest:.3f} h)."
        )
    return findings


def check_findings(table) -> list[str]:
    moved = table[~table["same degrees"]]
    findings = [
        f"Rerun {rerun_in_words(table)}: the degrees of most power seen over the seeds are "
        f"the same on {len(table) - len(moved)} of {len(table)} radii"
        + (
            "."
            if not len(moved)
            else "; elsewhere the most common degree moves by "
            f"{moved['degree change'].abs().max()} at most ("
            + ", ".join(
                f"R = {r['radius']:g} h: {r['degrees_seen']} on {r['shape']} → "
                f"{r['degrees_seen_rerun']} on {r['shape_rerun']}"
                for r in moved.to_dict("records")
            )
            + ")."
        )
    ]
    if "resolved" in table:
        visible = table[table["shift_47b"].abs() > table["uncertainty_rerun"]]
        if len(visible):
            findings.append(
                f"Where Eq. (47b)'s shift exceeds the uncertainty (R = "
                f"{', '.join(f'{r:g}' for r in visible['radius'])} h) the measured shift is "
                f"resolved on {int(visible['resolved_rerun'].sum())} of {len(visible)} radii "
                f"on the rerun ({int(visible['resolved'].sum())} before) and agrees with "
                f"Eq. (47b) on {int(visible['agrees_rerun'].sum())} "
                f"({int(visible['agrees'].sum())} before)."
            )
    return findings


def figure(result):
    import matplotlib.pyplot as plt

    from ...plotting import DIMENSIONLESS, labelled, readable_figure

    table = result.table
    figure, axis = plt.subplots(figsize=(6.4, 4.2))
    kappa = table["kappa"]
    axis.errorbar(
        kappa,
        table["wavelength_spectral"],
        yerr=table["wavelength_step"],
        fmt="o",
        label="measured: 2πR/√(l*(l*+1))",
    )
    axis.plot(kappa, table["wavelength"], "x", label="measured: Rayleigh quotient")
    axis.plot(kappa, table["lambda_47b"], "-", label="Eq. (47b), the runs' γ0")
    if "lambda_57" in table:
        axis.plot(kappa, table["lambda_57"], "--", label="Eq. (57)")
        planar = float(table["lambda_planar"].iloc[0])
        axis.axhline(planar, color="grey", ls=":", label="planar λc (Eq. 49)")
    axis.set_xlabel(labelled("κ = h/R", DIMENSIONLESS))
    axis.set_ylabel(labelled("wavelength", "h"))
    axis.legend(fontsize=8)
    readable_figure(figure)
    figure.tight_layout()
    return figure
