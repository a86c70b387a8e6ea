"""The Python module against the command line: the same sequences give the same tracks, byte
for byte in MOTChallenge rows; bad arrays and bad configuration values raise clear errors.

Run by ctest (python_tests) with PYTHONPATH=build/python and EGOTRACK_CLI set."""

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

import egotrack

CLI = os.environ.get("EGOTRACK_CLI", "")


def run_cli(*args):
    return subprocess.run([CLI, "-q", *map(str, args)], capture_output=True, text=True)


def mot_row(frame, t):
    left, top, width, height = t.box
    # MotWriter's format: boxes with 2 decimals, confidence with 4.
    return f"{frame},{t.id},{left:.2f},{top:.2f},{width:.2f},{height:.2f},{t.confidence:.4f},-1,-1,-1\n"


# Three generated sequences: different camera motions, sizes and seeds.
SEQUENCES = [
    ("pan", ["--camera", "pan", "--size", "160x120", "--seed", "3", "--objects", "2"]),
    ("shake", ["--camera", "shake", "--size", "192x144", "--seed", "7", "--objects", "3"]),
    ("zoom", ["--camera", "zoom", "--size", "160x120", "--seed", "11", "--objects", "2"]),
]


@pytest.fixture(scope="session")
def sequences(tmp_path_factory):
    if not CLI:
        pytest.skip("EGOTRACK_CLI not set (the egotrack program is not built)")
    root = tmp_path_factory.mktemp("seqs")
    out = {}
    for name, flags in SEQUENCES:
        r = run_cli("synth", root / name, "--frames", "14", *flags)
        assert r.returncode == 0, r.stderr
        out[name] = root / name
    return out


def cli_tracks(seq, tmp_path):
    r = run_cli("track", seq, "-o", tmp_path, "--no-video")
    assert r.returncode == 0, r.stderr
    return (tmp_path / "tracks.txt").read_text()


@pytest.mark.parametrize("name", [s[0] for s in SEQUENCES])
def test_cli_and_python_give_identical_tracks(sequences, name, tmp_path):
    seq = sequences[name]
    expected = cli_tracks(seq, tmp_path)
    assert expected.count("\n") > 0, "the sequence gives no confirmed track: the comparison would be empty"

    tracker = egotrack.Tracker()
    rows = []
    for frame in egotrack.FrameSequence(seq):
        result = tracker.process(frame)
        rows += [mot_row(result.frame, t) for t in result.confirmed()]
    assert "".join(rows) == expected

    # The same frames as NumPy arrays (BGR, as cv2.imread gives them) give the same tracks.
    tracker = egotrack.Tracker()
    rows = []
    for frame in egotrack.FrameSequence(seq):
        result = tracker.process(np.array(frame.color), index=frame.index)
        rows += [mot_row(result.frame, t) for t in result.confirmed()]
    assert "".join(rows) == expected


def test_backfill_rows_match_the_cli(sequences, tmp_path):
    # tracks.backfill: the CLI writes a track's tentative boxes after the frame that confirms it.
    r = run_cli("track", sequences["shake"], "-o", tmp_path, "--no-video", "--set", "tracks.backfill=10")
    assert r.returncode == 0, r.stderr
    expected = (tmp_path / "tracks.txt").read_text()
    tracker = egotrack.Tracker({"tracks": {"backfill": 10}})
    rows, filled = [], 0
    for frame in egotrack.FrameSequence(sequences["shake"]):
        result = tracker.process(frame)
        rows += [mot_row(result.frame, t) for t in result.confirmed()]
        for f, i, (left, top, width, height), conf in result.backfill:
            assert f < result.frame
            rows.append(f"{f},{i},{left:.2f},{top:.2f},{width:.2f},{height:.2f},{conf:.4f},-1,-1,-1\n")
            filled += 1
    assert filled > 0, "no track was backfilled: the comparison would not test it"
    assert "".join(rows) == expected


def test_result_fields(sequences):
    tracker = egotrack.Tracker({"filter": {"seed": 1}})
    frames = list(egotrack.FrameSequence(sequences["pan"], last=6))
    assert [f.index for f in frames] == [1, 2, 3, 4, 5, 6]
    assert frames[0].color.shape == (120, 160, 3) and frames[0].color.dtype == np.uint8
    assert frames[0].gray.shape == (120, 160)
    first = tracker.process(frames[0])
    assert first.first and first.frame == 1
    r = None
    for f in frames[1:]:
        r = tracker.process(f)
    assert not r.first
    assert r.ego.ok and r.ego.inliers > 0
    H = r.ego.H_cur_prev
    assert H.shape == (3, 3) and abs(H[2, 2] - 1.0) < 1e-9
    p = r.particles
    assert p.ndim == 2 and p.shape[1] == 5 and p.shape[0] > 0 and p.dtype == np.float32
    assert abs(float(p[:, 2].sum()) - 1.0) < 1e-3  # weights are normalised
    for t in r.tracks:
        assert len(t.box) == 4 and len(t.velocity) == 2 and 0.0 <= t.confidence <= 1.0
    for c in r.clusters:
        assert c.covariance.shape == (2, 2) and c.num_particles > 0

    image = egotrack.render(frames[-1], r, panels=True)
    assert image.dtype == np.uint8 and image.ndim == 3 and image.shape[2] == 3
    overlay = egotrack.render(frames[-1], r)
    assert overlay.shape[1] * 3 == image.shape[1]  # three panels side by side
    nxt = tracker.process(frames[-1].color.copy(), index=7)
    with pytest.raises(ValueError, match="newest frame"):
        egotrack.render(frames[-1], r, panels=True)  # its evidence is gone
    assert nxt.frame == 7


