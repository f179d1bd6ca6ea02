"""Cameras of the synthetic benchmark: an orbit rig around the subject, auto-framed, and point projection.

World: metres, z up, the body faces -Y. Cameras: OpenCV (x right, y down, z forward), `K` in pixels with pixel
centres at +0.5 (pixel `i` spans [i, i+1), so the principal point of a centred camera is exactly W/2, H/2).

Azimuth convention: azimuth 0 puts the camera on the -Y side looking +Y (in front of the body, the training
camera `cam00`); positive azimuths turn the camera counter-clockwise seen from above (+Z), so 90 is on +X
(the body's left side), 180 behind the body, 270 on -X.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from smaga.errors import SmagaError
from smaga.io.subject import Camera

_WORLD_UP = np.array([0.0, 0.0, 1.0])


def _resolution(resolution: int | tuple[int, int]) -> tuple[int, int]:
    """(width, height) from a square side or a (width, height) pair."""
    w, h = (resolution, resolution) if np.isscalar(resolution) else tuple(resolution)
    if int(w) != w or int(h) != h or w < 1 or h < 1:
        raise SmagaError(f"camera resolution {resolution!r}: expected a positive int or (width, height)")
    return int(w), int(h)


def intrinsics(fov_deg: float, width: int, height: int) -> np.ndarray:
    """[3, 3] pinhole K with square pixels; `fov_deg` is the vertical field of view."""
    if not 0.0 < fov_deg < 179.0:
        raise SmagaError(f"camera fov_deg {fov_deg}: expected in (0, 179)")
    f = 0.5 * height / np.tan(np.radians(fov_deg) / 2.0)
    return np.array([[f, 0.0, width / 2.0], [0.0, f, height / 2.0], [0.0, 0.0, 1.0]])


def look_at(eye: np.ndarray, target: np.ndarray) -> np.ndarray:
    """[4, 4] OpenCV world-to-camera matrix of a camera at `eye` [3] looking at `target` [3], world z up."""
    eye, target = np.asarray(eye, np.float64), np.asarray(target, np.float64)
    assert eye.shape == (3,) and target.shape == (3,), f"eye {eye.shape}, target {target.shape} != (3,)"
    fwd = target - eye
    norm = np.linalg.norm(fwd)
    if norm < 1e-9:
        raise SmagaError(f"look_at: camera at {eye.tolist()} coincides with its target")
    fwd /= norm
    right = np.cross(fwd, _WORLD_UP)
    # Looking straight up or down leaves "right" undefined; the orbit rig never needs that.
    if np.linalg.norm(right) < 1e-6:
        raise SmagaError(f"look_at: view direction {fwd.tolist()} is vertical (no defined camera roll)")
    right /= np.linalg.norm(right)
    down = np.cross(fwd, right)  # y = z x x keeps the camera frame right-handed
    R = np.stack([right, down, fwd])
    w2c = np.eye(4)
    w2c[:3, :3], w2c[:3, 3] = R, -R @ eye
    return w2c


def _cam_names(n: int) -> list[str]:
    return [f"cam{k:02d}" for k in range(n)]


def orbit_cameras(
    target: np.ndarray,
    distance: float,
    height: float,
    azimuths_deg: Sequence[float],
    fov_deg: float,
    resolution: int | tuple[int, int],
) -> dict[str, Camera]:
    """Cameras on a horizontal circle around `target`, all looking at it.

    Args:
        target: [3] world point every camera looks at.
        distance: horizontal distance (metres) from the target's vertical axis to each camera centre.
        height: world z of every camera centre.
        azimuths_deg: one azimuth per camera (see the module docstring); camera k is named `cam{k:02d}`.
        fov_deg: vertical field of view.
        resolution: square side in pixels, or (width, height).

    Returns:
        {"cam00": Camera, "cam01": ...} in the order of `azimuths_deg`.
    """
    target = np.asarray(target, np.float64)
    assert target.shape == (3,), f"target {target.shape} != (3,)"
    if not len(azimuths_deg):
        raise SmagaError("orbit_cameras: azimuths_deg is empty")
    if not distance > 0:
        raise SmagaError(f"orbit_cameras: distance {distance} must be > 0")
    width, height_px = _resolution(resolution)
    K = intrinsics(fov_deg, width, height_px)
    cams = {}
    for name, az in zip(_cam_names(len(azimuths_deg)), azimuths_deg):
        a = np.radians(az)
        eye = np.array([target[0] + distance * np.sin(a), target[1] - distance * np.cos(a), height])
        cams[name] = Camera(K=K.copy(), w2c=look_at(eye, target), width=width, height=height_px)
    return cams


def frame_cameras(
    points: np.ndarray,
    n_views: int,
    resolution: int | tuple[int, int],
    margin: float = 0.08,
    *,
    fov_deg: float = 30.0,
    elevation_deg: float = 5.0,
) -> dict[str, Camera]:
    """An orbit rig of `n_views` cameras (azimuths 0, 360/n, ...) framing every point with a margin.

    The target is the centre of the points' bounding box; each camera's distance is the smallest one at which
    every point projects at least `margin * side` pixels inside each image border of that view (solved in closed
    form, see below), so the subject fills every frame as much as the margin allows.

    Args:
        points: [N, 3] world points over the whole sequence (e.g. all body and garment vertices of all frames).
        n_views: number of cameras; `cam00` is the frontal training camera.
        resolution: square side in pixels, or (width, height).
        margin: border kept free, as a fraction of the image width/height, in [0, 0.5).
        fov_deg: vertical field of view.
        elevation_deg: camera elevation above the target (positive = looking slightly down).

    Returns:
        {"cam00": Camera, ...}, as `orbit_cameras`.
    """
    points = np.asarray(points, np.float64)
    assert points.ndim == 2 and points.shape[1] == 3, f"points {points.shape} != [N, 3]"
    if points.shape[0] == 0 or not np.isfinite(points).all():
        raise SmagaError(f"frame_cameras: points {points.shape} must be non-empty and finite")
    if n_views < 1:
        raise SmagaError(f"frame_cameras: n_views {n_views} must be >= 1")
    if not 0.0 <= margin < 0.5:
        raise SmagaError(f"frame_cameras: margin {margin} must be in [0, 0.5)")
    if not -80.0 <= elevation_deg <= 80.0:
        raise SmagaError(f"frame_cameras: elevation_deg {elevation_deg} must be in [-80, 80]")
    width, height = _resolution(resolution)
    K = intrinsics(fov_deg, width, height)
    target = 0.5 * (points.min(0) + points.max(0))
    azimuths = [360.0 * k / n_views for k in range(n_views)]
    e = np.radians(elevation_deg)
    rel = points - target
    # The camera rotation depends only on the direction from the target, not on the distance D; a point at
    # camera-frame offset (x, y, z) from the target sits at depth z + D. Keeping |x| f / (z + D) <= W/2 - m
    # gives D >= |x| f / (W/2 - m) - z (same for y), a closed-form bound per point and view.
    half_x, half_y = width / 2.0 * (1 - 2 * margin), height / 2.0 * (1 - 2 * margin)
    cams = {}
    for name, az in zip(_cam_names(n_views), azimuths):
        a = np.radians(az)
        direction = np.array([np.sin(a) * np.cos(e), -np.cos(a) * np.cos(e), np.sin(e)])
        R = look_at(direction, np.zeros(3))[:3, :3]
        pc = rel @ R.T
        need_x = np.abs(pc[:, 0]) * K[0, 0] / half_x - pc[:, 2]
        need_y = np.abs(pc[:, 1]) * K[1, 1] / half_y - pc[:, 2]
        # Every point must also stay well in front of the camera for the bound above to be meaningful.
        need_z = 0.05 - pc[:, 2]
        need = float(np.max(np.concatenate([need_x, need_y, need_z])))
        # Each camera at its own distance: a view framed on what it sees, not on the widest view of the rig.
        # A hair of slack so points exactly on the bound stay strictly inside after floating-point round-off.
        distance = need * (1.0 + 1e-6) + 1e-6
        cam = orbit_cameras(target, distance * np.cos(e), target[2] + distance * np.sin(e), [az], fov_deg,
                            (width, height))["cam00"]
        cams[name] = cam
    return cams


def follow_cameras(cams: dict[str, Camera], clouds: Sequence[np.ndarray], margin: float) -> dict[str, Camera]:
    """The rig's cameras cropping to the subject on every frame: per-frame intrinsics (`Camera.K_frames`).

    Frame t of a camera is its fixed view cropped to the bounding box of the clouds' points at t, grown to leave
    `margin` of the side free and scaled to fill the image: a zoom by s and a principal-point shift, so the
    camera centre and the perspective are those of the fixed camera. That is what a monocular pipeline does when
    it crops every frame of a video to the person (a crouch or a lean is zoomed in, not left small). The crop
    keeps the image's aspect: s is the largest scale at which the box fits both sides.

    Args:
        cams: the fixed cameras (`frame_cameras`), none of them cropping already.
        clouds: point sets [T, N_k, 3] over the same T frames (every body and garment vertex: their box is the
            mask's, the mesh lying inside its vertices' box).
        margin: free border per side, as a fraction of the image width / height, in [0, 0.5).

    Returns:
        The same cameras with K_frames [T, 3, 3]; K stays the fixed camera's.
    """
    T = len(clouds[0])
    assert all(c.ndim == 3 and c.shape[0] == T and c.shape[2] == 3 for c in clouds), \
        f"clouds {[c.shape for c in clouds]} != [T, N_k, 3] over {T} frames"
    if not 0.0 <= margin < 0.5:
        raise SmagaError(f"follow_cameras: margin {margin} must be in [0, 0.5)")
    out = {}
    for name, cam in cams.items():
        assert cam.K_frames is None, f"camera {name} already has per-frame intrinsics"
        Kt = np.repeat(cam.K[None], T, axis=0)
        fit = np.array([cam.width, cam.height]) * (1 - 2 * margin)
        for t in range(T):
            uv, depth = project(np.concatenate([c[t] for c in clouds]), cam)
            if not (depth > 0).all():
                raise SmagaError(f"follow_cameras: camera {name}, frame {t}: points behind the camera")
            lo, hi = uv.min(0), uv.max(0)
            s = float(np.min(fit / np.maximum(hi - lo, 1e-9)))
            centre = 0.5 * (lo + hi)
            Kt[t, :2, :2] *= s
            # u' = s (u - cx) + cx' puts the box centre on the image centre: cx' = W/2 - s (u_c - cx)
            Kt[t, :2, 2] = np.array([cam.width, cam.height]) / 2.0 - s * (centre - cam.K[:2, 2])
        out[name] = Camera(K=cam.K.copy(), w2c=cam.w2c.copy(), width=cam.width, height=cam.height, K_frames=Kt)
    return out


def project(points: np.ndarray, cam: Camera) -> tuple[np.ndarray, np.ndarray]:
    """Pinhole projection of world points.

    Args:
        points: [N, 3] world points.
        cam: the camera.

    Returns:
        pixels: [N, 2] (u, v) in pixels (pixel centres at +0.5); meaningless where depth <= 0.
        depth: [N] camera-space z (positive in front of the camera).
    """
    points = np.asarray(points, np.float64)
    assert points.ndim == 2 and points.shape[1] == 3, f"points {points.shape} != [N, 3]"
    assert cam.K.shape == (3, 3) and cam.w2c.shape == (4, 4), f"K {cam.K.shape}, w2c {cam.w2c.shape}"
    pc = points @ cam.w2c[:3, :3].T + cam.w2c[:3, 3]
    depth = pc[:, 2]
    # Points on the camera plane would divide by zero; clamping keeps the output finite and they are
    # flagged by depth <= 0 anyway.
    z = np.where(np.abs(depth) < 1e-12, 1e-12, depth)
    uvw = pc @ cam.K.T
    return uvw[:, :2] / z[:, None], depth
