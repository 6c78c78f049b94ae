"""Image quality numbers: PSNR of 8-bit RGB views, all pixels."""
from __future__ import annotations

import numpy as np

PSNR_CAP = 100.0  # identical images count as 100 dB (instead of infinity)


def psnr(a: np.ndarray, b: np.ndarray) -> float:
    """PSNR in dB of two uint8 images of the same shape (all pixels, all channels)."""
    mse = np.mean((a.astype(np.float64) - b.astype(np.float64)) ** 2)
    return PSNR_CAP if mse == 0 else min(PSNR_CAP, 10.0 * np.log10(255.0 ** 2 / mse))


def psnr_per_view(views: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """(N,) PSNR of each of (N, H, W, 3) views against the ground truth."""
    if views.shape != truth.shape:
        raise ValueError(f"shape mismatch {views.shape} vs {truth.shape}")
    return np.array([psnr(v, t) for v, t in zip(views, truth)])


def count_nonfinite(arrays: dict) -> int:
    """Non-finite values in float arrays (depth 'z' counts only where something was drawn)."""
    total = 0
    for name, arr in arrays.items():
        if not np.issubdtype(arr.dtype, np.floating):
            continue
        if name == "z":
            total += int(np.count_nonzero(np.isnan(arr) | (np.isinf(arr) & (arr < 0))))
        else:
            total += int(np.count_nonzero(~np.isfinite(arr)))
    return total
