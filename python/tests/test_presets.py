"""Presets: realtime by default, quality and paper one key away, applied before the other keys."""

import numpy as np
import pytest

import confmap

CAMERA = {"fx": 120.0, "fy": 120.0, "cx": 79.5, "cy": 59.5, "width": 160, "height": 120}


def test_the_defaults_are_the_realtime_preset_and_name_it():
    realtime = confmap.default_options("mapper")
    assert realtime["preset"] == "realtime"
    assert realtime["stereo"]["sgbm"]["mode"] == "census"
    quality = confmap.default_options("mapper", preset="quality")
    assert quality["stereo"]["sgbm"]["mode"] == "3way"
    assert quality["stereo"]["confidence"]["cosine_exponent"] > 0
    paper = confmap.default_options("mapper", "paper")
    assert paper["stereo"]["matcher"] == "raft"
    assert paper["tsdf"]["weight_update"] == "average"
    with pytest.raises(confmap.Error, match="preset"):
        confmap.default_options("mapper", "fastest")


def test_a_mapper_applies_the_preset_before_the_keys_beside_it():
    mapper = confmap.Mapper({"preset": "quality", "stereo": {"sgbm": {"num_disparities": 32}}}, CAMERA, 0.1)
    assert mapper.options["stereo"]["sgbm"]["mode"] == "3way"
    assert mapper.options["stereo"]["sgbm"]["num_disparities"] == 32
    # A key beside the preset overrides what the preset set.
    census = confmap.Mapper({"preset": "quality", "stereo": {"sgbm": {"mode": "census"}}}, CAMERA, 0.1)
    assert census.options["stereo"]["sgbm"]["mode"] == "census"
    # Control: no preset is the realtime one.
    assert confmap.Mapper(None, CAMERA, 0.1).options["stereo"]["sgbm"]["mode"] == "census"


def test_the_paper_preset_without_a_checkpoint_is_refused_by_name():
    with pytest.raises(confmap.Error, match="raft.weights"):
        confmap.Mapper({"preset": "paper"}, CAMERA, 0.1)


def test_the_presets_give_different_stereo_on_one_pair():
    rng = np.random.default_rng(3)
    left = (rng.random((CAMERA["height"], CAMERA["width"])) * 255).astype(np.uint8)
    right = np.roll(left, -8, axis=1)  # a fronto-parallel plane at 8 px
    out = {}
    for preset in ("realtime", "quality"):
        out[preset] = confmap.stereo(left, right, CAMERA, 0.1, {"preset": preset, "sgbm": {"num_disparities": 32}})
        d = out[preset]["disparity"][:, 40:-8]
        assert np.nanmedian(d) == pytest.approx(8.0, abs=0.25), preset
    # The quality preset's confidence has the paper's cosine in it; the realtime one's does not.
    both = np.isfinite(out["quality"]["confidence"]) & np.isfinite(out["realtime"]["confidence"])
    assert both.sum() > 1000
    assert not np.allclose(out["quality"]["confidence"][both], out["realtime"]["confidence"][both])
