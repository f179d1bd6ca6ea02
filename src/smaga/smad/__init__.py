"""SMAD: the secondary-motion-aware GNN deformer (docs/smad.md). `graph_network` is the learned core;
`simulator` wraps it with features, normalisation, integration and decoding.

The public API (what experiments and other stages may import; `smaga train-smad` is the stage):
    sim = build_model(cfg.smad, graph, subject, [c.clip for c in train_clips(subject, "cpu")], seed, "cpu")
    frames = rollout_sequence(sim, clip_of(subject, seq, "cpu").drv)   # NodeGaussians per frame, from rest
    for g in rollout_stream(sim, drv): ...                              # the same, one frame at a time
    vm, K, w, h = camera_tensors(subject.cameras(), ["cam00"], seq.frames, "cpu")  # K [F, C, 3, 3] per frame
    images = render_frames(frames, vm, K, w, h, cfg.render)             # [F, C, H, W, 3] through smaga.render
    x_drv = node_positions(sim.x_nodes(), sim.skinning_weights(), drv, frames)  # [F, M, 3] skeleton-driven
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from smaga._lazy import lazy_exports

if TYPE_CHECKING:
    from smaga.smad.data import Clip, build_model, camera_tensors, clip_of
    from smaga.smad.driving import Driving, make_driving, node_positions, second_difference
    from smaga.smad.render_nodes import render_frames
    from smaga.smad.rollout import rollout_sequence, rollout_stream
    from smaga.smad.simulator import NodeGaussians, Smad, State
    from smaga.smad.train import TrainClip, train_clips

__all__, __getattr__ = lazy_exports(__name__, {
    "data": ("Clip", "build_model", "camera_tensors", "clip_of"),
    "driving": ("Driving", "make_driving", "node_positions", "second_difference"),  # a sequence's skeleton-driven node motion
    "render_nodes": ("render_frames",),
    "rollout": ("rollout_sequence", "rollout_stream"),
    "simulator": ("NodeGaussians", "Smad", "State"),
    "train": ("TrainClip", "train_clips"),
})
