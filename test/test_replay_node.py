"""ros/replay_node.py: which recorded topics get which publisher, and the recorded order and
timing of what is published (the node's methods on a fake node: no DDS)."""

import pytest

pytest.importorskip("rclpy")
pytest.importorskip("mcap")

from fake_node import FakeNode  # noqa: E402

from mobmanip_planner.recording.mcap_io import DEFAULT_QOS, LATCHED_QOS, RunRecorder  # noqa: E402
from mobmanip_planner.ros import qos, replay_node  # noqa: E402
from mobmanip_planner.ros.replay_node import ReplayNode  # noqa: E402


class Replayer(FakeNode):
    """What ReplayNode's set-up and thread call on their node."""

    _setup, _messages, _run = ReplayNode._setup, ReplayNode._messages, ReplayNode._run


@pytest.fixture
def bag(tmp_path):
    path = tmp_path / "run.mcap"
    with RunRecorder(path) as rec:
        rec.string("/robot_description", 0.0, "<robot/>")
        for k in range(3):
            rec.float64_array("/effort_controller/commands", 0.01 * k, [float(k), 0.0])
    return path


def test_latched_topics_are_told_by_their_qos_metadata():
    assert replay_node._latched({"offered_qos_profiles": LATCHED_QOS})
    assert not replay_node._latched({"offered_qos_profiles": DEFAULT_QOS})
    assert not replay_node._latched({}) and not replay_node._latched({"offered_qos_profiles": "[: bad"})


def test_each_recorded_topic_gets_a_publisher_of_its_qos_and_is_replayed_in_order(bag):
    node = Replayer()
    node._setup(bag, 1000.0, None)
    pubs = node.publishers_by_topic
    assert set(pubs) == {"/robot_description", "/effort_controller/commands"}
    assert pubs["/robot_description"].profile is qos.LATCHED
    assert pubs["/effort_controller/commands"].profile is qos.RECORDING
    assert pubs["/effort_controller/commands"].msg_type.__name__ == "Float64MultiArray"
    node._run()
    assert node.finished.is_set() and node.published == {
        "/robot_description": 1,
        "/effort_controller/commands": 3,
    }
    sent = pubs["/effort_controller/commands"].sent
    assert all(isinstance(data, bytes) for data in sent) and len(set(sent)) == 3


def test_only_the_topics_asked_for_are_replayed_and_a_missing_one_is_warned_about(bag):
    node = Replayer()
    node._setup(bag, 1.0, ["/robot_description", "/nothing"])
    assert list(node.publishers_by_topic) == ["/robot_description"]
    assert ("warn", f"/nothing: not in {bag}") in node.logger.lines


def test_a_rate_that_is_not_positive_is_refused(bag):
    with pytest.raises(ValueError, match="rate must be positive, got 0"):
        Replayer()._setup(bag, 0.0, None)


def test_the_arguments_have_their_defaults_and_a_bad_one_is_one_line(capsys):
    options = replay_node._parse(["run.mcap"])
    assert (options.input, options.rate, options.topics, options.wait, options.linger) == (
        "run.mcap",
        1.0,
        None,
        2.0,
        1.0,
    )
    with pytest.raises(SystemExit) as exit_:
        replay_node._parse(["run.mcap", "--rate", "fast"])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and err.count("\n") == 1 and "invalid float value: 'fast'" in err
