"""The ground-truth mesh rasterizer of the synthetic benchmark (body + simulated garment -> video frames).

This is deliberately *not* the project's Gaussian renderer: rendering the ground truth with the same image
model the method optimises would be an inverse crime (the method could match the data exactly by construction,
so metrics would overstate it). Triangles with a z-buffer, supersampled and box-filtered, are a different
image-formation model with sharp, anti-aliased silhouettes, as a real camera sees them.

Pipeline (all vectorised over (triangle, pixel-in-bounding-box) candidates, float64):
  1. project the vertices at `ssaa` x the camera resolution; drop triangles with a vertex nearer than `near`
     (no clipping: the benchmark cameras frame the whole subject, so this only guards against wrap-around);
  2. test every pixel centre of each triangle's bounding box with its three edge functions (inclusive, so
     pixels on a shared edge are never dropped; the z-test picks one of the two triangles);
  3. resolve visibility with a scatter-min of the depth per pixel (ties -> the lowest face id, so the result
     is deterministic), interpolating 1/z linearly in screen space and attributes perspective-correctly;
  4. shade (Lambert with one fixed world-space light + ambient, two-sided) in linear light, box-downsample by
     `ssaa` (anti-aliasing, also of the coverage mask), and encode to sRGB.

The light is fixed in the world, not on the camera, so a surface point has the same colour from every camera
(Lambert is view-independent): the held-out views stay consistent with the training view.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from smaga.errors import SmagaError
from smaga.io.subject import Camera
from smaga.scene.texture import Texture, linear_to_srgb, srgb_to_linear

DEFAULT_COLOR = (0.7, 0.7, 0.7)  # sRGB albedo of meshes without colours
_CHUNK = 1 << 21  # (triangle, pixel) candidates per batch: bounds memory at ~0.2 GB for any scene


@dataclass
class Fragments:
    """Per-pixel visibility at the rasterized resolution (ssaa x the camera's).

    face_id: [H, W] int64 index of the visible face, -1 on the background.
    depth: [H, W] float64 camera-space z of the visible surface, inf on the background.
    bary: [H, W, 3] float64 perspective-correct barycentric weights of the face's vertices (0 on background).
    """

    face_id: np.ndarray
    depth: np.ndarray
    bary: np.ndarray


@dataclass
class Mesh:
    """One mesh of a scene; `concat_meshes` merges several (body + garment) into one.

    vertices: [V, 3] world positions. faces: [F, 3] vertex indices.
    colors: [V, 3] sRGB albedo, or None for DEFAULT_COLOR. uv: [V, 2] texture coordinates, or None.
    material: index into `render_mesh`'s `materials` used for every face (needs uv), or -1 for vertex colours.
    """

    vertices: np.ndarray
    faces: np.ndarray
    colors: np.ndarray | None = None
    uv: np.ndarray | None = None
    material: int = -1


def concat_meshes(meshes: Sequence[Mesh]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Merge meshes into one scene.

    Returns:
        vertices [V, 3], faces [F, 3] (re-indexed), colors [V, 3], uv [V, 2] (0 where a mesh has none),
        face_material [F] int64 -- the keyword arguments of `render_mesh`.
    """
    if not meshes:
        raise SmagaError("concat_meshes: no meshes")
    verts, faces, colors, uvs, mats = [], [], [], [], []
    offset = 0
    for k, m in enumerate(meshes):
        v, f = np.asarray(m.vertices, np.float64), np.asarray(m.faces, np.int64)
        assert v.ndim == 2 and v.shape[1] == 3, f"mesh {k}: vertices {v.shape} != [V, 3]"
        assert f.ndim == 2 and f.shape[1] == 3, f"mesh {k}: faces {f.shape} != [F, 3]"
        if m.material >= 0 and m.uv is None:
            raise SmagaError(f"concat_meshes: mesh {k} uses material {m.material} but has no uv")
        c = np.broadcast_to(DEFAULT_COLOR, v.shape) if m.colors is None else np.asarray(m.colors, np.float64)
        uv = np.zeros((len(v), 2)) if m.uv is None else np.asarray(m.uv, np.float64)
        assert c.shape == v.shape, f"mesh {k}: colors {c.shape} != {v.shape}"
        assert uv.shape == (len(v), 2), f"mesh {k}: uv {uv.shape} != ({len(v)}, 2)"
        verts.append(v), faces.append(f + offset), colors.append(c), uvs.append(uv)
        mats.append(np.full(len(f), m.material, np.int64))
        offset += len(v)
    return (np.concatenate(verts), np.concatenate(faces), np.concatenate(colors), np.concatenate(uvs),
            np.concatenate(mats))


def _check_scene(vertices: np.ndarray, faces: np.ndarray, camera: Camera, ssaa: int) -> None:
    assert vertices.ndim == 2 and vertices.shape[1] == 3, f"vertices {vertices.shape} != [V, 3]"
    assert faces.ndim == 2 and faces.shape[1] == 3, f"faces {faces.shape} != [F, 3]"
    assert camera.K.shape == (3, 3) and camera.w2c.shape == (4, 4), f"K {camera.K.shape}, w2c {camera.w2c.shape}"
    if not np.isfinite(vertices).all():
        raise SmagaError(f"render_mesh: vertices {vertices.shape} contain NaN or inf")
    if faces.size and (faces.min() < 0 or faces.max() >= len(vertices)):
        raise SmagaError(f"render_mesh: face indices in [{faces.min()}, {faces.max()}] outside [0, {len(vertices)})")
    if int(ssaa) != ssaa or ssaa < 1:
        raise SmagaError(f"render_mesh: ssaa {ssaa} must be a positive integer")


def _corner_min(a: np.ndarray) -> np.ndarray:
    """a[:, 0..2] elementwise minimum: a triangle's three corners (a reduction over a length-3 axis is
    several times slower in numpy than two elementwise passes)."""
    return np.minimum(np.minimum(a[:, 0], a[:, 1]), a[:, 2])


def _box_mean(blocks: np.ndarray) -> np.ndarray:
    """Mean over axes 1 and 3 of [H, s, W, s, ...]: the s x s supersamples of each pixel, summed as strided
    slices (numpy's mean over two non-adjacent axes is about five times slower)."""
    s = blocks.shape[1]
    acc = blocks[:, 0, :, 0].copy()
    for i in range(s):
        for j in range(s):
            if i or j:
                acc += blocks[:, i, :, j]
    return acc / (s * s)


def _resolve(xy: np.ndarray, z: np.ndarray, faces: np.ndarray, width: int, height: int, near: float,
             native: bool = True):
    """Z-buffer visibility of projected triangles.

    Args:
        xy: [V, 2] pixel coordinates (pixel centres at +0.5); z: [V] camera depth; faces: [F, 3].
        native: walk the candidates in the C++ extension (`smaga.render`'s, bit-identical to the numpy loop,
            about ten times faster), or in numpy (the reference; also where the extension cannot be built).

    Returns:
        face_id [H*W] int64 (-1 background), depth [H*W] (inf background), bary [H*W, 3] perspective-correct.
    """
    n_pix = width * height
    empty = np.full(n_pix, -1, np.int64), np.full(n_pix, np.inf), np.zeros((n_pix, 3))
    if len(faces) == 0:
        return empty
    tz = z[faces]  # [F, 3]
    valid = _corner_min(tz) >= near
    # Behind-the-camera vertices project to garbage (even inf); neutralise them before any integer maths.
    txy = np.where(valid[:, None, None], xy[faces], 0.0)  # [F, 3, 2]
    x0, y0, x1, y1, x2, y2 = (txy[:, i, j] for i in range(3) for j in range(2))
    area2 = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
    valid &= np.abs(area2) > 1e-12
    lo, hi = _corner_min(txy), np.maximum(np.maximum(txy[:, 0], txy[:, 1]), txy[:, 2])  # [F, 2]
    # Pixel i has its centre at i + 0.5: the covered centres of [lo, hi] are ceil(lo - .5) .. floor(hi - .5).
    xmin = np.clip(np.ceil(lo[:, 0] - 0.5), 0, width).astype(np.int64)
    xmax = np.clip(np.floor(hi[:, 0] - 0.5), -1, width - 1).astype(np.int64)
    ymin = np.clip(np.ceil(lo[:, 1] - 0.5), 0, height).astype(np.int64)
    ymax = np.clip(np.floor(hi[:, 1] - 0.5), -1, height - 1).astype(np.int64)
    bw, bh = xmax - xmin + 1, ymax - ymin + 1
    count = np.where(valid & (bw > 0) & (bh > 0), bw * bh, 0)
    tris = np.nonzero(count)[0]
    if len(tris) == 0:
        return empty
    # Barycentric b_i = A_i x + B_i y + C_i (edge function of the opposite edge over the signed area),
    # evaluated at pixel centres relative to the bounding-box origin to keep the numbers small.
    safe = np.where(area2 == 0, 1.0, area2)
    ox, oy = xmin + 0.5, ymin + 0.5
    coef = []
    for (ax, ay), (bx, by) in (((x1, y1), (x2, y2)), ((x2, y2), (x0, y0))):
        A, B = -(by - ay) / safe, (bx - ax) / safe
        coef += [A, B, ((by - ay) * (ax - ox) - (bx - ax) * (ay - oy)) / safe]
    coef = np.ascontiguousarray(np.stack(coef, 1)[tris])  # [T, 6]
    inv_z = np.ascontiguousarray((1.0 / np.where(valid[:, None], tz, 1.0))[tris])  # [T, 3]
    box = np.stack([xmin, ymin, bw, bh], 1)[tris]  # [T, 4]
    if native:
        from smaga.render import cpp_or_none

        cpp = cpp_or_none()
        if cpp is not None:
            import torch

            out = cpp.zbuffer(*(torch.from_numpy(a) for a in (coef, inv_z, np.ascontiguousarray(box), tris)),
                              width, height)
            return tuple(t.numpy() for t in out)
    return _resolve_numpy(coef, inv_z, box, tris, count[tris], n_pix, width)


def _resolve_numpy(coef: np.ndarray, inv_z: np.ndarray, box: np.ndarray, tris: np.ndarray, count: np.ndarray,
                   n_pix: int, width: int):
    """`_resolve`'s candidate loop, vectorised over (triangle, pixel-in-box) pairs in batches: the reference."""
    import torch

    best_z = np.full(n_pix, np.inf)
    best_f = np.full(n_pix, -1, np.int64)
    best_b = np.zeros((n_pix, 3))
    start = np.cumsum(count) - count
    # Cut the triangle list into batches of at most _CHUNK candidates (a huge triangle gets its own batch).
    cuts = np.searchsorted(np.cumsum(count), np.arange(_CHUNK, count.sum(), _CHUNK), side="left")
    bounds = np.unique(np.concatenate([[0], cuts, [len(tris)]]))
    for a, b in zip(bounds[:-1], bounds[1:]):
        cnt = count[a:b]
        local = np.repeat(np.arange(b - a), cnt)  # batch-local triangle of each candidate
        k = np.arange(cnt.sum()) - np.repeat(start[a:b] - start[a], cnt)
        bx_, by_, bw_ = box[a:b, :3][local].T
        ly = k // bw_
        lx = k - ly * bw_
        c = coef[a:b][local]  # [N, 6]
        b0 = c[:, 0] * lx + c[:, 1] * ly + c[:, 2]
        b1 = c[:, 3] * lx + c[:, 4] * ly + c[:, 5]
        b2 = 1.0 - b0 - b1
        inside = (b0 >= 0) & (b1 >= 0) & (b2 >= 0)
        local, b0, b1, b2 = local[inside], b0[inside], b1[inside], b2[inside]
        pix = (by_[inside] + ly[inside]) * width + bx_[inside] + lx[inside]
        iz = inv_z[a:b][local]  # [M, 3]
        w = np.stack([b0 * iz[:, 0], b1 * iz[:, 1], b2 * iz[:, 2]], 1)  # screen bary / z: perspective weights
        depth = 1.0 / w.sum(1)
        face = tris[a:b][local]
        # Scatter-min of depth per pixel, then of the face id among the depth ties: one winner per pixel.
        pix_t = torch.from_numpy(pix)
        zmin = torch.full((n_pix,), np.inf, dtype=torch.float64)
        zmin.scatter_reduce_(0, pix_t, torch.from_numpy(depth), "amin")
        zmin = zmin.numpy()
        win = depth == zmin[pix]
        fmin = torch.full((n_pix,), np.iinfo(np.int64).max, dtype=torch.int64)
        fmin.scatter_reduce_(0, pix_t[torch.from_numpy(win)], torch.from_numpy(face[win]), "amin")
        win &= face == fmin.numpy()[pix]
        pix, depth, face, w = pix[win], depth[win], face[win], w[win]
        # Earlier batches hold lower face ids, so a strict comparison keeps the lowest-id tie-break globally.
        better = depth < best_z[pix]
        pix = pix[better]
        best_z[pix], best_f[pix] = depth[better], face[better]
        best_b[pix] = w[better] * depth[better, None]
    return best_f, best_z, best_b


def _camera_space(vertices: np.ndarray, camera: Camera, ssaa: int) -> tuple[np.ndarray, np.ndarray]:
    """[V, 2] pixel coordinates at the supersampled resolution and [V] depths."""
    pc = vertices @ camera.w2c[:3, :3].T + camera.w2c[:3, 3]
    z = pc[:, 2]
    zs = np.where(np.abs(z) < 1e-12, 1e-12, z)  # projected values of such vertices are discarded anyway
    K = camera.K
    # Scaling K by ssaa keeps the +0.5 pixel-centre convention: sub-pixel i of the s-times finer grid
    # spans [i/s, (i+1)/s) of the original image.
    x = ssaa * (K[0, 0] * pc[:, 0] / zs + K[0, 1] * pc[:, 1] / zs + K[0, 2])
    y = ssaa * (K[1, 1] * pc[:, 1] / zs + K[1, 2])
    return np.stack([x, y], 1), z


def rasterize(vertices: np.ndarray, faces: np.ndarray, camera: Camera, *, ssaa: int = 1,
              near: float = 0.01, native: bool = True) -> Fragments:
    """Visible face, depth and perspective-correct barycentrics per (sub)pixel centre.

    Args:
        vertices: [V, 3] world positions. faces: [F, 3] vertex indices.
        camera: OpenCV camera; the output is (ssaa * height, ssaa * width).
        ssaa: supersampling factor. near: triangles with a vertex at camera depth < near are discarded.
        native: the C++ candidate loop (False: the numpy reference it equals bit for bit).

    Returns:
        Fragments with [ssaa*H, ssaa*W] maps.
    """
    vertices, faces = np.asarray(vertices, np.float64), np.asarray(faces, np.int64)
    _check_scene(vertices, faces, camera, ssaa)
    if not near > 0:
        raise SmagaError(f"rasterize: near {near} must be > 0")
    ssaa = int(ssaa)
    W, H = camera.width * ssaa, camera.height * ssaa
    xy, z = _camera_space(vertices, camera, ssaa)
    f, d, b = _resolve(xy, z, faces, W, H, near, native)
    return Fragments(face_id=f.reshape(H, W), depth=d.reshape(H, W), bary=b.reshape(H, W, 3))


def vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit face normals [F, 3] and area-weighted unit vertex normals [V, 3] (0 for isolated vertices)."""
    tri = vertices[faces]
    fn = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])  # length = 2 x area: the weighting
    # bincount sums the face normals into their corners an order of magnitude faster than np.add.at.
    corner = faces.reshape(-1)
    vn = np.stack([np.bincount(corner, np.repeat(fn[:, c], 3), len(vertices)) for c in range(3)], 1)
    fn = fn / np.maximum(np.linalg.norm(fn, axis=1, keepdims=True), 1e-30)
    vn = vn / np.maximum(np.linalg.norm(vn, axis=1, keepdims=True), 1e-30)
    return fn, vn


def render_mesh(
    vertices: np.ndarray,
    faces: np.ndarray,
    camera: Camera,
    *,
    colors: np.ndarray | None = None,
    uv: np.ndarray | None = None,
    face_material: np.ndarray | None = None,
    materials: Sequence[Texture] = (),
    ssaa: int = 3,
    light_dir: Sequence[float] = (0.3, -1.0, 0.8),
    ambient: float = 0.35,
    smooth_normals: bool = True,
    near: float = 0.01,
) -> tuple[np.ndarray, np.ndarray]:
    """Render a triangle scene (concatenate body and garment first, see `concat_meshes`).

    Args:
        vertices: [V, 3] world positions. faces: [F, 3] vertex indices.
        camera: OpenCV camera giving the output size.
        colors: [V, 3] sRGB albedo per vertex (None: DEFAULT_COLOR), used by faces with material -1.
        uv: [V, 2] texture coordinates, needed when a face has a material >= 0.
        face_material: [F] int index into `materials`, -1 for vertex colours (None: all -1).
        materials: procedural textures sampled in UV.
        ssaa: supersampling factor per axis (box-filtered down: anti-aliasing).
        light_dir: world direction towards the light (normalised here).
        ambient: fraction of light that is ambient; a fully lit surface shows exactly its albedo.
        smooth_normals: interpolate area-weighted vertex normals (else flat face normals).
        near: triangles with a vertex nearer than this camera depth are discarded.

    Returns:
        rgb: [H, W, 3] float32 sRGB in [0, 1], black background.
        mask: [H, W] float32 anti-aliased coverage in [0, 1].
    """
    vertices, faces = np.asarray(vertices, np.float64), np.asarray(faces, np.int64)
    V, F = len(vertices), len(faces)
    _check_scene(vertices, faces, camera, ssaa)
    colors = np.broadcast_to(DEFAULT_COLOR, (V, 3)) if colors is None else np.asarray(colors, np.float64)
    assert colors.shape == (V, 3), f"colors {colors.shape} != ({V}, 3)"
    mat = np.full(F, -1, np.int64) if face_material is None else np.asarray(face_material, np.int64)
    assert mat.shape == (F,), f"face_material {mat.shape} != ({F},)"
    if F and mat.max() >= len(materials):
        raise SmagaError(f"render_mesh: face_material up to {mat.max()} but {len(materials)} materials given")
    if (mat >= 0).any() and uv is None:
        raise SmagaError("render_mesh: textured faces (face_material >= 0) need uv")
    if uv is not None:
        uv = np.asarray(uv, np.float64)
        assert uv.shape == (V, 2), f"uv {uv.shape} != ({V}, 2)"
    if not 0.0 <= ambient <= 1.0:
        raise SmagaError(f"render_mesh: ambient {ambient} must be in [0, 1]")
    light = np.asarray(light_dir, np.float64)
    assert light.shape == (3,), f"light_dir {light.shape} != (3,)"
    if np.linalg.norm(light) < 1e-12:
        raise SmagaError("render_mesh: light_dir is zero")
    light = light / np.linalg.norm(light)

    frag = rasterize(vertices, faces, camera, ssaa=ssaa, near=near)
    Hs, Ws = frag.face_id.shape
    face_id, bary = frag.face_id.reshape(-1), frag.bary.reshape(-1, 3)
    hit = np.nonzero(face_id >= 0)[0]
    radiance = np.zeros((Hs * Ws, 3))
    if len(hit):
        f, b = face_id[hit], bary[hit]
        corners = faces[f]  # [P, 3]

        def interp(attr: np.ndarray) -> np.ndarray:
            return np.einsum("pk,pkc->pc", b, attr[corners])

        fn, vn = vertex_normals(vertices, faces)
        n = interp(vn) if smooth_normals else fn[f]
        n_len = np.linalg.norm(n, axis=1, keepdims=True)
        n = np.where(n_len > 1e-8, n / np.maximum(n_len, 1e-30), fn[f])
        # Two-sided: light the side the camera sees (the face normal decides the side, so the flip is the
        # same across the whole face even where smooth normals bend away near silhouettes).
        eye = -camera.w2c[:3, :3].T @ camera.w2c[:3, 3]
        facing = np.einsum("pc,pc->p", fn[f], eye - interp(vertices))
        n = np.where(facing[:, None] < 0, -n, n)
        shade = ambient + (1.0 - ambient) * np.maximum(n @ light, 0.0)
        albedo = interp(srgb_to_linear(colors))
        pm = mat[f]
        for m in np.unique(pm[pm >= 0]):
            sel = pm == m
            uv_p = np.einsum("pk,pkc->pc", b[sel], uv[corners[sel]])
            albedo[sel] = srgb_to_linear(materials[m](uv_p))
        radiance[hit] = albedo * shade[:, None]
    s = int(ssaa)
    H, W = Hs // s, Ws // s
    rgb = _box_mean(radiance.reshape(H, s, W, s, 3))  # box filter in linear light: correct blending
    mask = _box_mean((face_id >= 0).reshape(H, s, W, s).astype(np.float64))
    return linear_to_srgb(rgb).astype(np.float32), mask.astype(np.float32)


def render_meshes(meshes: Sequence[Mesh], camera: Camera, *, materials: Sequence[Texture] = (),
                  **kwargs) -> tuple[np.ndarray, np.ndarray]:
    """`render_mesh` of several meshes (e.g. [body, garment]) merged by `concat_meshes`; same returns."""
    vertices, faces, colors, uv, face_material = concat_meshes(meshes)
    return render_mesh(vertices, faces, camera, colors=colors, uv=uv, face_material=face_material,
                       materials=materials, **kwargs)
