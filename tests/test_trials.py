"""Trial logs in: ROS 2 bags, CSV and runs as one tidy frame; every fault a one-line error."""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from toolbox.errors import ConfigError
from toolbox.trials import load_mapping, load_trial, load_trials

#: The shared trials: ``$SOSMC_TRIALS_DIR`` or ``../shared/data/trials`` beside the checkout.
SHARED = Path(
    os.environ.get("SOSMC_TRIALS_DIR", Path(__file__).resolve().parents[2] / "shared/data/trials")
)
needs_shared = pytest.mark.skipif(not SHARED.is_dir(), reason="shared trials not present")


def motion(n: int = 200, dt: float = 0.02) -> dict[str, np.ndarray]:
    """A consistent turn: yaw rate ramping up, heading its integral, a rudder ramp."""
    t = np.arange(n) * dt
    r = 0.1 * np.minimum(t, 1.0)
    psi = np.concatenate([[0.0], np.cumsum(0.5 * (r[1:] + r[:-1]) * dt)])
    delta_cmd = np.radians(10.0) * np.minimum(t / 0.5, 1.0)
    return {
        "t": t, "u": np.full(n, 1.5), "v": -0.05 * np.minimum(t, 1.0), "r": r, "psi": psi,
        "delta_cmd": delta_cmd, "delta": 0.98 * delta_cmd,
    }  # fmt: skip


