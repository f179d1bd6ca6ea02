"""The ground-truth mesh rasterizer against a slow ray-casting oracle, analytic areas and shading identities."""

from __future__ import annotations

import numpy as np
import pytest

import smaga.scene.raster as raster
from smaga.errors import SmagaError
from smaga.io.images import read_image
from smaga.io.subject import Camera
from smaga.scene import (Mesh, Texture, concat_meshes, linear_to_srgb, rasterize, render_mesh, render_meshes,
                         srgb_to_linear)
from smaga.synth.cameras import orbit_cameras
from smaga.synth.contact_sheet import write_contact_sheet

TOL = 1e-7  # oracle pixels this close (in barycentric units) to an edge, or depth ties, are ambiguous


def _pinhole(size: int, f: float) -> Camera:
    """A camera at the origin looking down +z of the world (w2c = identity)."""
    K = np.array([[f, 0.0, size / 2], [0.0, f, size / 2], [0.0, 0.0, 1.0]])
    return Camera(K=K, w2c=np.eye(4), width=size, height=size)


def _oracle(vertices, faces, cam):
    """Per-pixel-centre Moller-Trumbore ray casting in plain Python loops: face id, depth, bary, ambiguity."""
    R, t = cam.w2c[:3, :3], cam.w2c[:3, 3]
    eye = -R.T @ t
    Kinv = np.linalg.inv(cam.K)
    H, W = cam.height, cam.width
    face_id = np.full((H, W), -1)
    depth = np.full((H, W), np.inf)
    bary = np.zeros((H, W, 3))
    ambiguous = np.zeros((H, W), bool)
    for y in range(H):
        for x in range(W):
            # Camera-space direction with z = 1, so the ray parameter equals the camera depth.
            d = R.T @ (Kinv @ np.array([x + 0.5, y + 0.5, 1.0]))
            hits = []
            for f, (ia, ib, ic) in enumerate(faces):
                a, b, c = vertices[ia], vertices[ib], vertices[ic]
                e1, e2 = b - a, c - a
                p = np.cross(d, e2)
                det = e1 @ p
                if abs(det) < 1e-14:
                    continue
                s = eye - a
                u = (s @ p) / det
                q = np.cross(s, e1)
                v = (d @ q) / det
                w = 1.0 - u - v
                tt = (e2 @ q) / det
                if tt <= 0:
                    continue
                if min(u, v, w) > -TOL and min(abs(u), abs(v), abs(w)) < TOL:
                    ambiguous[y, x] = True
                if u >= 0 and v >= 0 and w >= 0:
                    hits.append((tt, f, (w, u, v)))
            if hits:
                hits.sort(key=lambda h: (h[0], h[1]))
                if len(hits) > 1 and hits[1][0] - hits[0][0] < 1e-9:
                    ambiguous[y, x] = True
                depth[y, x], face_id[y, x], bary[y, x] = hits[0]
    return face_id, depth, bary, ambiguous


def _random_scene(seed: int, n: int = 10):
    rng = np.random.default_rng(seed)
    # Triangles of about half the scene size around scattered centres, so they overlap and interpenetrate.
    centres = rng.uniform(-0.35, 0.35, (n, 1, 3))
    verts = (centres + rng.normal(scale=0.4, size=(n, 3, 3))).reshape(-1, 3) + [0.0, 0.0, 1.0]
    return verts, np.arange(3 * n).reshape(n, 3)


