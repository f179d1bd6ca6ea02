"""`ground_truth=true`: the truth of a synthetic subject under a new motion, written as a prepared subject.

The garment is simulated on the subject's own body with the benchmark's simulator and settings (meta.json's
"subject" and "synth", as `smaga synth` recorded them) and rasterized with its mesh renderer, so the truth of a
test_pose clip is that clip's frames again. The methods' frames are written where `evaluate` reads renders, and
scored by evaluate's own functions: one split, "motion", its rest prefix unscored.

    <out>/truth/                     a prepared subject (frames, masks, cameras.json, poses.npz, splits.json, gt/)
    <out>/renders/<method>/motion/   the method's PNGs and centres.npy
"""

from __future__ import annotations

import dataclasses
from dataclasses import asdict
from pathlib import Path

import numpy as np
from omegaconf import OmegaConf
from omegaconf.errors import OmegaConfBaseException

from smaga.animate.config import AnimateConfig
from smaga.animate.motion import DriveMotion, load_motion
from smaga.errors import SmagaError
from smaga.io.images import write_image
from smaga.io.subject import Camera, Poses, PreparedSubject, Sequence, Split, SubjectWriter
from smaga.synth.config import SubjectConfig, SynthConfig

SPLIT = "motion"


def _recorded(subject: PreparedSubject, key: str, schema: type):
    meta = subject.meta()
    if meta.get("generator") != "smaga synth":
        raise SmagaError(f"{subject.root / 'meta.json'}: ground_truth=true needs a synthetic subject (generator "
                         f"{meta.get('generator')!r}): a capture has no garment to simulate")
    try:
        return OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(schema), meta[key]))
    except (KeyError, OmegaConfBaseException) as err:
        raise SmagaError(f"{subject.root / 'meta.json'}: no usable '{key}' settings ({type(err).__name__})") from None


class Truth:
    """The simulated body and garment of every frame of the motion, and their rasterized frames."""

    def __init__(self, subject: PreparedSubject, cfg: AnimateConfig, skeleton: Poses, fps: float) -> None:
        from smaga.body import load_body, pose_body
        from smaga.synth import body_uv, make_garment, simulate

        sub: SubjectConfig = _recorded(subject, "subject", SubjectConfig)
        syn: SynthConfig = _recorded(subject, "synth", SynthConfig)
        self.body = load_body(asdict(sub.phenotype), rig=syn.rig)
        if list(self.body.joint_names) != list(skeleton.joint_names):
            raise SmagaError(f"{subject.root / 'poses.npz'}: joints differ from the subject's synthetic body")
        self.garment = make_garment(self.body.rest_vertices, self.body.rest_joints, self.body.joint_names,
                                    sub.garment, rings=syn.garment_rings, segments=syn.garment_segments)
        self.drive, motion = load_motion(cfg, skeleton, self.body, syn, fps)
        posed = pose_body(self.body, motion)
        self.body_v = posed.vertices
        self.garment_v = simulate(self.garment, posed.vertices, posed.joints, self.body.joint_names, fps,
                                  syn.substeps, sub.garment)
        self.uv, self.ssaa = body_uv(self.body.rest_vertices), syn.ssaa

    def cloud(self, k: int) -> np.ndarray:
        """Frame k's body and garment vertices: what the benchmark's following camera frames."""
        return np.concatenate([self.body_v[k], self.garment_v[k]])

    def render(self, k: int, cam: Camera) -> tuple[np.ndarray, np.ndarray]:
        from smaga.synth import render_frame

        return render_frame(self.body, self.uv, self.garment, self.body_v[k], self.garment_v[k], cam, self.ssaa)


class TruthWriter:
    """The truth as a prepared subject under `<out>/truth`, and each method's renders under `<out>/renders`."""

    def __init__(self, out: Path, truth: Truth, skeleton: Poses, cam_name: str, fixed: Camera,
                 methods: list[str]) -> None:
        self.root, self.truth, self.cam, self.fixed = out / "truth", truth, cam_name, fixed
        self.renders = {m: out / "renders" / m / SPLIT for m in methods}
        self.writer = SubjectWriter(self.root)
        self.skeleton, self.Ks = skeleton, []
        self.centres: dict[str, np.ndarray] = {}

    def frame(self, k: int, cam: Camera, images: dict[str, np.ndarray], means: dict[str, np.ndarray]) -> np.ndarray:
        """Write frame k of the truth and of every method; returns the truth's image."""
        rgb, mask = self.truth.render(k, cam)
        self.writer.frame(self.cam, k, rgb, mask)
        self.Ks.append(cam.K)
        T = self.truth.drive.n_frames
        for m, img in images.items():
            folder = self.renders[m] / self.cam
            folder.mkdir(parents=True, exist_ok=True)
            write_image(folder / f"{k:05d}.png", img)
            if m not in self.centres:  # a memory map: the centres of a long motion never sit in memory
                self.centres[m] = np.lib.format.open_memmap(self.renders[m] / "centres.npy", mode="w+",
                                                            dtype=np.float32, shape=(T, *means[m].shape))
            self.centres[m][k] = means[m]
        return rgb

    def close(self, fps: float) -> PreparedSubject:
        d, t = self.truth.drive, self.truth
        frames = list(range(d.n_frames))
        w = self.writer
        w.cameras({self.cam: Camera(K=self.fixed.K, w2c=self.fixed.w2c, width=self.fixed.width,
                                    height=self.fixed.height, K_frames=np.stack(self.Ks))}, fps)
        w.poses(d.poses(self.skeleton))
        w.splits({SPLIT: Split([self.cam], [Sequence(d.name, frames, frames[: d.rest_frames])])})
        w.gt(body_vertices=t.body_v, body_faces=t.body.faces, garment_vertices=t.garment_v,
             garment_faces=t.garment.faces, skinning_weights=t.body.weights)
        w.meta({"generator": "smaga animate", "motion": d.source, "frames": d.n_frames, "rest_frames": d.rest_frames})
        w.close()
        for arr in self.centres.values():
            arr.flush()
        self.centres.clear()
        return PreparedSubject(self.root)


def score(subject: PreparedSubject, renders: dict[str, Path], cfg) -> dict[str, dict]:
    """{method: {metric: value}} over the scored frames of the truth's split, with evaluate's own functions."""
    from smaga.evaluate import MethodRenders, load_lpips, score_method, summarise

    ecfg = dataclasses.replace(cfg, splits=[SPLIT])
    lpips = load_lpips(ecfg.lpips_net) if ecfg.lpips == "auto" else None
    splits = subject.splits()
    out = {}
    for method, folder in renders.items():
        scores = score_method(subject, splits, MethodRenders(folder.parent, method), ecfg, lpips)
        out[method] = summarise(scores[SPLIT], ecfg) | {"lpips_computed": lpips is not None}
    return out