def test_grey_arrays_are_accepted(sequences):
    tracker = egotrack.Tracker()
    for f in egotrack.FrameSequence(sequences["pan"], last=3):
        r = tracker.process(np.array(f.gray))
    assert r.frame == 3 and r.ego.ok


@pytest.mark.parametrize(
    "array, error, text",
    [
        (np.zeros((120, 160, 3), np.float32), TypeError, "uint8"),
        (np.zeros((120, 160, 4), np.uint8), ValueError, "4 channels"),
        (np.zeros((120, 320, 3), np.uint8)[:, ::2], ValueError, "C-contiguous"),
        (np.zeros((0, 160, 3), np.uint8), ValueError, "empty"),
        (np.zeros((2, 120, 160, 3), np.uint8), ValueError, "4 dimensions"),
    ],
    ids=["float32", "4-channels", "non-contiguous", "empty", "4-d"],
)
def test_bad_arrays_raise_clear_errors(array, error, text):
    tracker = egotrack.Tracker()
    with pytest.raises(error, match=text):
        tracker.process(array)


def test_frames_of_changing_size_raise():
    tracker = egotrack.Tracker()
    tracker.process(np.zeros((120, 160), np.uint8))
    with pytest.raises(egotrack.InputError, match="differs"):
        tracker.process(np.zeros((100, 160), np.uint8))


def test_config_mirrors_the_keys():
    c = egotrack.Config()
    assert c.filter.n_max == 5000 and isinstance(c.filter.n_max, int)
    c.filter.n_max = 8000
    assert c["filter.n_max"] == 8000
    c.ego.kind = "ransac"
    assert c.ego.kind == "ransac"
    assert set(egotrack.Config.all_keys()) >= {"filter.n_max", "ego.kind", "render.panels"}
    assert "n_max" in dir(c.filter)
    assert "filter" in c.to_dict() and c.to_dict()["filter"]["n_max"] == 8000
    assert "n_max: 8000" in c.to_yaml()
    with pytest.raises(ValueError, match="filter.n_max"):
        c.filter.n_max = -3
    with pytest.raises(ValueError, match="ego.kind"):
        c.ego.kind = "no-such-estimator"
    with pytest.raises(ValueError, match="filter.n_max"):
        c.filter.n_max = "many"
    with pytest.raises(AttributeError, match="filter.n_maxx"):
        c.filter.n_maxx = 1
    assert c.filter.n_max == 8000  # a refused value leaves the key as it was
    t = egotrack.Tracker(c)
    assert t.config.filter.n_max == 8000 and t.estimator == "ransac"
    assert egotrack.Config.describe("filter.n_max")["doc"]


def test_config_from_dict_yaml_and_errors(tmp_path):
    assert egotrack.Tracker({"filter.n_max": 7000}).config.filter.n_max == 7000
    assert egotrack.Tracker({"filter": {"n_min": 100, "n_max": 900}}).config.filter.n_min == 100
    yaml = tmp_path / "c.yaml"
    yaml.write_text("filter:\n  n_max: 6000\n")
    assert egotrack.Tracker(str(yaml)).config.filter.n_max == 6000
    assert egotrack.Tracker(yaml).config.filter.n_max == 6000
    with pytest.raises(ValueError, match="filter.n_max"):
        egotrack.Tracker({"filter": {"n_max": 0}})
    with pytest.raises(ValueError, match="unknown key"):
        egotrack.Tracker({"filter": {"n_maxx": 10}})
    with pytest.raises(TypeError):
        egotrack.Tracker(42)


def test_evaluate_matches_the_cli(sequences, tmp_path):
    seq = sequences["pan"]
    cli_tracks(seq, tmp_path)
    r = run_cli("eval", "--gt", seq / "gt.txt", "--tracks", tmp_path / "tracks.txt", "--json")
    assert r.returncode == 0, r.stderr
    expected = json.loads(r.stdout)
    got = egotrack.evaluate(seq / "gt.txt", tmp_path / "tracks.txt")
    for key in ("detection", "objects", "mot", "frames", "ignored_gt", "ignored_results"):
        assert got[key] == expected[key], key
    rows = egotrack.read_mot(tmp_path / "tracks.txt")
    assert egotrack.evaluate(seq / "gt.txt", rows)["mot"] == expected["mot"]


def test_help_is_useful():
    doc = egotrack.Tracker.__doc__ + egotrack.Tracker.process.__doc__
    assert "config" in doc and "BGR" in doc and "ValueError" in doc
    assert "docs/python.md" in egotrack.__doc__


def test_frame_sequence_works_at_the_working_size(tmp_path):
    # Wide input comes at the command line's working size (working_width, 640 px) unless told
    # otherwise, with the scale that carries boxes back to the input's pixels.
    if not CLI:
        pytest.skip("EGOTRACK_CLI not set (the egotrack program is not built)")
    r = run_cli("synth", tmp_path / "wide", "--frames", "3", "--size", "800x600", "--seed", "2")
    assert r.returncode == 0, r.stderr
    scaled = egotrack.FrameSequence(tmp_path / "wide")
    first = next(iter(scaled))
    assert first.gray.shape == (480, 640)
    assert scaled.to_input_scale == pytest.approx((800 / 640, 600 / 480))
    kept = egotrack.FrameSequence(tmp_path / "wide", max_width=0)
    assert next(iter(kept)).gray.shape == (600, 800)
