"""The camera chain: ArUco markers in images -> the motion plane -> the closed loop.

Frames are rendered with OpenCV: the markers of Ex. 3a closed loop's target and
obstacles at their true positions (the scenario's motion laws), seen through a
known homography with a mild perspective, blurred (sigma 0.8 px) and with pixel
noise (sigma 4). The tests needing OpenCV skip without the ``camera`` extra;
the scenario-section tests run everywhere.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

import pursuit_ocp as po
from pursuit_ocp.cli.camera import main as camera_main
from pursuit_ocp.cli.solve import main as solve_main

ROOT = Path(__file__).resolve().parents[1]
BASE = ROOT / "scenarios" / "ex3a-closed-loop-12.yaml"
SIZE = (520, 720)  # px, about 200 px/m over a 2.6 m x 3.6 m field
IDS = {"target": 1, "static": 2, "moving": 3}


def true_homography() -> np.ndarray:
    """Image -> plane: 200 px/m, image v down (a mirror), a mild perspective."""
    s = 200.0
    flat = np.array([[1 / s, 0.0, -1.4], [0.0, -1 / s, 4.1], [0.0, 0.0, 1.0]])
    tilt = np.array([[1.0, 0.04, 0.0], [0.02, 1.0, 0.0], [4e-5, 2e-5, 1.0]])
    h = flat @ np.linalg.inv(tilt)
    return h / h[2, 2]


def camera_dict(**extra) -> dict:
    data = yaml.safe_load(BASE.read_text())
    data["camera"] = {
        "dictionary": "DICT_4X4_50",
        "markers": {"target": 1, "obstacles": {"static": 2, "moving": 3}},
        "homography": true_homography().tolist(),
        "marker_size": 0.14,
        **extra,
    }
    return data


def write(data: dict, path: Path) -> Path:
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.fixture(scope="module")
def cv2():
    return pytest.importorskip("cv2")


@pytest.fixture(scope="module")
def recording(cv2, tmp_path_factory):
    """The scenario file, the frame folder and the true centres of every frame."""
    root = tmp_path_factory.mktemp("recording")
    path = write(camera_dict(), root / "ex3a-camera.yaml")
    scenario = po.load_scenario(path)
    from pursuit_ocp.camera import render_mission_frames

    truth = render_mission_frames(scenario, root / "frames", SIZE)
    return path, root / "frames", {(round(t, 3), mid): p for t, d in truth for mid, p in d.items()}


def errors(records, truth) -> np.ndarray:
    """(n, 2) plane errors of measurement records against the true centres, m."""
    return np.array(
        [[r["x"], r["y"]] - truth[(round(r["t"], 3), r["marker"])] for r in records]
    ).reshape(-1, 2)


# ------------------------------------------------------------------ detection and replay


def test_detection_and_homography_recover_the_plane_positions_to_1_cm(recording):
    from pursuit_ocp.camera import FrameSource, open_frames

    path, frames, truth = recording
    source = FrameSource(po.load_scenario(path), open_frames(frames))
    source.take(1e9)
    assert source.summary()["detections"] == len(truth) == 63  # 21 frames x 3 markers
    err = errors(source.records, truth)
    assert np.sqrt(np.mean(np.sum(err**2, axis=1))) <= 0.01
    assert all(0 <= r["residual"] < 0.01 for r in source.records)


def test_replay_flies_the_closed_loop_like_the_simulated_camera(recording, tmp_path, capsys):
    path, frames, truth = recording
    assert (
        solve_main([str(path), "--frames", str(frames), "--json", str(tmp_path / "replay.json")])
        == 0
    )
    assert "camera  " in capsys.readouterr().out
    replay = json.loads((tmp_path / "replay.json").read_text())
    ms = replay["measurements"]
    assert ms and set(ms[0]) >= {"t", "marker", "x", "y", "residual"}
    std = float(np.sqrt(np.mean(errors(ms, truth) ** 2)))  # per axis, m
    simulated = camera_dict()
    simulated["robot"]["camera_std"] = std
    run = po.run_mission(po.scenario_from_dict(simulated))
    assert replay["outcome"] == run.outcome == "ok"
    assert replay["metrics"]["rmste"] == pytest.approx(run.metrics.rmste, rel=0.05)


def test_a_pursuer_marker_is_reported_alongside(cv2, tmp_path, capsys):
    from pursuit_ocp.camera import render_mission_frames

    data = camera_dict()
    data["camera"]["markers"]["pursuer"] = 0
    path = write(data, tmp_path / "s.yaml")
    start = data["pursuer"]["start"]
    render_mission_frames(
        po.load_scenario(path),
        tmp_path / "frames",
        SIZE,
        pursuer=lambda t: (start[0] - 0.1 * t, start[1] + 0.1 * t, 0.3),
    )
    assert (
        solve_main(
            [str(path), "--frames", str(tmp_path / "frames"), "--json", str(tmp_path / "r.json")]
        )
        == 0
    )
    assert "pursuer marker seen in" in capsys.readouterr().out
    seen = [
        m
        for m in json.loads((tmp_path / "r.json").read_text())["measurements"]
        if m["kind"] == "pursuer"
    ]
    assert seen and all(m["marker"] == 0 and abs(m["heading"] - 0.3) < 0.05 for m in seen)


def test_duplicates_dropped_unreadable_skipped_missing_markers_go_stale(cv2, tmp_path):
    from pursuit_ocp.camera import FrameSource, open_frames, render_frame

    scenario = po.scenario_from_dict(camera_dict())
    laws = {
        1: scenario.target.motion,
        2: scenario.obstacles[0].motion,
        3: scenario.obstacles[1].motion,
    }
    folder = tmp_path / "frames"
    folder.mkdir()
    for k in range(6):
        t = 0.4 * k
        markers = {
            mid: (*law.position(t), 0.0) for mid, law in laws.items() if not (mid == 3 and k >= 2)
        }  # 'moving' leaves after 0.4 s
        cv2.imwrite(str(folder / f"{int(t * 1000):06d}.png"), render_frame(scenario, markers, SIZE))
    two_ones = render_frame(
        scenario, {1: (*laws[1].position(2.4), 0.0), 2: (*laws[2].position(2.4), 0.0)}, SIZE
    )
    extra = render_frame(scenario, {1: (0.9, 3.8, 0.0)}, SIZE)  # a second marker 1
    cv2.imwrite(str(folder / "002400.png"), np.minimum(two_ones, extra))
    (folder / "002800.png").write_bytes(b"not a png")
    source = FrameSource(scenario, open_frames(folder))
    mission = po.run_mission(scenario, source=source)
    counts = source.summary()
    assert counts["frames"] == 8 and counts["unreadable"] == 1
    assert counts["duplicates_dropped"] == 2
    assert any("2 markers with id 1: all dropped" in e for e in source.events)
    stale = [e for e in mission.log if e.kind == "stale" and e.data["name"] == "moving"]
    assert len(stale) == 1
    assert mission.outcome in ("ok", "margin_violated", "missed", "solver_failed")


def test_a_video_file_and_the_live_code_path(cv2, recording, tmp_path):
    from pursuit_ocp.camera import (
        FrameSource,
        LiveSource,
        MarkerPosedRobot,
        open_frames,
        render_frame,
    )

    path, frames, truth = recording
    scenario = po.load_scenario(path)
    video = tmp_path / "run.avi"
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"MJPG"), 2.5, SIZE)
    for f in sorted(frames.iterdir()):
        writer.write(cv2.cvtColor(cv2.imread(str(f), cv2.IMREAD_GRAYSCALE), cv2.COLOR_GRAY2BGR))
    writer.release()
    source = FrameSource(scenario, open_frames(video))  # t = k / 2.5 s
    source.take(1e9)
    assert source.summary()["frames"] == 21
    assert np.sqrt(np.mean(np.sum(errors(source.records, truth) ** 2, axis=1))) <= 0.01
    # the live source reads cv2.VideoCapture(device); a video file takes the camera's place
    data = camera_dict()
    data["camera"]["markers"]["pursuer"] = 0
    posed = po.scenario_from_dict(data)
    clip = tmp_path / "live.avi"
    writer = cv2.VideoWriter(str(clip), cv2.VideoWriter_fourcc(*"MJPG"), 2.5, SIZE)
    frame = render_frame(
        posed,
        {0: (0.1, 1.5, 0.5), 1: (0.07, 0.96, 0.0), 2: (-0.5, 2.0, 0.0), 3: (-0.53, 1.26, 0.0)},
        SIZE,
    )
    writer.write(cv2.cvtColor(frame, cv2.COLOR_GRAY2BGR))
    writer.release()
    live = LiveSource(posed, str(clip))
    robot = MarkerPosedRobot(po.SimulatedUnicycle.from_scenario(posed), live)
    assert len(live.take(0.0)) == 4 and live.take(0.1) == []  # next one due at 0.4 s
    pose = robot.pose()  # heading: about 2 deg at 28 px per marker side
    assert np.hypot(pose[0] - 0.1, pose[1] - 1.5) < 0.01 and abs(pose[2] - 0.5) < 0.05
    live.close()


def test_frames_csv_and_bad_frame_input(recording, tmp_path, capsys):
    from pursuit_ocp.camera import open_frames

    path, frames, _ = recording
    listing = tmp_path / "listing"
    listing.mkdir()
    (listing / "a.png").write_bytes((frames / "000000.png").read_bytes())
    (listing / "b.png").write_bytes((frames / "000400.png").read_bytes())
    (listing / "frames.csv").write_text("file,t\na.png,0\nb.png,0.4\n")
    fr = open_frames(listing)
    assert fr.next()[:2] == (0.0, "a.png") and fr.peek_time() == 0.4
    (listing / "frames.csv").write_text("file,t\na.png,zero\n")
    no_camera = tmp_path / "plain.yaml"
    no_camera.write_text(BASE.read_text())
    for argv in (
        [str(path), "--frames", str(listing)],
        [str(path), "--frames", str(tmp_path / "nowhere")],
        [str(path), "--frames", str(frames), "--fps", "5"],
        [str(path), "--fps", "5"],
        [str(no_camera), "--frames", str(frames)],
        [str(ROOT / "scenarios" / "ex1-static-obstacle.yaml"), "--frames", "x"],
    ):
        assert solve_main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("pursuit-solve: "), (argv, err)


# ------------------------------------------------------------------ calibration and markers


def test_calibration_from_exact_pairs_matches_the_true_homography(cv2, tmp_path, capsys):
    h = true_homography()
    uv = np.array([[20.0, 30.0], [500.0, 40.0], [480.0, 700.0], [30.0, 690.0], [260, 350]])
    xy = po_apply(h, uv)
    pairs = tmp_path / "pairs.csv"
    pairs.write_text(
        "u,v,x,y\n"
        + "".join(f"{a:.17g},{b:.17g},{c:.17g},{d:.17g}\n" for (a, b), (c, d) in zip(uv, xy))
    )
    image = tmp_path / "frame.png"
    cv2.imwrite(str(image), np.full((SIZE[1], SIZE[0]), 128, np.uint8))
    out = tmp_path / "camera.yaml"
    assert camera_main(["calibrate", str(image), "--points", str(pairs), "--out", str(out)]) == 0
    assert "reprojection error" in capsys.readouterr().out
    fitted = np.array(yaml.safe_load(out.read_text())["camera"]["homography"])
    np.testing.assert_allclose(fitted / fitted[2, 2], h / h[2, 2], atol=1e-6, rtol=0)
    # every entry, the small perspective ones too, to 1e-9 of itself (exact pairs: ~1e-15)
    np.testing.assert_allclose(fitted / fitted[2, 2], h / h[2, 2], rtol=1e-9, atol=0)
    # the scenario's calibration key fits the same homography
    data = camera_dict()
    del data["camera"]["homography"]
    data["camera"]["calibration"] = np.c_[uv, xy].tolist()
    got = np.array(po.scenario_from_dict(data).camera.homography)
    np.testing.assert_allclose(got, h / h[2, 2], atol=1e-6, rtol=0)
    np.testing.assert_allclose(got, h / h[2, 2], rtol=1e-9, atol=0)


def po_apply(h, uv):
    q = np.c_[uv, np.ones(len(uv))] @ h.T
    return q[:, :2] / q[:, 2:]


@pytest.mark.parametrize(
    "rows",
    [
        "1,2,0,0\n3,4,1,0\n5,9,0,1\n",  # 3 pairs
        "0,0,0,0\n10,10,1,1\n20,20,2,2\n30,30,3,3\n",  # collinear
        "0,0,0,0\n10,0,1,0\n20,0,2,0\n0,10,0,1\n",  # 3 of 4 collinear
        "0,0,0,0\n10,0,1,0\n10,x,1,1\n0,10,0,1\n",  # not a number
    ],
)
def test_degenerate_calibration_is_one_line_exit_2(cv2, rows, tmp_path, capsys):
    pairs = tmp_path / "pairs.csv"
    pairs.write_text("u,v,x,y\n" + rows)
    image = tmp_path / "frame.png"
    cv2.imwrite(str(image), np.full((100, 100), 128, np.uint8))
    assert camera_main(["calibrate", str(image), "--points", str(pairs)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("pursuit-camera: ")


def test_markers_are_written_and_detected(cv2, tmp_path, capsys):
    from pursuit_ocp.camera import MarkerDetector

    assert (
        camera_main(["markers", "--ids", "0-2,7", "--out", str(tmp_path), "--pixels", "120"]) == 0
    )
    capsys.readouterr()
    cam = po.scenario_from_dict(camera_dict()).camera
    for mid in (0, 1, 2, 7):
        image = cv2.imread(str(tmp_path / f"marker-{mid}.png"), cv2.IMREAD_GRAYSCALE)
        assert [i for i, _ in MarkerDetector(cam).detect(image)] == [mid]
    assert camera_main(["markers", "--ids", "0-60", "--out", str(tmp_path)]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


# ------------------------------------------------------------------ the scenario section


@pytest.mark.parametrize(
    "change, where",
    [
        (
            {"markers": {"target": 1, "obstacles": {"static": 1, "moving": 3}}},
            "camera.markers.obstacles.static",
        ),
        (
            {"markers": {"target": 1, "pursuer": 3, "obstacles": {"static": 2, "moving": 3}}},
            "camera.markers.obstacles.moving",
        ),
        ({"markers": {"target": 1, "obstacles": {"statik": 2}}}, "camera.markers.obstacles.statik"),
        ({"markers": {"target": -1}}, "camera.markers.target"),
        ({"markers": {"target": 50}}, "camera.markers.target"),
        ({"dictionary": "DICT_4X4_49"}, "camera.dictionary"),
        ({"homography": [[1, 0, 0], [0, 1, 0], [1, 0, 0]]}, "camera.homography"),
        ({"homography": [[1, 0], [0, 1]]}, "camera.homography"),
        (
            {"calibration": [[0, 0, 0, 0], [1, 0, 1, 0], [0, 1, 0, 1], [1, 1, 1, 1]]},
            "camera.homography",
        ),  # both given
        ({"marker_size": 0}, "camera.marker_size"),
        ({"distortion": [0.1, 0, 0, 0]}, "camera.distortion"),
        ({"intrinsics": [[-1, 0, 1], [0, 1, 1], [0, 0, 1]]}, "camera.intrinsics"),
        ({"lens": 1}, "camera.lens"),
    ],
)
def test_bad_camera_sections_name_the_key(change, where, tmp_path, capsys):
    data = camera_dict()
    data["camera"].update(change)
    with pytest.raises(po.ScenarioError) as exc:
        po.scenario_from_dict(data)
    assert exc.value.key_path == where
    assert solve_main([str(write(data, tmp_path / "bad.yaml"))]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_camera_section_defaults_and_schema():
    pytest.importorskip("jsonschema")
    from jsonschema import Draft202012Validator

    from pursuit_ocp.scenario.schema import scenario_schema

    scenario = po.load_scenario(BASE)
    assert scenario.camera is None and scenario.controller.stale_after == 1.2
    validator = Draft202012Validator(scenario_schema())
    assert not list(validator.iter_errors(camera_dict()))
    both = camera_dict(calibration=[[0, 0, 0, 0], [1, 0, 1, 0], [0, 1, 0, 1], [1, 1, 1, 1]])
    assert list(validator.iter_errors(both))
    data = camera_dict(
        intrinsics=[[500, 0, 260], [0, 500, 360], [0, 0, 1]], distortion=[0.01, 0, 0, 0, 0]
    )
    assert po.scenario_from_dict(data).camera.distortion == (0.01, 0.0, 0.0, 0.0, 0.0)


def test_the_core_imports_and_runs_without_opencv():
    code = (
        "import sys; sys.modules['cv2'] = None\n"
        "import pursuit_ocp, pursuit_ocp.camera\n"
        "from pursuit_ocp.cli.solve import main\n"
        f"sys.exit(main([{str(ROOT / 'scenarios' / 'ex1-static-obstacle.yaml')!r}]))\n"
    )
    assert (
        subprocess.run([sys.executable, "-c", code], capture_output=True, cwd=ROOT).returncode == 0
    )
    code = (
        "import sys; sys.modules['cv2'] = None\n"
        "from pursuit_ocp.cli.camera import main\n"
        "sys.exit(main(['markers', '--out', 'x']))\n"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert run.returncode == 2 and "pip install 'pursuit-ocp[camera]'" in run.stderr
    assert len(run.stderr.strip().splitlines()) == 1
