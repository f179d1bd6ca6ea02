"""Every ablation switch changes the computation in the way its paper row says."""

from __future__ import annotations

import math

import pytest
import torch

from smaga.errors import SmagaError
from smaga.smad.losses import regularisers, total_loss
from smaga.smad.rollout import rollout
from tests.helpers.smad_scene import make_sim, randomise_outputs, small_config, spin_driving

DRV = spin_driving(10)


def _moving_state(sim, seed=0):
    """A state part-way through a rollout with non-zero residual, velocity and history."""
    g = torch.Generator().manual_seed(seed)
    st = sim.initial_state(4)
    st.r = 0.02 * torch.randn(st.r.shape, generator=g)
    st.u = 0.2 * torch.randn(st.u.shape, generator=g)
    st.hist = 0.2 * torch.randn(st.hist.shape, generator=g)
    return st


def _accel(sim, st):
    with torch.no_grad():
        return sim.evaluate(DRV, st).accel


def _sim(**kw):
    sim = make_sim(small_config(**kw))
    randomise_outputs(sim)
    return sim


def test_b0_removes_the_velocity_inputs():
    on, off = _sim(tau_v=3), _sim(tau_v=0)
    for sim, depends in ((on, True), (off, False)):
        st = _moving_state(sim)
        st2 = _moving_state(sim)
        st2.hist = st2.hist + 1.0
        st2.u = st2.u + 1.0
        # the integrated pin-damper damps the state's velocity whatever tau_v: compare the network's part
        net, net2 = (_accel(sim, s) - sim._pin_damper(s).detach() for s in (st, st2))
        assert (not torch.allclose(net, net2, atol=1e-5)) == depends
    assert off.core.node_encoder[0].in_features == on.core.node_encoder[0].in_features - 9


def test_tau_v_sets_the_history_length():
    assert _sim(tau_v=7).initial_state().hist.shape[1] == 7


def test_a3_edge_features_see_rest_geometry():
    for flag in (True, False):
        sim = _sim(edge_features=flag)
        st = _moving_state(sim)
        a0 = _accel(sim, st)
        sim.rest_lengths.mul_(1.5)
        assert (not torch.allclose(a0, _accel(sim, st))) == flag


def test_a1_physics_regulariser_enters_the_loss():
    for flag in (True, False):
        sim = _sim(physics_reg=flag, adaptive_stiffness=False, pin_damper=flag)
        ro = rollout(sim, DRV, _moving_state(sim), 2, include_start=False)
        reg = regularisers(sim, ro)
        assert ("fd" in reg) == flag
        if flag:
            base = total_loss(sim.cfg, torch.tensor(0.0), reg)["total"]
            sim.cfg.lambda_fd *= 2
            assert float((total_loss(sim.cfg, torch.tensor(0.0), reg)["total"] - base).detach()) == pytest.approx(
                float(sim.cfg.lambda_fd / 2 * reg["fd"].detach()), rel=1e-5)


def test_a2_adaptive_stiffness_is_per_edge_and_per_node():
    ad, glob = _sim(adaptive_stiffness=True), _sim(adaptive_stiffness=False)
    M, E = ad.n_nodes, ad.senders.shape[0]
    assert ad.log_k_edge.shape == (E,) and ad.log_k_pin.shape == (M,) and glob.log_k_edge.shape == (1,)
    st = _moving_state(ad)
    a0 = _accel(ad, st)
    with torch.no_grad():
        ad.log_k_edge[:5] += 1.0  # k_ij is an edge feature: stiffening some edges changes the messages
    assert not torch.allclose(a0, _accel(ad, st))
    ev = ad.evaluate(DRV, st)
    t0 = ad.fd_target(st, ev).detach()
    with torch.no_grad():
        ad.log_k_pin[0] += 1.0
    t1 = ad.fd_target(st, ev).detach()
    assert not torch.allclose(t0[0], t1[0]) and torch.allclose(t0[1:], t1[1:])


def test_a4_latent_code_is_per_node():
    sim = _sim(latent_code=True)
    st = sim.initial_state(2)
    with torch.no_grad():
        h = sim.evaluate(DRV, st).h
        c0 = sim.gaussians(DRV, st, h).colours
        sim.codes[0] += 1.0
        c1 = sim.gaussians(DRV, st, h).colours
    assert not torch.allclose(c0[0], c1[0]) and torch.equal(c0[1:], c1[1:])
    assert _sim(latent_code=False).codes is None


def test_c0_none_keeps_the_driving_motion_and_mlp_passes_no_messages():
    none = _sim(deformer="none", physics_reg=False, pin_damper=False, adaptive_stiffness=False, edge_features=False,
                tau_v=0)
    assert torch.equal(_accel(none, _moving_state(none)), torch.zeros(none.n_nodes, 3))
    for kind, coupled in (("mlp", False), ("gnn", True)):
        sim = _sim(deformer=kind, edge_features=kind == "gnn")
        st = _moving_state(sim)
        st2 = _moving_state(sim)
        st2.r[1:] += 0.05  # move every node but node 0
        a, a2 = _accel(sim, st), _accel(sim, st2)
        assert (not torch.allclose(a[0], a2[0])) == coupled


def test_learn_skinning_and_physics_initialisation_are_read():
    assert _sim(learn_skinning=False).skin_logits is None
    assert _sim(learn_skinning=True).skin_logits.requires_grad
    cfg = small_config()
    cfg.physics.frequency_hz = 1.0
    sim = make_sim(cfg)
    assert float(sim.log_k_pin[0].detach()) == pytest.approx(math.log((2 * math.pi) ** 2))
    cfg.physics.damping_ratio = 0.5
    assert float(make_sim(cfg).log_gamma[0].detach()) == pytest.approx(math.log(2 * 0.5 * 2 * math.pi))


def test_model_sizes_are_read():
    cfg = small_config()
    cfg.model.steps, cfg.model.latent, cfg.model.pose_window = 3, 12, 2
    sim = make_sim(cfg)
    assert len(sim.core.update_fns) == 3 and sim.core.node_encoder[0].out_features == 12
    assert sim.pose_embed.window == 2
    assert sim.codes.shape[1] == cfg.model.latent_code and sim.pose_embed.net[-2].out_features == cfg.model.pose_latent
    cfg.model.mlp_layers = 1
    assert len([m for m in make_sim(cfg).core.decoder if isinstance(m, torch.nn.Linear)]) == 2


def test_same_seed_same_model_other_seed_differs():
    st = _moving_state(make_sim())
    a = [make_sim(seed=s) for s in (0, 0, 1)]
    for sim in a:
        randomise_outputs(sim)
    out = [_accel(sim, st) for sim in a]
    assert torch.equal(out[0], out[1]) and not torch.allclose(out[0], out[2])


@pytest.mark.parametrize("bad,match", [
    (dict(deformer="cnn"), "deformer"), (dict(integrator="rk4"), "integrator"), (dict(tau_v=-1), "tau_v"),
    (dict(physics_reg=False), "adaptive_stiffness"), (dict(deformer="mlp"), "edge_features"),
    (dict(deformer="none", edge_features=False), "deformer=none"), (dict(max_residual=0.0), "max_residual"),
    (dict(physics_reg=False, adaptive_stiffness=False), "pin_damper"), (dict(iso_saturation=-1.0), "iso_saturation"),
])
def test_contradictory_options_raise(bad, match):
    with pytest.raises(SmagaError, match=match):
        small_config(**bad).check()
