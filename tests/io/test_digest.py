"""The content digest that keys the train stages' checkpoints."""

from smaga.io.digest import content_digest


def _tree(root):
    (root / "frames").mkdir(parents=True)
    (root / "frames" / "00000.png").write_bytes(b"pixels")
    (root / "splits.json").write_text("{}")
    (root / "gt").mkdir()
    (root / "gt" / "body.npy").write_bytes(b"truth")
    return root


def test_digest_follows_content_and_names_not_gt(tmp_path):
    root = _tree(tmp_path / "a")
    base = content_digest(root)
    assert content_digest(_tree(tmp_path / "b")) == base  # the same content elsewhere
    (root / "gt" / "body.npy").write_bytes(b"other truth")
    assert content_digest(root) == base  # ground truth never keys training
    (root / "frames" / "00000.png").write_bytes(b"pixelz")
    changed = content_digest(root)
    assert changed != base
    (root / "frames" / "00000.png").rename(root / "frames" / "00001.png")
    assert content_digest(root) not in (base, changed)  # a renamed frame is another input


def test_digest_of_several_inputs_depends_on_each(tmp_path):
    root = _tree(tmp_path / "a")
    graph = tmp_path / "graph.npz"
    graph.write_bytes(b"nodes")
    both = content_digest(graph, root)
    graph.write_bytes(b"other nodes")
    assert content_digest(graph, root) != both