def write_bag(path: Path, m: dict[str, np.ndarray], frames: str = "ned", **faults: object) -> Path:
    """A rosbag2 (MCAP) with odometry and fin joint states of motion ``m``.

    ``frames`` ``ned`` (ids ``ned``/``base_link_frd``) or ``enu`` (``odom``/
    ``base_link``, REP 103); ``faults``: ``swap`` (a stamp pair swapped), ``gap``
    (samples removed), ``joint`` (the rudder joint's name).
    """
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    T = ts.types
    n = m["t"].size
    ns = (m["t"] * 1e9).round().astype(np.int64) + 1_700_000_000 * 10**9
    keep = np.ones(n, bool)
    if faults.get("gap"):
        keep[50:80] = False
    log_ns = ns.copy()  # the receive times stay in order; the header stamps may not
    if faults.get("swap"):
        ns[[60, 61]] = ns[[61, 60]]
    enu = frames == "enu"
    yaw = 0.5 * math.pi - m["psi"] if enu else m["psi"]
    sign = -1.0 if enu else 1.0
    joint = str(faults.get("joint", "rudder"))
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        odo = w.add_connection("/nav/odometry", "nav_msgs/msg/Odometry", typestore=ts)
        cmd = w.add_connection("/fins/command", "sensor_msgs/msg/JointState", typestore=ts)
        state = w.add_connection("/fins/state", "sensor_msgs/msg/JointState", typestore=ts)
        for k in np.flatnonzero(keep):
            stamp = T["builtin_interfaces/msg/Time"](
                sec=int(ns[k] // 10**9), nanosec=int(ns[k] % 10**9)
            )
            head = T["std_msgs/msg/Header"]
            q = T["geometry_msgs/msg/Quaternion"](
                x=0.0, y=0.0, z=math.sin(yaw[k] / 2), w=math.cos(yaw[k] / 2)
            )
            v3 = T["geometry_msgs/msg/Vector3"]
            msg = T["nav_msgs/msg/Odometry"](
                header=head(stamp=stamp, frame_id="odom" if enu else "ned"),
                child_frame_id="base_link" if enu else "base_link_frd",
                pose=T["geometry_msgs/msg/PoseWithCovariance"](
                    pose=T["geometry_msgs/msg/Pose"](
                        position=T["geometry_msgs/msg/Point"](x=0.0, y=0.0, z=0.0), orientation=q
                    ),
                    covariance=np.zeros(36),
                ),
                twist=T["geometry_msgs/msg/TwistWithCovariance"](
                    twist=T["geometry_msgs/msg/Twist"](
                        linear=v3(x=m["u"][k], y=sign * m["v"][k], z=0.0),
                        angular=v3(x=0.0, y=0.0, z=sign * m["r"][k]),
                    ),
                    covariance=np.zeros(36),
                ),
            )
            w.write(odo, int(log_ns[k]), ts.serialize_cdr(msg, "nav_msgs/msg/Odometry"))
            for conn, col in ((cmd, "delta_cmd"), (state, "delta")):
                js = T["sensor_msgs/msg/JointState"](
                    header=head(stamp=stamp, frame_id="base_link"), name=[joint, "stern"],
                    position=np.array([m[col][k], 0.0]), velocity=np.zeros(0), effort=np.zeros(0),
                )  # fmt: skip
                w.write(conn, int(log_ns[k]), ts.serialize_cdr(js, "sensor_msgs/msg/JointState"))
    return path


def write_csv(path: Path, m: dict[str, np.ndarray], **rename: str) -> Path:
    cols = {"t_s": "t", "u_m_s": "u", "v_m_s": "v", "r_rad_s": "r", "psi_rad": "psi",
            "delta_cmd_rad": "delta_cmd", "delta_rad": "delta"}  # fmt: skip
    frame = pd.DataFrame({rename.get(k, k): m[v] for k, v in cols.items()})
    frame.to_csv(path, index=False)
    return path


@pytest.fixture(autouse=True)
def _no_cache(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("SOSMC_TRIAL_CACHE", "0")


def test_bag_and_csv_give_the_same_trial(tmp_path: Path) -> None:
    m = motion()
    bag = load_trial(write_bag(tmp_path / "b", m))
    csv = load_trial(write_csv(tmp_path / "c.csv", m))
    for col in ("t", "u", "v", "r", "psi", "delta_cmd", "delta"):
        assert np.allclose(bag.frame[col], m[col], atol=1e-12), col
        assert np.allclose(csv.frame[col], m[col], atol=1e-12), col
    assert bag.metadata["frames"]["world"] == "ned" and bag.metadata["format"] == "ros2"


def test_enu_flu_bag_reads_as_ned_frd(tmp_path: Path) -> None:
    m = motion()
    trial = load_trial(write_bag(tmp_path / "enu", m, frames="enu"))
    assert trial.metadata["frames"]["world"] == "enu" and trial.metadata["frames"]["body"] == "flu"
    assert np.allclose(trial.frame["psi"], m["psi"], atol=1e-9)
    assert np.allclose(trial.frame["r"], m["r"]) and np.allclose(trial.frame["v"], m["v"])


def test_bag_faults_are_one_line_errors(tmp_path: Path) -> None:
    m = motion()
    cases = {
        "not increasing at sample": write_bag(tmp_path / "swap", m, swap=True),
        "gap of": write_bag(tmp_path / "gap", m, gap=True),
        "no joint 'rudder'": write_bag(tmp_path / "joint", m, joint="fin3"),
    }
    for text, path in cases.items():
        with pytest.raises(ConfigError, match=text) as err:
            load_trial(path)
        assert "\n" not in str(err.value) and str(path) in str(err.value)


def test_mapping_names_missing_topic_and_field(tmp_path: Path) -> None:
    bag = write_bag(tmp_path / "b", motion())
    user = tmp_path / "map.toml"
    user.write_text('[bag.r]\ntopic = "/imu/data"\n')
    with pytest.raises(ConfigError, match=r"topic /imu/data \(for r\) is not in the bag"):
        load_trial(bag, user)
    user.write_text('[bag.r]\nfield = "twist.twist.angular.q"\n')
    with pytest.raises(ConfigError, match=r"has no field 'twist\.twist\.angular\.q'"):
        load_trial(bag, user)
    user.write_text('world_frame = "enu"\n')
    with pytest.raises(ConfigError, match="frame id 'ned' says NED"):
        load_trial(bag, user)


def test_mapping_is_strict(tmp_path: Path) -> None:
    user = tmp_path / "map.toml"
    user.write_text('[bag.psi]\ntopik = "/x"\n')
    with pytest.raises(ConfigError, match="unknown key 'topik'"):
        load_mapping(user)
    user.write_text('[bag.r]\nunit = "rpm"\n')
    with pytest.raises(ConfigError, match=r"bag\.r\.unit"):
        load_mapping(user)
    user.write_text('world_frame = "nwu"\n')
    with pytest.raises(ConfigError, match="world_frame"):
        load_mapping(user)


def test_csv_faults_are_one_line_errors(tmp_path: Path) -> None:
    m = motion()
    nan = dict(m, r=m["r"].copy())
    nan["r"][40] = np.nan
    deg = dict(m, psi=np.degrees(m["psi"]))
    deg_rate = dict(m, r=np.degrees(m["r"]))
    const = dict(m, delta_cmd=np.zeros_like(m["t"]))
    backwards = dict(m, t=m["t"].copy())
    backwards["t"][[30, 31]] = backwards["t"][[31, 30]]
    cases = [
        (write_csv(tmp_path / "nan.csv", nan), r"column r_rad_s \(r\) has 1 NaN"),
        (write_csv(tmp_path / "deg.csv", deg), r"disagree .*degrees"),
        (write_csv(tmp_path / "rate.csv", deg_rate), r"r_rad_s: \|value\| .* is the unit deg/s"),
        (write_csv(tmp_path / "const.csv", const), r"delta_cmd_rad \(delta_cmd\) is constant"),
        (write_csv(tmp_path / "back.csv", backwards), "not increasing at sample 31"),
        (write_csv(tmp_path / "short.csv", {k: v[:4] for k, v in m.items()}), "at least 10"),
        (write_csv(tmp_path / "sfx.csv", m, psi_rad="psi_deg"), "no column 'psi_rad'"),
    ]
    for path, text in cases:
        with pytest.raises(ConfigError, match=text) as err:
            load_trial(path)
        assert "\n" not in str(err.value)
    user = tmp_path / "map.toml"
    user.write_text('[csv.psi]\ncolumn = "psi_deg"\n')
    with pytest.raises(
        ConfigError, match=r"named in deg but the mapping says csv\.psi\.unit = 'rad'"
    ):
        load_trial(tmp_path / "sfx.csv", user)
    user.write_text('[csv.psi]\ncolumn = "psi_deg"\nunit = "deg"\n')
    ok = dict(m, psi=np.degrees(m["psi"]))
    trial = load_trial(write_csv(tmp_path / "ok.csv", ok, psi_rad="psi_deg"), user)
    assert np.allclose(trial.frame["psi"], m["psi"])


def test_mixed_frames_are_caught(tmp_path: Path) -> None:
    m = motion()
    flipped = dict(m, r=-m["r"])
    with pytest.raises(ConfigError, match="opposite senses"):
        load_trial(write_csv(tmp_path / "flip.csv", flipped))


def test_unknown_format_and_duplicates(tmp_path: Path) -> None:
    (tmp_path / "x.txt").write_text("1")
    with pytest.raises(ConfigError, match="unknown trial format"):
        load_trial(tmp_path / "x.txt")
    with pytest.raises(ConfigError, match="trial not found"):
        load_trial(tmp_path / "none.csv")
    path = write_csv(tmp_path / "a.csv", motion())
    with pytest.raises(ConfigError, match="two trials are named a"):
        load_trials([path, path])


@needs_shared
def test_shared_bag_equals_csv() -> None:
    name = "A12_autopilot_U1.5"
    bag, csv = load_trial(SHARED / name), load_trial(SHARED / f"{name}.csv")
    assert len(bag.frame) == len(csv.frame) == 6251
    for col in ("t", "u", "v", "r", "psi", "delta_cmd", "delta", "phi", "theta"):
        scale = max(1.0, float(np.max(np.abs(csv.frame[col]))))
        assert np.allclose(bag.frame[col], csv.frame[col], rtol=0, atol=1e-8 * scale), col
    assert bag.metadata["frames"]["world"] == "ned" and bag.metadata["frames"]["body"] == "frd"


@needs_shared
def test_decoded_bags_are_cached(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("SOSMC_TRIAL_CACHE", "1")
    monkeypatch.setenv("SOSMC_CACHE_DIR", str(tmp_path))
    first = load_trial(SHARED / "A10_pullout10_U1.5")
    assert list((tmp_path / "trials").glob("*.parquet"))
    again = load_trial(SHARED / "A10_pullout10_U1.5")
    pd.testing.assert_frame_equal(first.frame, again.frame)