@pytest.mark.parametrize("seed", [0, 1, 3])
def test_matches_ray_casting_oracle(seed):
    verts, faces = _random_scene(seed)
    cam = orbit_cameras(np.array([0.0, 0.0, 1.0]), 2.5, 1.6, [25.0 * seed], 30.0, 16)["cam00"]
    fid, depth, bary, amb = _oracle(verts, faces, cam)
    frag = rasterize(verts, faces, cam, ssaa=1)
    ok = ~amb
    assert amb.sum() <= 3, "test scene too degenerate to compare"
    assert (fid >= 0).sum() > 100 and len(np.unique(fid[fid >= 0])) >= 4  # the scene exercises overlaps
    np.testing.assert_array_equal(frag.face_id[ok], fid[ok])
    np.testing.assert_allclose(frag.depth[ok], depth[ok], rtol=1e-9)
    np.testing.assert_allclose(frag.bary[ok], bary[ok], atol=1e-9)
    _, mask = render_mesh(verts, faces, cam, ssaa=1)
    np.testing.assert_array_equal(mask[ok], (fid >= 0)[ok].astype(np.float32))


def test_batched_candidates_match_single_batch(monkeypatch):
    verts, faces = _random_scene(4, n=30)
    faces = np.concatenate([faces, faces])  # exact depth ties between batches: the lower id must still win
    cam = orbit_cameras(np.array([0.0, 0.0, 1.0]), 2.5, 1.6, [10.0], 50.0, 40)["cam00"]
    whole = rasterize(verts, faces, cam, ssaa=2, native=False)
    monkeypatch.setattr(raster, "_CHUNK", 97)  # forces many batches, and triangles larger than one batch
    split = rasterize(verts, faces, cam, ssaa=2, native=False)
    np.testing.assert_array_equal(split.face_id, whole.face_id)
    np.testing.assert_array_equal(split.depth, whole.depth)
    np.testing.assert_array_equal(split.bary, whole.bary)
    assert split.face_id.max() < 30 and (split.face_id >= 0).sum() > 1000


