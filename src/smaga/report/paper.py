"""The paper's own numbers (SMAGA, ICLR 2026, as summarised in the project seed notes), shown beside ours.

They come from real captures (4D-Dress, ZJU-MoCap, LoCo-Human) with real LPIPS, so they are a reference for
trends (SMAD above LBS-style baselines, degradation from train to OOD), not targets for our synthetic numbers.
"""

from __future__ import annotations

# (dataset and subject, metric, SMAGA, best baseline, which baseline)
MAIN_RESULTS = [
    ("4D-Dress 00148 (new pose)", "PSNR", "24.74", "22.79", "3DGS-Avatar"),
    ("4D-Dress 00185 (new pose)", "PSNR / LPIPS", "29.98 / 0.0370", "28.35 / 0.0470", "ExAvatar"),
    ("ZJU-MoCap 394 (new view)", "PSNR", "30.89", "30.54", "3DGS-Avatar"),
    ("LoCo-Human S01 (in the wild)", "PSNR / LPIPS", "26.17 / 0.0423", "24.82 / 0.0489", "ExAvatar"),
]

# the paper's extrapolation study: SMAD PSNR on train / test / OOD sequences, which map onto our splits
PSNR_BY_SPLIT = {"train": 28.64, "test_pose": 27.89, "ood": 26.51}

# "velocity encoding reduces motion error spikes by approximately 35.5%" (frame-independent deformation spikes)
SPIKE_REDUCTION = 0.355

# the paper's ablation rows (PSNR, LPIPS) on its test sequences; B4 and C4 are the full model A4
ABLATIONS = {
    "A0": (25.21, 0.058), "A1": (26.05, 0.052), "A2": (26.44, 0.049), "A3": (27.12, 0.044), "A4": (27.89, 0.040),
    "B0": (22.06, 0.067), "B4": (27.89, 0.040),
    "C0": (24.29, 0.059), "C4": (27.89, 0.040),
}
