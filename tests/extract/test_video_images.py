"""User data: mp4 round trip with clean-plate masks, image folders (EXR -> sRGB), crop and intrinsics."""

import numpy as np
import pytest

from smaga.extract.crop import crop_camera, crop_image, subject_box
from smaga.extract.config import ExtractConfig
from smaga.io.images import write_image
from tests.helpers import look_at_camera, render_ball
from tests.extract.helpers import extract, iou, project
from tests.extract.layouts import RADIUS, ball_centres

SIZE = 128


def scene(n_plate: int, n: int):
    """A static textured backdrop; n_plate empty frames, then n frames with the moving ball in front."""
    cam = look_at_camera(np.array([0.0, -1.6, 1.0]), np.array([0.0, 0.0, 1.0]), SIZE)
    v, u = np.mgrid[0:SIZE, 0:SIZE] / SIZE
    bg = np.stack([0.35 + 0.1 * u, 0.5 + 0.08 * np.sin(9 * v), 0.4 + 0.1 * v], -1).astype(np.float32)
    centres = ball_centres(n)
    frames, masks = [bg] * n_plate, []
    for c in centres:
        rgb, m = render_ball(c, RADIUS, cam)
        frames.append(np.where(m[..., None] > 0, rgb, bg))
        masks.append(m)
    return cam, centres, frames, masks


def prepared_pose_file(path, rows, cam=None):
    extra = {} if cam is None else {"K": cam.K, "w2c": cam.w2c}
    np.savez(path, joint_names=np.array(["root"]), parents=np.array([-1]), rest_joints=np.zeros((1, 3)),
             rotations=np.zeros((rows, 1, 3)), transl=np.arange(rows * 3, dtype=float).reshape(rows, 3), **extra)
    return path


def test_video_round_trip_clean_plate(tmp_path):
    import imageio_ffmpeg

    cam, centres, frames, _ = scene(3, 12)
    video = tmp_path / "clip.mp4"
    w = imageio_ffmpeg.write_frames(str(video), (SIZE, SIZE), fps=25, quality=10, macro_block_size=16)
    w.send(None)
    for f in frames:
        w.send(np.ascontiguousarray((f * 255).round().astype(np.uint8)))
    w.close()
    poses = prepared_pose_file(tmp_path / "poses.npz", 15, cam)
    s = extract(tmp_path, "vid", "extract.source=video", f"extract.input={video}", "extract.start=3",
                "extract.mask.method=clean_plate", "extract.mask.background_frames=[0,3]", "extract.resolution=96",
                "extract.holdout=0.25", f"extract.poses.file={poses}")
    got = s.cameras()["cam00"]
    assert (got.width, got.height) == (96, 96) and s.fps() == pytest.approx(25.0)
    sp = s.splits()
    assert sp["train"].frames == list(range(9)) and sp["test_pose"].frames == [9, 10, 11]
    ious = [iou(s.mask("cam00", t), render_ball(centres[t], RADIUS, got)[1]) for t in range(12)]
    print(f"video round trip mask IoU: mean {np.mean(ious):.4f} min {np.min(ious):.4f}")
    assert min(ious) >= 0.95
    assert np.allclose(s.poses().transl, np.arange(45).reshape(15, 3)[3:])  # rows = input frames 3..14


def test_image_folder_exr_to_srgb_with_mask_folder(tmp_path):
    import colour
    import OpenImageIO as oiio

    cam, centres, frames, masks = scene(0, 3)
    (tmp_path / "img").mkdir()
    (tmp_path / "msk").mkdir()
    linear = []
    for i, (f, m) in enumerate(zip(frames, masks)):
        lin = np.asarray(colour.cctf_decoding(f * m[..., None], function="sRGB"), np.float32)
        out = oiio.ImageOutput.create(str(tmp_path / "img" / f"{i:03d}.exr"))
        out.open(str(tmp_path / "img" / f"{i:03d}.exr"), oiio.ImageSpec(SIZE, SIZE, 3, oiio.FLOAT))
        out.write_image(lin)
        out.close()
        write_image(tmp_path / "msk" / f"{i:03d}.png", m)
        linear.append(lin)
    s = extract(tmp_path, "img", "extract.source=images", f"extract.input={tmp_path / 'img'}", "extract.crop=false",
                "extract.resolution=0", "extract.mask.method=files", f"extract.mask.path={tmp_path / 'msk'}",
                f"extract.poses.file={prepared_pose_file(tmp_path / 'p.npz', 3)}")
    want = np.asarray(colour.cctf_encoding(linear[1], function="sRGB"))
    assert np.abs(s.frame("cam00", 1) - want).max() <= 0.5 / 255 + 1e-5
    assert np.array_equal(s.mask("cam00", 1), masks[1])
    assert s.cameras()["cam00"].K[0, 0] == pytest.approx(0.5 * SIZE / np.tan(np.radians(50.0) / 2))


def test_crop_keeps_pixels_and_projection_consistent():
    cam = look_at_camera(np.array([0.4, -3.0, 1.2]), np.array([0.0, 0.0, 1.0]), 160)
    rgb, mask = render_ball(np.array([0.2, 0.0, 0.9]), RADIUS, cam)
    ys, xs = np.nonzero(mask)
    box = subject_box((xs.min(), ys.min(), xs.max() + 1, ys.max() + 1), 160, 160,
                      ExtractConfig(resolution=40, crop_margin=0.2))
    small = crop_camera(cam, box)
    assert iou(crop_image(mask, box), render_ball(np.array([0.2, 0.0, 0.9]), RADIUS, small)[1]) >= 0.95
    X = np.random.default_rng(0).uniform([-0.3, -0.3, 0.6], [0.5, 0.3, 1.2], (40, 3))
    mapped = (project(cam, X) - [box.x0, box.y0]) * np.array(box.scale)
    assert np.abs(mapped - project(small, X)).max() < 0.5
