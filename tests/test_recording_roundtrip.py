"""Round trips of a recorded run: MCAP (two readers), Rerun .rrd, summary and metadata."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyarrow.compute as pc
import pytest
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory
from rerun.chunk import McapReader, RrdReader

from toolbox import APP_ID
from toolbox.bench.synthetic import record_synthetic_run
from toolbox.recording import RunRecorder, load_run, read_run_info

EDGE = np.array([0.0, -0.0, 1e-300, -1.7976931348623157e308, np.pi, 1.0 / 3.0, 5e-324, 2.5])


@pytest.fixture
def edge_run(tmp_path: Path) -> tuple[RunRecorder, np.ndarray]:
    """A run whose /controller/state carries awkward float64 values."""
    t = np.array([0.0, 0.001, 0.1, 0.3, 1.0 / 3.0, 2.0, 10.5, 100.0])
    config = tmp_path / "case.toml"
    config.write_text("[sim]\ndt = 0.01\n", encoding="utf-8")
    with RunRecorder.create(
        tmp_path / "logs",
        "simulation",
        {"sim": {"dt": 0.01}},
        config_path=config,
        seed=11,
        labels={"controller": "stsmc", "optimizer": "sar"},
    ) as rec:
        rec.write_signals("/controller/state", "setpoint1", t, {"e": EDGE, "x": EDGE[::-1].copy()})
        rec.write_signals(
            "/optimizer/iteration",
            "tuning",
            t,
            {
                "iteration": np.arange(8),
                "best": EDGE,
                "ok": EDGE > 0,
                "note": np.array(list("abcdefgh")),
            },
        )
        rec.set_metrics({"iae": 0.125, "worst": float("inf")})
    return rec, t


def test_float64_and_nanosecond_round_trip(edge_run: tuple[RunRecorder, np.ndarray]) -> None:
    rec, t = edge_run
    frames = load_run(rec.run_dir)
    state = frames["/controller/state"]
    assert state["e"].to_numpy().tobytes() == EDGE.tobytes()  # bit-exact, -0.0 included
    assert state["x"].to_numpy().tobytes() == EDGE[::-1].tobytes()
    assert state["timestamp"].dtype == np.int64
    assert state["timestamp"].tolist() == np.rint(t * 1e9).astype(np.int64).tolist()
    assert list(state.columns[:4]) == ["run_id", "scenario", "timestamp", "t"]
    assert set(state["run_id"]) == {rec.run_id}
    opt = frames["/optimizer/iteration"]
    assert opt["iteration"].tolist() == list(range(8))
    assert opt["ok"].tolist() == (EDGE > 0).tolist()
    assert opt["note"].tolist() == list("abcdefgh")


def test_mcap_package_reader_decodes_named_fields(edge_run: tuple[RunRecorder, np.ndarray]) -> None:
    rec, _ = edge_run
    with rec.mcap_path.open("rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        decoded = list(reader.iter_decoded_messages(topics=["/controller/state"]))
    values = [d.decoded_message.e for d in decoded]
    stamps = [d.decoded_message.timestamp.ToNanoseconds() for d in decoded]
    assert np.array(values).tobytes() == EDGE.tobytes()
    assert stamps == [d.message.log_time for d in decoded]
    assert decoded[0].schema.name == "auv_sosmc.ControllerState"
    assert decoded[0].channel.metadata["unit.e"] == "rad"


def test_metadata_records_and_attachment(edge_run: tuple[RunRecorder, np.ndarray]) -> None:
    rec, _ = edge_run
    with rec.mcap_path.open("rb") as fh:
        reader = make_reader(fh)
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
        attachments = list(reader.iter_attachments())
    assert {"run", "config", "versions", "scenario", "run_end"} <= set(metadata)
    assert metadata["run"]["run_id"] == rec.run_id
    assert metadata["run"]["seed"] == "11"
    assert metadata["run"]["label.optimizer"] == "sar"
    assert json.loads(metadata["config"]["sim.dt"]) == 0.01
    assert "rerun-sdk" in metadata["versions"] and "python" in metadata["versions"]
    assert metadata["run_end"]["status"] == "complete"
    assert metadata["run_end"]["metric.worst"] == '"inf"'
    assert [(a.name, a.media_type, a.data) for a in attachments] == [
        ("case.toml", "application/toml", b"[sim]\ndt = 0.01\n")
    ]


def test_run_info_and_summary(edge_run: tuple[RunRecorder, np.ndarray]) -> None:
    rec, _ = edge_run
    info = read_run_info(rec.mcap_path)
    assert (info.run_id, info.kind, info.status, info.seed) == (
        rec.run_id,
        "simulation",
        "complete",
        11,
    )
    assert info.labels == {"controller": "stsmc", "optimizer": "sar"}
    assert info.metrics == {"iae": 0.125, "worst": "inf"}
    assert info.scenarios == ("setpoint1", "tuning")
    summary = json.loads(rec.summary_path.read_text(encoding="utf-8"))
    assert summary["status"] == "complete" and summary["run_id"] == rec.run_id
    assert summary["topics"] == {"/controller/state": 8, "/optimizer/iteration": 8}
    assert summary["files"] == {"mcap": "run.mcap", "rrd": "run.rrd"}


def test_rerun_mcap_reader_decodes_named_fields(tmp_path: Path) -> None:
    rec = record_synthetic_run(tmp_path, ["setpoint1"], duration=1.0)
    reader = McapReader(rec.mcap_path, timeline_type="duration_ns", decoders=["protobuf"])
    chunks = [c for c in reader.stream().to_chunks() if c.entity_path == "/auv/state"]
    batch = chunks[0].to_record_batch()
    column = batch.column("auv_sosmc.AuvState:message")
    structs = pc.list_flatten(column)
    names = {structs.type.field(i).name for i in range(structs.type.num_fields)}
    assert names == {"timestamp", "scenario", "v", "r", "psi", "delta", "beta"}
    assert str(structs.type.field("psi").type) == "double"


def test_rrd_holds_recording_entities_and_blueprint(tmp_path: Path) -> None:
    rec = record_synthetic_run(tmp_path, ["setpoint1", "setpoint2"], duration=1.0)
    reader = RrdReader(rec.rrd_path)
    (recording,) = reader.recordings()
    assert (recording.application_id, recording.recording_id) == (APP_ID, rec.run_id)
    assert len(reader.blueprints()) == 1
    entities = {c.entity_path for c in reader.stream().to_chunks()}
    for scenario in ("setpoint1", "setpoint2"):
        assert f"/signals/{scenario}/controller/state" in entities
        assert f"/plots/{scenario}/heading/psi_d" in entities
        assert f"/plots/{scenario}/rudder/delta_c" in entities
        assert f"/plots/{scenario}/error/x" in entities
    blueprint = {c.entity_path for c in reader.stream(store=reader.blueprints()[0]).to_chunks()}
    assert "/viewport" in blueprint
    assert sum(p.startswith("/view/") and not p.endswith("ViewContents") for p in blueprint) == 6


def test_tuning_topics_get_a_convergence_plot(edge_run: tuple[RunRecorder, np.ndarray]) -> None:
    rec, _ = edge_run
    reader = RrdReader(rec.rrd_path)
    entities = {c.entity_path for c in reader.stream().to_chunks()}
    assert {
        "/plots/tuning/convergence/best",
        "/signals/tuning/optimizer/iteration",
        "/plots/setpoint1/error/e",
        "/signals/setpoint1/controller/state",
    } <= entities
