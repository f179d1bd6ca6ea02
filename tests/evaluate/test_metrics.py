"""The metric functions against hand-computed values on tiny images and constructed sequences."""

import numpy as np
import pytest
from scipy import ndimage
from skimage.metrics import structural_similarity

from smaga.evaluate import geometry, motion
from smaga.evaluate.config import LpipsProxyConfig, SSIMConfig
from smaga.evaluate.image_metrics import bbox, lpips_proxy, psnr, ssim


def test_psnr_closed_form():
    gt = np.zeros((4, 6, 3), np.float32)
    assert psnr(gt + 0.1, gt) == pytest.approx(20.0, abs=1e-6)  # MSE 0.01
    half = gt.copy()
    half[:, :3] = 0.2  # MSE = 0.5 * 0.04 = 0.02
    assert psnr(half, gt) == pytest.approx(10 * np.log10(1 / 0.02), abs=1e-6)
    mask = np.zeros((4, 6), bool)
    mask[:, 3:] = True  # only the error-free half
    assert psnr(half, gt, mask) == pytest.approx(100.0)  # the MSE floor caps identical pixels at 100 dB
    mask[:, 2] = True  # 4 of 16 masked pixels off by 0.2: MSE 0.01
    assert psnr(half, gt, mask) == pytest.approx(20.0, abs=1e-6)


SSIM_TOL = 1e-5  # float32 filters against skimage's float64 ones (the map differs by about 3e-6 at most)


@pytest.mark.parametrize("size", [32, 64])
def test_ssim_is_scikit_image_with_recorded_settings(size):
    rng = np.random.default_rng(1)
    gt = rng.random((size, size, 3))
    gt[: size // 3] = 0.0  # a black band, as the renders' background: flat windows, C1 and C2 dominate
    pred = np.clip(gt + 0.1 * rng.normal(size=gt.shape), 0, 1)
    cfg = SSIMConfig()
    ref, full = structural_similarity(gt, pred, data_range=1.0, channel_axis=-1, win_size=11,
                                      gaussian_weights=True, sigma=1.5, use_sample_covariance=False, full=True)
    assert ssim(pred, gt, cfg) == pytest.approx(ref, abs=SSIM_TOL)
    mask = np.zeros((size, size), bool)
    mask[5:20, 8:30] = True
    mask[0, :] = True  # the border, where the filters reflect
    assert ssim(pred, gt, cfg, mask) == pytest.approx(full.mean(-1)[mask].mean(), abs=SSIM_TOL)
    assert ssim(gt, gt, cfg) == pytest.approx(1.0, abs=SSIM_TOL)
    uniform = SSIMConfig(win_size=7, gaussian_weights=False)
    ref7 = structural_similarity(gt, pred, data_range=1.0, channel_axis=-1, win_size=7, use_sample_covariance=False)
    assert ssim(pred, gt, uniform) == pytest.approx(ref7, abs=SSIM_TOL)
    sample = SSIMConfig(use_sample_covariance=True)
    ref_s = structural_similarity(gt, pred, data_range=1.0, channel_axis=-1, win_size=11, gaussian_weights=True,
                                  sigma=1.5, use_sample_covariance=True)
    assert ssim(pred, gt, sample) == pytest.approx(ref_s, abs=SSIM_TOL)


def _scene(size: int = 48) -> np.ndarray:
    """A textured disc on black: edges, texture and background, like a render."""
    v, u = np.mgrid[0:size, 0:size] + 0.5
    disc = ((u - size / 2) ** 2 + (v - size / 2) ** 2 < (size / 3) ** 2)[..., None]
    texture = 0.5 + 0.4 * np.sin(u / 2.0)[..., None] * np.array([1.0, 0.6, 0.3])
    return (disc * texture).astype(np.float64)


@pytest.mark.parametrize("kind", ["blur", "noise", "shift"])
def test_lpips_proxy_rises_monotonically(kind):
    img, cfg = _scene(), LpipsProxyConfig()
    noise = np.random.default_rng(0).normal(size=img.shape)
    degrade = {
        "blur": lambda k: ndimage.gaussian_filter(img, (0.5 * k, 0.5 * k, 0)),
        "noise": lambda k: np.clip(img + 0.02 * k * noise, 0, 1),
        "shift": lambda k: np.roll(img, k, axis=1),
    }[kind]
    values = [lpips_proxy(img, img, cfg)] + [lpips_proxy(degrade(k), img, cfg) for k in range(1, 6)]
    assert values[0] == pytest.approx(0.0, abs=1e-12)
    assert all(b > a for a, b in zip(values, values[1:])), values


def test_motion_error_of_a_static_render_of_a_moving_square():
    # gt: a 2x2 white square moving right by 1 px; pred: frozen at the first frame
    def frame(col):
        img = np.zeros((8, 8, 3))
        img[3:5, col : col + 2] = 1.0
        return img

    gt0, gt1 = frame(2), frame(3)
    union = (gt0.max(-1) > 0) | (gt1.max(-1) > 0)  # columns 2..4 of rows 3..4: 6 pixels, 18 values
    # gt difference: -1 at column 2, +1 at column 4 (4 pixels x 3 channels); pred difference 0
    assert motion.motion_error(gt0, gt0, gt0, gt1, union) == pytest.approx(12 / 18)
    assert motion.motion_error(gt0, gt1, gt0, gt1, union) == 0.0  # a correct render
    # a constant appearance error moves with the gt, so it is no motion error; half the motion is half the error
    bias = 0.3 * union[..., None]
    assert motion.motion_error(gt0 + bias, gt1 + bias, gt0, gt1, union) == pytest.approx(0.0, abs=1e-12)
    assert motion.motion_error(gt0, 0.5 * (gt0 + gt1), gt0, gt1, union) == pytest.approx(6 / 18)
    assert motion.motion_error(gt0, gt0, gt1, gt1, np.zeros((8, 8), bool)) == 0.0


def test_motion_summary_counts_spikes():
    out = motion.summarise(np.array([1.0, 1.0, 1.0, 5.0, 1.0]), spike_factor=2.0)
    assert out["motion_error"] == pytest.approx(1.8)
    assert out["motion_error_p95"] == pytest.approx(4.2)  # linear interpolation at rank 3.8 of [1,1,1,1,5]
    assert out["motion_error_max"] == 5.0
    assert out["motion_spikes"] == 1 and out["motion_frames"] == 5
    assert motion.summarise(np.array([1.0, 1.9, 1.0]), 2.0)["motion_spikes"] == 0


def test_geometry_errors_by_hand():
    garment = np.array([[0.0, 0, 0], [0.0, 0, 2.0]])
    body = np.array([[3.0, 0, 0]])
    centres = np.array([[0.0, 0, 1.0]])
    out = geometry.frame_errors(centres, garment, body)
    assert out["garment_error_mm"] == pytest.approx(1000.0)  # both garment vertices 1 m away
    assert out["body_error_mm"] == pytest.approx(1000 * np.sqrt(10))
    assert out["centre_error_mm"] == pytest.approx(1000.0)
    zero = geometry.frame_errors(np.concatenate([garment, body]), garment, body)
    assert all(v == 0.0 for v in zero.values())


def test_bbox_grows_by_margin_and_clips():
    mask = np.zeros((10, 12), bool)
    mask[4:6, 1:3] = True
    rows, cols = bbox(mask, 2)
    assert (rows, cols) == (slice(2, 8), slice(0, 5))
    assert bbox(np.zeros((5, 5), bool), 2) == (slice(0, 5), slice(0, 5))