def _sphere(rings: int = 12, segments: int = 24) -> tuple[np.ndarray, np.ndarray]:
    """A UV sphere of radius 0.4 at z = 1: many shared edges, so pixel centres fall on two triangles' edges."""
    th, ph = np.meshgrid(np.linspace(0.05, np.pi - 0.05, rings), np.linspace(0, 2 * np.pi, segments, endpoint=False),
                         indexing="ij")
    v = 0.4 * np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], -1).reshape(-1, 3)
    i = np.arange(rings - 1)[:, None] * segments + np.arange(segments)[None]
    j = (i // segments) * segments + (i + 1) % segments
    quads = np.stack([i, j, j + segments, i + segments], -1).reshape(-1, 4)
    faces = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
    return v + [0.0, 0.0, 1.0], faces


@pytest.mark.parametrize("ssaa", [1, 2])
def test_native_loop_equals_the_numpy_reference(monkeypatch, ssaa):
    """The C++ candidate loop against the numpy one, bit for bit: overlapping soup, exact depth ties (duplicated
    faces), a closed mesh with shared edges, and triangles crossing the image border."""
    soup, soup_f = _random_scene(5, n=40)
    ball, ball_f = _sphere()
    verts = np.concatenate([soup, ball])
    faces = np.concatenate([soup_f, soup_f[:10], ball_f + len(soup)])
    for az in (0.0, 35.0):
        cam = orbit_cameras(np.array([0.0, 0.0, 1.0]), 2.0, 1.2, [az], 45.0, 48)["cam00"]
        native = rasterize(verts, faces, cam, ssaa=ssaa)
        monkeypatch.setattr(raster, "_CHUNK", 4099)  # the reference in many batches
        ref = rasterize(verts, faces, cam, ssaa=ssaa, native=False)
        monkeypatch.undo()
        np.testing.assert_array_equal(native.face_id, ref.face_id)
        np.testing.assert_array_equal(native.depth, ref.depth)
        np.testing.assert_array_equal(native.bary, ref.bary)
        sphere_faces = np.unique(native.face_id[native.face_id >= len(soup_f) + 10])
        assert len(np.unique(native.face_id)) > 40 and len(sphere_faces) > 20 and (native.face_id == -1).any()


def _square(x0, x1, y0, y1, z):
    v = np.array([[x0, y0, z], [x1, y0, z], [x1, y1, z], [x0, y1, z]], float)
    return v, np.array([[0, 1, 2], [0, 2, 3]])


@pytest.mark.parametrize("ssaa", [1, 3, 4])
def test_square_coverage_matches_projected_area(ssaa):
    f, z = 60.0, 2.0
    v, faces = _square(-0.31, 0.47, -0.26, 0.33, z)
    _, mask = render_mesh(v, faces, _pinhole(64, f), ssaa=ssaa)
    area = (f * 0.78 / z) * (f * 0.59 / z)
    assert mask.sum() == pytest.approx(area, rel=0.01)
    assert mask.max() == 1.0 and mask.min() == 0.0


def test_antialiasing_gives_fractional_edge_coverage():
    v = np.array([[-0.5, -0.4, 2.0], [0.6, -0.1, 2.0], [0.0, 0.55, 2.0]])
    faces = np.array([[0, 1, 2]])
    _, hard = render_mesh(v, faces, _pinhole(32, 40.0), ssaa=1)
    _, soft = render_mesh(v, faces, _pinhole(32, 40.0), ssaa=3)
    assert set(np.unique(hard)) <= {0.0, 1.0}
    frac = (soft > 0) & (soft < 1)
    assert frac.sum() > 20
    # Fractional pixels lie on the silhouette (their 3x3 neighbourhood in the aliased render holds both
    # covered and empty pixels); pixels deep inside or outside stay exactly 1 or 0.
    pad = np.pad(hard, 1)
    win = np.stack([pad[dy:dy + 32, dx:dx + 32] for dy in range(3) for dx in range(3)])
    edge = (win.min(0) == 0) & (win.max(0) == 1)
    assert not (frac & ~edge).any()
    assert (soft[win.min(0) == 1] == 1).all() and (soft[win.max(0) == 0] == 0).all()
    assert abs(soft.sum() - hard.sum()) < 0.05 * hard.sum()


def test_z_order_is_independent_of_face_order():
    near_v, near_f = _square(-0.3, 0.3, -0.3, 0.3, 1.5)
    far_v, far_f = _square(-0.1, 0.9, -0.1, 0.9, 2.5)
    red = Mesh(near_v, near_f, colors=np.tile([1.0, 0.0, 0.0], (4, 1)))
    blue = Mesh(far_v, far_f, colors=np.tile([0.0, 0.0, 1.0], (4, 1)))
    cam = _pinhole(32, 30.0)
    kw = dict(ssaa=1, light_dir=(0.0, 0.0, -1.0), ambient=1.0)
    a, _ = render_meshes([red, blue], cam, **kw)
    b, _ = render_meshes([blue, red], cam, **kw)
    np.testing.assert_array_equal(a, b)
    centre, blue_only = a[16, 16], a[24, 24]  # pixel centre 16.5 is on both squares, 24.5 on the far one
    assert centre[0] == 1.0 and centre[2] == 0.0
    assert blue_only[2] == 1.0 and blue_only[0] == 0.0


def test_depth_ties_pick_the_lowest_face_id_deterministically():
    v, f = _square(-0.3, 0.3, -0.3, 0.3, 2.0)
    verts = np.concatenate([v, v])
    faces = np.concatenate([f, f + 4])[[2, 0, 3, 1]]  # every pixel is covered twice at the same depth
    frag = rasterize(verts, faces, _pinhole(16, 20.0))
    covered = frag.face_id >= 0
    # Face 0 duplicates face 1 and face 2 duplicates face 3: the lower id wins each tie.
    assert set(np.unique(frag.face_id[covered])) == {0, 2}
    again = rasterize(verts, faces, _pinhole(16, 20.0))
    np.testing.assert_array_equal(frag.face_id, again.face_id)
    rgb1, m1 = render_mesh(verts, faces, _pinhole(16, 20.0), ssaa=2)
    rgb2, m2 = render_mesh(verts, faces, _pinhole(16, 20.0), ssaa=2)
    assert rgb1.tobytes() == rgb2.tobytes() and m1.tobytes() == m2.tobytes()


def test_near_plane_discards_without_wraparound():
    cam = _pinhole(32, 30.0)
    # Fully behind the camera: its mirrored projection would cover the image centre.
    behind = np.array([[-0.5, -0.5, -1.0], [0.5, -0.5, -1.0], [0.0, 0.5, -1.0]])
    # Straddling the camera plane (one vertex exactly on it, one behind).
    straddle = np.array([[-0.2, -0.2, 1.0], [0.3, 0.1, 0.0], [0.1, 0.4, -2.0]])
    verts = np.concatenate([behind, straddle])
    faces = np.array([[0, 1, 2], [3, 4, 5]])
    rgb, mask = render_mesh(verts, faces, cam, ssaa=2)
    assert np.isfinite(rgb).all() and mask.sum() == 0.0
    # The same triangle moved in front renders: discarding is by depth, not by chance.
    _, mask = render_mesh(behind * [1, 1, -1], faces[:1], cam, ssaa=2)
    assert mask[16, 16] == 1.0


def test_shading_identities():
    v, f = _square(-0.4, 0.4, -0.4, 0.4, 2.0)
    cam = _pinhole(24, 30.0)
    grey = np.full((4, 3), 0.6)
    # Light from the camera onto a fronto-parallel face: fully lit, so the pixel shows exactly its albedo.
    lit, mask = render_mesh(v, f, cam, colors=grey, light_dir=(0, 0, -1), ambient=0.3, ssaa=1)
    np.testing.assert_allclose(lit[mask == 1], 0.6, atol=1e-6)
    assert (lit[mask == 0] == 0).all()
    # Light from behind: only the ambient part, applied in linear light.
    dark, _ = render_mesh(v, f, cam, colors=grey, light_dir=(0, 0, 1), ambient=0.3, ssaa=1)
    expect = linear_to_srgb(0.3 * srgb_to_linear(np.array([0.6])))[0]
    np.testing.assert_allclose(dark[mask == 1], expect, atol=1e-6)
    # Two-sided: reversing the winding (normal pointing away from the camera) changes nothing.
    flipped, _ = render_mesh(v, f[:, ::-1], cam, colors=grey, light_dir=(0.2, -0.3, -1), ssaa=2)
    same, _ = render_mesh(v, f, cam, colors=grey, light_dir=(0.2, -0.3, -1), ssaa=2)
    np.testing.assert_allclose(flipped, same, atol=1e-7)


def test_textured_garment_shows_both_stripe_colours():
    v, f = _square(-0.5, 0.5, -0.5, 0.5, 2.0)
    uv = np.array([[0, 0], [1, 0], [1, 1], [0, 1.0]])
    tex = Texture("stripes", color_a=(1.0, 0.0, 0.0), color_b=(0.0, 0.0, 1.0), frequency=4, softness=0.0)
    body = Mesh(v + [0, 0, 1.0], f)  # behind the garment, untextured
    rgb, _ = render_meshes([Mesh(v, f, uv=uv, material=0), body], _pinhole(32, 40.0), materials=[tex],
                           light_dir=(0, 0, -1), ssaa=1)
    row = rgb[16, 8:24]
    reds, blues = (row[:, 0] > 0.9) & (row[:, 2] < 0.1), (row[:, 2] > 0.9) & (row[:, 0] < 0.1)
    assert reds.sum() >= 3 and blues.sum() >= 3
    # The pattern follows the surface: shifting the uv moves the stripes (what a photometric loss sees).
    shifted, _ = render_meshes([Mesh(v, f, uv=uv + [0.125, 0], material=0), body], _pinhole(32, 40.0),
                               materials=[tex], light_dir=(0, 0, -1), ssaa=1)
    assert np.abs(shifted - rgb).max() > 0.5


def test_texture_patterns():
    u = np.linspace(0, 1, 400, endpoint=False)
    uv = np.stack([u, np.full_like(u, 0.3)], 1)
    s = Texture("stripes", color_a=(1, 1, 1), color_b=(0, 0, 0), frequency=2, softness=0.1)(uv)[:, 0]
    assert s.min() == 0.0 and s.max() == 1.0
    np.testing.assert_allclose(s[:200], s[200:], atol=1e-12)  # periodic in u with period 1/frequency
    c = Texture("checker", color_a=(1, 1, 1), color_b=(0, 0, 0), frequency=1, softness=0.0)
    np.testing.assert_array_equal(c(np.array([[0.25, 0.25], [0.75, 0.25], [0.75, 0.75]]))[:, 0], [1, 0, 1])
    assert (Texture("solid", color_a=(0.2, 0.3, 0.4))(uv) == [0.2, 0.3, 0.4]).all()
    with pytest.raises(SmagaError):
        Texture("plaid")
    with pytest.raises(SmagaError):
        Texture(color_a=(2.0, 0.0, 0.0))


def test_concat_meshes_reindexes_faces():
    a, fa = _square(0, 1, 0, 1, 1)
    verts, faces, colors, uv, mat = concat_meshes([Mesh(a, fa), Mesh(a + 1, fa, uv=np.zeros((4, 2)), material=0)])
    assert verts.shape == (8, 3) and faces.max() == 7 and (faces[2:] == fa + 4).all()
    assert mat.tolist() == [-1, -1, 0, 0] and colors.shape == (8, 3) and uv.shape == (8, 2)
    with pytest.raises(SmagaError):
        concat_meshes([Mesh(a, fa, material=0)])  # textured without uv


def test_render_input_errors():
    v, f = _square(-0.3, 0.3, -0.3, 0.3, 2.0)
    cam = _pinhole(16, 20.0)
    with pytest.raises(SmagaError):
        render_mesh(v, f + 2, cam)
    with pytest.raises(SmagaError):
        render_mesh(v * np.nan, f, cam)
    with pytest.raises(SmagaError):
        render_mesh(v, f, cam, ssaa=0)
    with pytest.raises(SmagaError):
        render_mesh(v, f, cam, face_material=np.array([0, 0]))  # no materials given
    with pytest.raises(AssertionError):
        render_mesh(v[:, :2], f, cam)
    rgb, mask = render_mesh(v, np.zeros((0, 3), np.int64), cam, ssaa=2)
    assert rgb.shape == (16, 16, 3) and rgb.dtype == np.float32 and mask.shape == (16, 16) and mask.sum() == 0


def test_contact_sheet(tmp_path):
    tiles = [(f"cam{k:02d}", np.full((10, 12, 3), 0.2 * k)) for k in range(5)] + [("mask", np.ones((8, 8)))]
    path = tmp_path / "sheet.png"
    write_contact_sheet(path, tiles, columns=3)
    img = read_image(path, channels=3)
    assert img.shape[0] > 2 * 2 * 10 and img.shape[1] > 3 * 2 * 12
    assert img.max() > 0.9  # the white mask tile (and labels) made it into the picture
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sheet.png"]  # nothing temporary left behind
    with pytest.raises(SmagaError):
        write_contact_sheet(tmp_path / "bad.png", [("x", np.zeros((4, 4, 2)))], columns=1)
    with pytest.raises(SmagaError):
        write_contact_sheet(tmp_path / "bad.png", [], columns=1)
    assert not (tmp_path / "bad.png").exists()


def test_box_mean_is_the_mean_over_the_supersamples():
    from smaga.scene.raster import _box_mean

    rng = np.random.default_rng(0)
    for s, tail in ((1, (3,)), (2, (3,)), (3, ())):
        blocks = rng.random((5, s, 7, s, *tail))
        np.testing.assert_allclose(_box_mean(blocks), blocks.mean(axis=(1, 3)), rtol=1e-14, atol=0)
